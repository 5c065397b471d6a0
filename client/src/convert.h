// Between the client's C++ values and rotsync.v1 messages, and from gRPC's
// status to Abseil's. Internal to the client library (and its tests).
#pragma once

#include <chrono>

#include <google/protobuf/timestamp.pb.h>
#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "rotsync/client/target.h"
#include "rotsync/client/types.h"
#include "rotsync/math/types.h"
#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::client::internal {

// Same code (the two enums list the same codes with the same numbers, but
// the mapping is spelled out so that neither side's numbering is assumed),
// same message.
absl::StatusCode to_absl_code(grpc::StatusCode code) noexcept;
absl::Status to_absl(const grpc::Status& status);

// Rounds to float, the wire's precision.
void to_proto(const math::Quat& q, v1::Quaternion* out);
void to_proto(const math::Vec3& v, v1::Vector3* out);
void to_proto(const Target& target, v1::Target* out);
void to_proto(const TargetList& targets,
              google::protobuf::RepeatedPtrField<v1::ObjectTarget>* out);

math::Quat from_proto(const v1::Quaternion& q) noexcept;
math::Vec3 from_proto(const v1::Vector3& v) noexcept;
std::chrono::system_clock::time_point from_proto(
    const google::protobuf::Timestamp& t) noexcept;
// The inverse: nanos in [0, 1e9), also before 1970.
void to_proto(std::chrono::system_clock::time_point t, google::protobuf::Timestamp* out);
Room from_proto(const v1::Room& room);
Object from_proto(const v1::Object& object);
Frame from_proto(const v1::Frame& frame);

}  // namespace rotsync::client::internal
