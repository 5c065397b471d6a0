// The HTTP/2 and connection protections of rotsyncd's gRPC server, from its
// settings: what one connection may open and send, how idle and old
// connections end, how long a handshake may take, how large metadata may
// be, and how much memory the transports may use. docs/SECURITY.md lists
// each with its default and what it defends against.
//
//   max_concurrent_streams      HTTP/2 SETTINGS_MAX_CONCURRENT_STREAMS: a
//                               stream-open flood on one connection stops there
//   keepalive_time / _timeout   the server pings idle connections and closes
//                               dead ones
//   min_ping_interval,          a client's pings without data closer than the
//   max_ping_strikes            interval are strikes; past the strikes the
//                               connection gets GOAWAY (ENHANCE_YOUR_CALM):
//                               a ping flood costs its sender the connection
//   max_connection_idle / _age  (0: off) idle connections closed; old ones
//   / _age_grace                sent GOAWAY, their calls given the grace
//   max_header_bytes            largest request metadata (a token is at most
//                               4 KiB of it)
//   handshake_timeout           a connection that does not finish its TLS and
//                               HTTP/2 handshake in time is closed (slow-loris)
//   memory_quota_mb             a resource quota over the transports' buffers
//   max_message_bytes           largest request message (already a setting)
//
// Thread-safety: call before BuildAndStart, from one thread.
#pragma once

#include <grpcpp/grpcpp.h>

#include "server/config/server_config.h"

namespace rotsync::grpc_service {

void apply_server_options(const config::ServerConfig& config, ::grpc::ServerBuilder& builder);

}  // namespace rotsync::grpc_service
