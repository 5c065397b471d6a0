// The client's credential checks, internal to the library (and its tests):
// which targets are loopback, whether channel credentials encrypt, and
// attaching a token to a call.
#pragma once

#include <memory>
#include <string_view>

#include <grpcpp/client_context.h>
#include <grpcpp/security/credentials.h>

#include "absl/status/status.h"
#include "rotsync/client/credentials.h"

namespace rotsync::client::internal {

// Whether a gRPC target names this machine only: "127.x.y.z:port" (all of
// 127.0.0.0/8), "[::1]:port", "localhost:port" (any case, a final dot
// allowed), each also behind the "dns:" (with or without an authority),
// "ipv4:" and "ipv6:" schemes (every address of a list), "::ffff:127.x.y.z"
// (IPv4-mapped), and "unix:", "unix-abstract:" sockets. Anything else
// (another host, 0.0.0.0, an unknown scheme, text that does not parse) is
// not loopback.
bool is_loopback_target(std::string_view target);

// Whether calls over channels made with `credentials` travel in clear:
// null, or insecure credentials (grpc::InsecureChannelCredentials()).
// gRPC does not say so directly; secure channel credentials are the ones
// that compose with call credentials (grpc::CompositeChannelCredentials
// returns null for insecure ones), which is what this asks.
bool is_plaintext(const std::shared_ptr<grpc::ChannelCredentials>& credentials);

// The largest token sent, in bytes (rotsyncd refuses tokens over 4 KiB;
// this only keeps a broken source from sending megabytes of metadata).
inline constexpr std::size_t kMaxTokenBytes = 16384;

// Asks `source` (if set) for a token, checks it (1 to kMaxTokenBytes of
// 0x21..0x7E) and adds "authorization: Bearer <token>" to the context.
// UNAUTHENTICATED on any failure, with the source's message or the reason
// the token cannot be sent; never the token itself.
absl::Status attach_token(const TokenSource& source, grpc::ClientContext& context);

// UNAUTHENTICATED naming what is wrong with `token` as a header value, or
// OK. Messages give positions, never bytes of the token.
absl::Status check_token(std::string_view token);

}  // namespace rotsync::client::internal
