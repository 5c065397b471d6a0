// A protobuf wire reader for the frames rotsync-load measures: a
// SubscribeResponse or SyncResponse (both `Frame frame = 1`) read straight
// from the bytes, decoding only the frame's tick, server_time, kind, the
// number of objects and removed ids, each object's id, and, on request, one
// object's orientation. Everything else (room_id, euler, unknown fields) is
// skipped by wire type. Field numbers: the generated constants (rotsync.pb.h).
//
// Robustness: every read is bounds-checked; a malformed input (truncated
// varint or field, a length past its message, wire types 3, 4, 6, 7, a
// varint over 10 bytes, a tag over five) makes parse() return false. Tags
// are read as protobuf reads them (the low 32 bits of up to five bytes).
// A known field with an
// unexpected wire type is skipped as unknown, as protobuf does. Repeated
// occurrences of a singular field merge as in protobuf (last scalar wins,
// sub-messages merge). Internal to load/.
//
// Two depths: kObjects lists every object (its id, and its orientation on
// request); kCount only counts them, skipping each object's bytes by their
// length (the frame's own structure is still checked), for subscribers that
// measure frames, not pushes.
//
// Thread-safety: none; one reader per stream. The views returned point into
// the parsed bytes, which must outlive them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

namespace rotsync::load::internal {

struct WireQuat {
  float x = 0, y = 0, z = 0, w = 0;  // protobuf defaults: absent fields are 0
};

struct WireObject {
  std::string_view id;
  const std::uint8_t* body = nullptr;  // the ObjectState message, for orientation()
  std::size_t size = 0;
  // The payload of the object's only orientation field when it is 20 bytes
  // long (four fixed32 fields), else null: orientation()'s fast path.
  const std::uint8_t* orientation = nullptr;
};

// A COMPACT frame's pieces (rotsync.v1.CompactFrame), or a SEGMENTS
// frame's (rotsync.v1.SegmentsFrame: `segments` set), as views into the
// parsed bytes (kObjects), and the lengths of its index lists (both depths;
// the last occurrence of each, as protobuf merges).
struct WireCompact {
  bool present = false;
  bool segments = false;
  std::uint32_t component_bits = 0;
  double max_error_deg = 0;
  std::string_view removed, changed, orientations;  // index lists, packed bits
  // SEGMENTS: index lists, packed bits, turn records.
  std::string_view rested, rest_orientations, turning, turns, turn_orientations;
  // The CompactIndexEntry messages, in order: (index, id).
  std::vector<std::pair<std::uint32_t, std::string_view>> entries;
  std::size_t removed_count = 0, changed_count = 0, rested_count = 0, turning_count = 0;

  // The objects its lists carry (changed, or rested and turning).
  std::size_t object_count() const { return changed_count + rested_count + turning_count; }
  void clear() {
    present = segments = false;
    component_bits = 0;
    max_error_deg = 0;
    removed = changed = orientations = {};
    rested = rest_orientations = turning = turns = turn_orientations = {};
    entries.clear();  // keeps its capacity across frames
    removed_count = changed_count = rested_count = turning_count = 0;
  }
};

class FrameReader {
 public:
  enum class Depth { kObjects, kCount };

  // Parses a SubscribeResponse/SyncResponse; false when malformed (then the
  // accessors hold partial results and must not be used). With kCount,
  // objects() stays empty and only object_count() is set.
  bool parse(const std::uint8_t* data, std::size_t size, Depth depth = Depth::kObjects);

  // kCount straight from a message split in pieces (gRPC hands a frame over
  // as several slices), without joining them: the same results as parse()
  // of the joined bytes at kCount, including which inputs are malformed.
  struct Piece {
    const std::uint8_t* data;
    std::size_t size;
  };
  bool count_pieces(const Piece* pieces, std::size_t n);

  std::uint64_t tick() const { return tick_; }
  std::int64_t seconds() const { return seconds_; }
  std::int32_t nanos() const { return nanos_; }
  std::int32_t kind() const { return kind_; }
  std::size_t removed_count() const { return removed_; }
  std::size_t object_count() const { return object_count_; }
  const std::vector<WireObject>& objects() const { return objects_; }
  // COMPACT (Frame.compact) and SEGMENTS (Frame.segments) frames:
  // object_count() and removed_count() include the lengths of their index
  // lists, indexed_object_count() those alone; with kObjects, compact() and
  // segments() have their pieces.
  const WireCompact& compact() const { return compact_; }
  const WireCompact& segments() const { return segments_; }
  std::size_t indexed_object_count() const {
    return compact_.object_count() + segments_.object_count();
  }

  // Decodes one object's orientation (all its `orientation = 2` fields,
  // merged); false when that part of the object is malformed.
  static bool orientation(const WireObject& object, WireQuat& out);

 private:
  void reset(Depth depth);  // before a parse: nothing read yet
  bool parse_frame(const std::uint8_t* p, const std::uint8_t* end);
  bool parse_timestamp(const std::uint8_t* p, const std::uint8_t* end);
  bool parse_object(const std::uint8_t* p, const std::uint8_t* end);
  bool parse_compact(const std::uint8_t* p, const std::uint8_t* end, bool segments);

  std::uint64_t tick_ = 0;
  std::int64_t seconds_ = 0;
  std::int32_t nanos_ = 0;
  std::int32_t kind_ = 0;
  std::size_t removed_ = 0;
  std::size_t object_count_ = 0;
  Depth depth_ = Depth::kObjects;
  std::vector<WireObject> objects_;  // capacity kept across frames
  WireCompact compact_, segments_;
};

}  // namespace rotsync::load::internal
