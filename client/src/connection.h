// What every Client copy and every stream shares: the channel, the stub and
// the token source. Streams keep a shared_ptr to it because a gRPC call must
// not outlive its channel.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>

#include "absl/status/status.h"
#include "rotsync/client/client.h"
#include "rotsync/v1/rotsync.grpc.pb.h"

namespace rotsync::client::internal {

struct Connection {
  std::string address;
  ConnectOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::RotsyncService::Stub> stub;

  // A context for a unary call: the per-call deadline, wait-for-ready and
  // the bearer token. Not OK (UNAUTHENTICATED, the source's message) when
  // the token source fails: the call must then not be made.
  absl::Status prepare_unary(grpc::ClientContext& context) const;
  // A context for a stream: wait-for-ready and the token only.
  absl::Status prepare_stream(grpc::ClientContext& context) const;
};

}  // namespace rotsync::client::internal
