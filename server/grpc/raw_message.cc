#include "server/grpc/raw_message.h"

#include <string>
#include <vector>

#include <grpcpp/support/proto_buffer_reader.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/support/proto_buffer_writer.h>

#include "server/codec/request_parse.h"

namespace rotsync::grpc_service {

absl::Status parse_raw(const ::grpc::ByteBuffer& raw, google::protobuf::Message* out) {
  ::grpc::ByteBuffer copy(raw);  // shares the slices
  ::grpc::ProtoBufferReader reader(&copy);
  if (out->ParseFromZeroCopyStream(&reader)) return absl::OkStatus();
  // The rare path: one contiguous copy, to say what is wrong and where.
  std::vector<::grpc::Slice> slices;
  std::string bytes;
  if (raw.Dump(&slices).ok()) {
    for (const ::grpc::Slice& s : slices) {
      bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
  }
  return codec::not_a_valid(*out->GetDescriptor(), bytes);
}

absl::Status serialize_raw(const google::protobuf::Message& message, ::grpc::ByteBuffer* out) {
  bool own_buffer = false;
  const ::grpc::Status s =
      ::grpc::GenericSerialize<::grpc::ProtoBufferWriter, google::protobuf::Message>(
          message, out, &own_buffer);
  if (!s.ok()) {
    return absl::InternalError("cannot serialise the " + message.GetTypeName() +
                               " answer: " + s.error_message());
  }
  return absl::OkStatus();
}

}  // namespace rotsync::grpc_service
