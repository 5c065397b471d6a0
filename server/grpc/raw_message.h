// Request and response messages as the raw bytes gRPC hands the service.
//
// Every rotsync.v1 method is registered raw (ByteBuffer in, ByteBuffer out)
// so that a request protobuf refuses is answered with INVALID_ARGUMENT
// naming what could not be parsed (codec/request_parse.h), not with the
// generated handler's bare status; and so that Subscribe and Sync frames,
// serialised once per tick, are the same bytes for every stream.
//
// Thread-safety: pure functions.
#pragma once

#include <absl/status/status.h>
#include <google/protobuf/message.h>
#include <grpcpp/support/byte_buffer.h>

namespace rotsync::grpc_service {

// Parses `raw` into `out` without copying its slices; on failure the bytes
// are joined once to explain the fault. INVALID_ARGUMENT "the request is
// not a valid rotsync.v1.X: <field>: <what>".
absl::Status parse_raw(const ::grpc::ByteBuffer& raw, google::protobuf::Message* out);

// Serialises `message` into `out` (replacing its contents). INTERNAL if
// protobuf cannot (a message over 2 GiB).
absl::Status serialize_raw(const google::protobuf::Message& message, ::grpc::ByteBuffer* out);

}  // namespace rotsync::grpc_service
