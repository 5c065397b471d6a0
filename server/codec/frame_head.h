// The fields every encoded frame starts with (rotsync.v1.Frame's room_id,
// tick, server_time and kind), written as protobuf writes them: field
// order, proto3 defaults omitted, server_time always present. Shared by
// the PROTO, COMPACT and SEGMENTS encoders, with the index table entry
// COMPACT and SEGMENTS frames share. Pure; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "rotsync/v1/rotsync.pb.h"
#include "server/core/tick_schedule.h"

namespace rotsync::codec {

// Appends the head to `out`; at most 40 bytes plus the room id's.
void put_frame_head(std::string& out, std::string_view room_id, core::Tick tick,
                    std::int64_t unix_nanos, v1::FrameKind kind);

// Appends a CompactIndexEntry (index, object_id) as field `field` of the
// message in `out` (CompactFrame's or SegmentsFrame's index_entries);
// `scratch` is working space.
void put_index_entry(std::string& out, std::uint32_t field, std::uint32_t index,
                     std::string_view object_id, std::string& scratch);

}  // namespace rotsync::codec
