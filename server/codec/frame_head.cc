#include "server/codec/frame_head.h"

#include "rotsync/wire/protobuf_writer.h"
#include "server/codec/model_codec.h"

namespace rotsync::codec {

void put_frame_head(std::string& out, std::string_view room_id, core::Tick tick,
                    std::int64_t unix_nanos, v1::FrameKind kind) {
  if (!room_id.empty()) wire::put_bytes(out, v1::Frame::kRoomIdFieldNumber, room_id);
  if (tick != 0) wire::put_varint_field(out, v1::Frame::kTickFieldNumber, tick);
  const TimestampParts t = timestamp_parts(unix_nanos);
  char time[24];  // two tags, a 10-byte and a 5-byte varint
  char* p = time;
  if (t.seconds != 0) {
    *p++ = wire::tag(google::protobuf::Timestamp::kSecondsFieldNumber, wire::kVarint);
    p = wire::put_varint_raw(p, static_cast<std::uint64_t>(t.seconds));
  }
  if (t.nanos != 0) {
    *p++ = wire::tag(google::protobuf::Timestamp::kNanosFieldNumber, wire::kVarint);
    p = wire::put_varint_raw(p, static_cast<std::uint64_t>(t.nanos));
  }
  wire::put_bytes(out, v1::Frame::kServerTimeFieldNumber,
                  std::string_view(time, static_cast<std::size_t>(p - time)));
  if (kind != 0) {
    wire::put_varint_field(out, v1::Frame::kKindFieldNumber, static_cast<std::uint64_t>(kind));
  }
}

void put_index_entry(std::string& out, std::uint32_t field, std::uint32_t index,
                     std::string_view object_id, std::string& scratch) {
  scratch.clear();
  if (index != 0) wire::put_varint_field(scratch, v1::CompactIndexEntry::kIndexFieldNumber, index);
  wire::put_bytes(scratch, v1::CompactIndexEntry::kObjectIdFieldNumber, object_id);
  wire::put_bytes(out, field, scratch);
}

}  // namespace rotsync::codec
