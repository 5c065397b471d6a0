// Request messages from the bytes a client sent, and the reason when the
// bytes are not one.
//
// gRPC's generated handlers answer a body that protobuf refuses with a bare
// status and no message. rotsyncd registers every method raw and parses the
// request here, so that a client learns what was wrong, as it does for every
// other bad request: INVALID_ARGUMENT naming the field,
//   "the request is not a valid rotsync.v1.SetTargetRequest: room_id: must
//    be valid UTF-8, got \"a\xff\" (byte 0xFF at offset 1)"
//   "the request is not a valid rotsync.v1.BatchSetTargetsRequest:
//    targets[2]: field 2 (target) declares 300 bytes but 12 remain"
//
// What protobuf refuses in a proto3 message, and so what is explained:
// malformed wire format (a varint or a fixed-size value cut off, a length
// running past the end, wire types 6 and 7, field number 0, an end-group
// tag without its start), string fields that are not strict UTF-8 (also in
// repeated fields and nested messages), and nesting deeper than protobuf's
// recursion limit (100). A field sent with another wire type than its
// declared one is not an error for protobuf (it is kept as an unknown
// field), so it is not one here either.
//
// Pure functions; thread-safe. They never crash, loop or recurse without
// bound, whatever the bytes (a libFuzzer target feeds them arbitrary input).
#pragma once

#include <string>
#include <string_view>

#include <absl/status/status.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

namespace rotsync::codec {

// Protobuf's default recursion limit, which the explanation follows.
inline constexpr int kMaxMessageDepth = 100;

// Why `bytes` do not parse as a message of `type`: "field path: what is
// wrong" (the path empty when the fault is in the request itself). Only
// meaningful for bytes protobuf refused; for bytes it accepts, the result
// is "no fault found" wording that names no field.
std::string explain_parse_failure(const google::protobuf::Descriptor& type,
                                  std::string_view bytes);

// Parses `bytes` into `out` (cleared first). INVALID_ARGUMENT "the request
// is not a valid <full name>: <explanation>" when protobuf refuses them;
// `out` is then unspecified.
absl::Status parse_request(std::string_view bytes, google::protobuf::Message* out);

// The INVALID_ARGUMENT status parse_request() gives for bytes that failed
// to parse as `type` (for callers that parsed from a zero-copy stream and
// kept the bytes).
absl::Status not_a_valid(const google::protobuf::Descriptor& type, std::string_view bytes);

}  // namespace rotsync::codec
