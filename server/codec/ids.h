// Ids and labels as the API defines them: room and object ids are 1 to
// max_id_bytes bytes of UTF-8 with no control characters; owner labels
// follow the same rules but may be empty.
//
// max_id_bytes is ServerConfig::max_id_bytes (128 by default). The checks
// are byte-exact (no normalisation, no trimming): the id a client sends is
// the id the server stores and compares.
#pragma once

#include <cstdint>
#include <string_view>

#include <absl/status/status.h>

#include "server/codec/field_path.h"

namespace rotsync::codec {

// OK, or INVALID_ARGUMENT naming `field`:
//   "room_id: must not be empty"
//   "object_id: is 300 bytes; the maximum is 128"
//   "object_id: must be valid UTF-8, got \"a\\xff\" (byte 0xFF at offset 1 ...)"
//   "object_id: must not contain control characters, got \"a\\n\" (U+000A at
//    byte 1)"
// Control characters are C0 (U+0000..U+001F), DEL and C1 (U+0080..U+009F):
// they break logs, terminals and the text formats other languages print.
absl::Status check_id(std::string_view value, const FieldPath& field,
                      std::uint32_t max_bytes);

// As check_id, but empty is allowed (an object without an owner).
absl::Status check_label(std::string_view value, const FieldPath& field,
                         std::uint32_t max_bytes);

// OK, or INVALID_ARGUMENT naming `field` when `value` is not strict UTF-8
// (the rule protobuf applies to proto3 string fields): "room_id: must be
// valid UTF-8, got \"a\xff\" (byte 0xFF at offset 1)". Values longer than
// 64 bytes are quoted only up to the bad byte's neighbourhood.
absl::Status check_utf8(std::string_view value, const FieldPath& field);

}  // namespace rotsync::codec
