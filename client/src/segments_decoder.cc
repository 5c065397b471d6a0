#include "segments_decoder.h"

#include <algorithm>
#include <utility>

#include "rotsync/wire/compact.h"
#include "rotsync/wire/segments.h"

namespace rotsync::client::internal {
namespace {

absl::Status malformed(const std::string& what) { return malformed_frame("SEGMENTS", what); }

math::Quat to_quat(const glm::dquat& q) { return math::Quat(q); }

}  // namespace

absl::Status SegmentsDecoder::apply(const v1::Frame& frame, Frame& out) {
  const v1::SegmentsFrame& m = frame.segments();
  const std::uint32_t bits_in = m.component_bits();
  if (bits_in != static_cast<std::uint32_t>(wire::kFloatComponentBits) &&
      (bits_in < static_cast<std::uint32_t>(wire::kMinComponentBits) ||
       bits_in > static_cast<std::uint32_t>(wire::kMaxComponentBits))) {
    return malformed("component_bits " + std::to_string(bits_in) + " is not 4..16 or 32");
  }
  const int bits = static_cast<int>(bits_in);
  std::string error;
  if (!wire::read_index_list(m.removed(), kMaxIndex, removed_, &error)) {
    return malformed("removed: " + error);
  }
  // Each list no longer than its orientations can hold: a hostile run
  // length costs no memory.
  const int per_orientation = bits == wire::kFloatComponentBits ? 128 : wire::orientation_bits(bits);
  const auto most_of = [&](const std::string& orientations, int per) {
    return std::min<std::size_t>(
        kMaxIndex,
        orientations.size() * 8 / static_cast<std::size_t>(per * per_orientation) + 1);
  };
  if (!wire::read_index_list(m.rested(), most_of(m.rest_orientations(), 1), rested_, &error)) {
    return malformed("rested: " + error);
  }
  if (!wire::read_index_list(m.turning(), most_of(m.turn_orientations(), 2), turning_, &error)) {
    return malformed("turning: " + error);
  }
  for (const std::uint32_t i : removed_) {
    if (i >= kMaxIndex) return malformed("removed index " + std::to_string(i) + " too large");
  }
  if (absl::Status s = check_index_entries("SEGMENTS", m.index_entries()); !s.ok()) return s;

  IndexTableEdit table(ids_, frame.kind() == v1::FRAME_KIND_SNAPSHOT);
  out.objects.clear();
  out.motions.clear();
  out.removed_object_ids.clear();
  for (const std::uint32_t i : removed_) table.remove(i, out.removed_object_ids);
  for (const v1::CompactIndexEntry& e : m.index_entries()) {
    table.enter(e.index(), e.object_id());
  }
  out.motions.reserve(rested_.size() + turning_.size());

  wire::BitReader rests(m.rest_orientations());
  for (const std::uint32_t i : rested_) {
    const std::string* id = table.find(i);
    if (id == nullptr) {
      return malformed("rested index " + std::to_string(i) + " is not in the index table");
    }
    bool not_a_rotation = false;
    const std::optional<glm::dquat> q = wire::get_segment_orientation(rests, bits, &not_a_rotation);
    if (!q) {
      return malformed("rest_orientations: " + std::to_string(m.rest_orientations().size()) +
                       " bytes, too few for " + std::to_string(rested_.size()) + " objects");
    }
    if (not_a_rotation) {
      return malformed("rest_orientations: a float orientation that is not a rotation (not "
                       "finite, or of length below 1e-3)");
    }
    ObjectMotion motion;
    motion.object_id = *id;
    motion.orientation = to_quat(*q);
    out.motions.push_back(std::move(motion));
  }

  wire::BitReader turns(m.turn_orientations());
  std::size_t at = 0;
  for (const std::uint32_t i : turning_) {
    const std::string* id = table.find(i);
    if (id == nullptr) {
      return malformed("turning index " + std::to_string(i) + " is not in the index table");
    }
    wire::TurnRecord record;
    if (!wire::get_turn_record(m.turns(), at, record, &error)) {
      return malformed("turns: " + error);
    }
    // A turn started at tick T is at step 1 there: at most one past the
    // tick (origin -1 for a turn of tick 0).
    if (record.step_now > frame.tick() + 1 || frame.tick() > std::uint64_t{1} << 62) {
      return malformed("turns: step " + std::to_string(record.step_now) + " is past tick " +
                       std::to_string(frame.tick()) + " + 1");
    }
    bool not_a_rotation = false;
    const std::optional<glm::dquat> s = wire::get_segment_orientation(turns, bits, &not_a_rotation);
    std::optional<glm::dquat> t = wire::get_segment_orientation(turns, bits, &not_a_rotation);
    if (!s || !t) {
      return malformed("turn_orientations: " + std::to_string(m.turn_orientations().size()) +
                       " bytes, too few for " + std::to_string(turning_.size()) + " turns");
    }
    if (not_a_rotation) {
      return malformed("turn_orientations: a float orientation that is not a rotation (not "
                       "finite, or of length below 1e-3)");
    }
    if (record.negate) t = -*t;
    wire::Turn turn;
    turn.origin = static_cast<std::int64_t>(frame.tick()) - static_cast<std::int64_t>(record.step_now);
    turn.start = *s;
    turn.target = *t;
    turn.fraction = static_cast<double>(record.fraction);
    turn.steps = record.steps;
    ObjectMotion motion;
    motion.object_id = *id;
    motion.turning = true;
    motion.origin = turn.origin;
    motion.start = to_quat(turn.start);
    motion.target = to_quat(turn.target);
    motion.fraction_per_step = turn.fraction;
    motion.steps = turn.steps;
    motion.orientation = to_quat(wire::turn_at_tick(turn, static_cast<double>(frame.tick())));
    out.motions.push_back(std::move(motion));
  }
  if (at != m.turns().size()) {
    return malformed("turns: " + std::to_string(m.turns().size() - at) +
                     " bytes left over after " + std::to_string(turning_.size()) + " records");
  }
  table.commit();

  out.objects.reserve(out.motions.size());
  for (const ObjectMotion& motion : out.motions) {
    ObjectState s;
    s.object_id = motion.object_id;
    s.orientation = motion.orientation;
    out.objects.push_back(std::move(s));
  }
  out.component_bits = bits;
  out.max_error_deg = m.max_error_deg();
  return absl::OkStatus();
}

}  // namespace rotsync::client::internal
