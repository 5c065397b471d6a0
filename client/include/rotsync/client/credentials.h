// Credentials for rotsync::client::Client (client.h): bearer tokens and TLS.
//
// rotsyncd (docs/SECURITY.md) takes a bearer token (a compact JWS) in
// `authorization: Bearer <token>` metadata on every call, or a client
// certificate over mTLS. The client asks a TokenSource for the token at the
// start of every unary call and every stream, so a source may hand out a
// fresh token whenever it likes (token_file() follows a file that is
// rewritten, as Kubernetes projected service-account tokens are).
//
//   TlsFiles files;
//   files.root_ca_path = "/etc/rotsync/ca.pem";
//   auto tls = tls_credentials(files);
//   if (!tls.ok()) return tls.status();
//   ConnectOptions o;
//   o.credentials = *tls;
//   o.token = token_file("/var/run/secrets/rotsync/token");
//   auto client = Client::connect("rotsync.internal:50051", o);
//
// Secrets: nothing in this library logs, prints or puts a token in a
// status message. A token travels only in the metadata of calls to the
// server the Client was made for; Client::connect() refuses to send one
// over plaintext beyond loopback (ConnectOptions::allow_plaintext_token).
//
// Thread-safety: a TokenSource is called from any thread that makes a call,
// possibly from several at once; the ones made here are safe for that.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace grpc {
class ChannelCredentials;
}  // namespace grpc

namespace rotsync::client {

// Returns the token to send (without the "Bearer " prefix), or an error.
// Called at the start of each unary call and each stream (not for every
// message of a stream). An error fails that call, before anything is sent,
// with UNAUTHENTICATED and the error's message (so the message must not
// contain the token). A token must be 1 to 16384 bytes of visible ASCII
// (0x21 to 0x7E, what a JWS is made of); another one fails the call the
// same way, naming the offending byte's position, not its value.
// Must be thread-safe (see above) and should be quick: it runs on the
// caller's thread, before every call.
using TokenSource = std::function<absl::StatusOr<std::string>()>;

// Always `token`, e.g. one read from the environment. Surrounding
// whitespace (a newline from a file or a shell) is removed once, here.
TokenSource static_token(std::string token);

// The contents of the file at `path` (symbolic links followed), surrounding
// whitespace removed. The file is read on the first call and again
// whenever it changes: every call stat()s it, and re-reads it when its
// inode, size, modification or change time differ from the last read (a
// write in place, a rename over it, or Kubernetes' swap of the "..data"
// symbolic link), or when it was modified less than a second before the
// last read (file times are coarse: a same-size rewrite within one clock
// tick would otherwise go unseen). At most 64 KiB is read.
// Errors (the call then fails with UNAUTHENTICATED and this message, which
// names the file): NOT_FOUND "token file 'P': does not exist",
// PERMISSION_DENIED "... cannot be read", INVALID_ARGUMENT "... is not a
// regular file", "... is empty", "... is larger than 65536 bytes"; other
// errno values as absl::ErrnoToStatus does. A file that becomes unreadable
// after a good read is an error from then on (the old token is not used).
// Thread-safe: the calls of one source share its last read, under a mutex.
TokenSource token_file(std::string path);

// PEM files for TLS. Empty paths are left out.
struct TlsFiles {
  // The CAs that sign the server's certificate; empty: gRPC's default roots
  // (GRPC_DEFAULT_SSL_ROOTS_FILE_PATH, else the system's).
  std::string root_ca_path;
  // A client certificate (chain) and its private key, for mTLS: both or
  // neither.
  std::string cert_chain_path;
  std::string private_key_path;
};

// grpc::SslCredentials from the files, for ConnectOptions::credentials.
// The name the server's certificate must carry is the address's host,
// unless ConnectOptions::tls_server_name says otherwise. Errors, each
// naming the file: NOT_FOUND (it does not exist), PERMISSION_DENIED,
// INVALID_ARGUMENT (not a regular file, empty, over 1 MiB, no "-----BEGIN"
// PEM block in it, or a certificate without its key or a key without its
// certificate). The files are read once, here; the PEM text is not
// parsed further until the channel connects, when a bad certificate makes
// calls fail with UNAVAILABLE.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> tls_credentials(
    const TlsFiles& files);

}  // namespace rotsync::client
