// What every Client copy and every stream shares: the channel and the stub.
// Streams keep a shared_ptr to it because a gRPC call must not outlive its
// channel.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>

#include "rotsync/client/client.h"
#include "rotsync/v1/rotsync.grpc.pb.h"

namespace rotsync::client::internal {

struct Connection {
  std::string address;
  ConnectOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::RotsyncService::Stub> stub;

  // A context for a unary call: the per-call deadline and wait-for-ready.
  void prepare_unary(grpc::ClientContext& context) const;
  // A context for a stream: wait-for-ready only.
  void prepare_stream(grpc::ClientContext& context) const;
};

}  // namespace rotsync::client::internal
