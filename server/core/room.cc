#include "server/core/room.h"

#include <algorithm>
#include <functional>
#include <cassert>
#include <cmath>

#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/quaternion_geometric.hpp>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::core {
namespace {

glm::quat to_float(const math::Quat& q) { return glm::quat(q); }
math::Quat to_double(const glm::quat& q) { return math::Quat(q); }

// Targets are kept in float, the precision of the orientations frames
// carry, so that "arrived" means equal, bit for bit.
bool same_orientation(const glm::quat& a, const glm::quat& b) { return a == b || a == -b; }

// Overloaded lambdas for std::visit.
template <typename... F>
struct Visitor : F... {
  using F::operator()...;
};
template <typename... F>
Visitor(F...) -> Visitor<F...>;

}  // namespace

Room::Room(std::string id, double tick_hz, Nanos start, RoomLimits limits)
    : id_(std::move(id)),
      tick_hz_(tick_hz),
      limits_(limits),
      schedule_(start, tick_hz) {}

std::optional<std::uint32_t> Room::find(std::string_view id) const {
  const auto it = slots_.find(id);
  if (it == slots_.end()) return std::nullopt;
  return *it;
}

bool Room::has_object(std::string_view id) const { return find(id).has_value(); }

absl::Status Room::create_object(const ObjectSpec& spec) {
  if (spec.id.empty()) {
    return absl::InvalidArgumentError("object id must not be empty");
  }
  auto q = math::check_unit_quat(spec.orientation, "orientation");
  if (!q.ok()) return absl::InvalidArgumentError(q.error().to_string());
  auto speed = math::check_non_negative(spec.max_speed_rad_per_s, "max_speed");
  if (!speed.ok()) return absl::InvalidArgumentError(speed.error().to_string());
  if (spec.position) {
    auto p = math::check_finite(*spec.position, "position");
    if (!p.ok()) return absl::InvalidArgumentError(p.error().to_string());
  }
  if (slots_.contains(std::string_view(spec.id))) {
    return absl::AlreadyExistsError("object '" + spec.id +
                                    "' already exists in room '" + id_ + "'");
  }
  if (objects_.size() >= limits_.max_objects) {
    return absl::ResourceExhaustedError(
        "room '" + id_ + "' has " + std::to_string(objects_.size()) +
        " objects, the configured maximum per room");
  }
  const auto slot = static_cast<std::uint32_t>(objects_.size());
  ObjectIndex index = next_index_;
  if (free_indexes_.empty()) {
    ++next_index_;
  } else {
    std::pop_heap(free_indexes_.begin(), free_indexes_.end(), std::greater<>());
    index = free_indexes_.back();
    free_indexes_.pop_back();
  }
  Object o;
  o.orientation = to_float(*q);
  o.target = o.orientation;  // at rest where it is created
  o.max_speed = static_cast<float>(*speed);
  o.last_changed = last_tick_;
  if (!spec.owner.empty() || spec.position) extras_[slot] = Extra{spec.owner, spec.position};
  created_.push_back(spec.id);
  objects_.push_back(o);
  ids_.push_back(spec.id);
  indexes_.push_back(index);
  created_for_.push_back(last_tick_ + 1);
  motion_since_.push_back(last_tick_ + 1);
  slots_.insert(slot);  // after the push: hashing reads ids_[slot]
  return absl::OkStatus();
}

absl::Status Room::delete_object(std::string_view id) {
  const auto slot = find(id);
  if (!slot) {
    return absl::NotFoundError("object '" + std::string(id) +
                               "' not found in room '" + id_ + "'");
  }
  // Deleted again after a re-creation in the same tick: one removal.
  if (deleted_.insert_or_assign(std::string(id), pending_.size()).second) {
    removed_.push_back(Removed{std::string(id), indexes_[*slot]});
  }
  // The index is free at once: an object created before the next tick may
  // take it (a reader applies removals first, then new indexes).
  free_indexes_.push_back(indexes_[*slot]);
  std::push_heap(free_indexes_.begin(), free_indexes_.end(), std::greater<>());
  remove_slot(*slot);
  return absl::OkStatus();
}

void Room::remove_slot(std::uint32_t slot) {
  end_turn(slot, last_tick_);
  // Each erase and insert hashes the id its slot holds at that moment.
  slots_.erase(slot);
  extras_.erase(slot);
  const auto last = static_cast<std::uint32_t>(objects_.size() - 1);
  if (slot != last) {
    slots_.erase(last);
    objects_[slot] = objects_[last];
    ids_[slot] = std::move(ids_[last]);
    indexes_[slot] = indexes_[last];
    created_for_[slot] = created_for_[last];
    motion_since_[slot] = motion_since_[last];
    slots_.insert(slot);
    if (auto node = extras_.extract(last); !node.empty()) {
      node.key() = slot;
      extras_.insert(std::move(node));
    }
    if (objects_[slot].turn >= 0) {
      // The turn set keys turns by slot.
      turns_.set_key(static_cast<math::TurnSet::Index>(objects_[slot].turn), slot);
    }
  }
  objects_.pop_back();
  ids_.pop_back();
  indexes_.pop_back();
  created_for_.pop_back();
  motion_since_.pop_back();
}

void Room::end_turn(std::uint32_t slot, Tick moved_at) {
  Object& o = objects_[slot];
  if (o.turn < 0) return;
  const auto i = static_cast<math::TurnSet::Index>(o.turn);
  o.orientation = turns_.orientation_f(i);
  o.last_changed = moved_at;
  turns_.erase(i);
  o.turn = -1;
  if (i < turns_.size()) objects_[turns_.key(i)].turn = static_cast<std::int32_t>(i);
}

glm::quat Room::orientation_of(std::uint32_t slot) const noexcept {
  const Object& o = objects_[slot];
  return o.turn < 0 ? o.orientation
                    : turns_.orientation_f(static_cast<math::TurnSet::Index>(o.turn));
}

Tick Room::last_changed_of(std::uint32_t slot) const noexcept {
  // A turn moves its object in every tick from the one that starts it, and
  // ends (writing last_changed back) in the tick it arrives.
  const Object& o = objects_[slot];
  return o.turn < 0 ? o.last_changed : last_tick_;
}

absl::StatusOr<ObjectInfo> Room::get_object(std::string_view id) const {
  const auto slot = find(id);
  if (!slot) {
    return absl::NotFoundError("object '" + std::string(id) +
                               "' not found in room '" + id_ + "'");
  }
  return info(*slot);
}

absl::StatusOr<std::optional<math::Vec3>> Room::position(std::string_view id) const {
  const auto slot = find(id);
  if (!slot) {
    return absl::NotFoundError("object '" + std::string(id) +
                               "' not found in room '" + id_ + "'");
  }
  const auto it = extras_.find(*slot);
  if (it == extras_.end()) return std::optional<math::Vec3>();
  return it->second.position;
}

absl::StatusOr<Room::Labels> Room::labels(std::string_view id) const {
  const auto slot = find(id);
  if (!slot) {
    return absl::NotFoundError("object '" + std::string(id) +
                               "' not found in room '" + id_ + "'");
  }
  const auto it = extras_.find(*slot);
  if (it == extras_.end()) return Labels{};
  return Labels{it->second.owner, it->second.position};
}

absl::StatusOr<ObjectIndex> Room::index_of(std::string_view id) const {
  const auto slot = find(id);
  if (!slot) {
    return absl::NotFoundError("object '" + std::string(id) +
                               "' not found in room '" + id_ + "'");
  }
  return indexes_[*slot];
}

ObjectInfo Room::info(std::uint32_t slot) const {
  const Object& o = objects_[slot];
  const glm::quat now = orientation_of(slot);
  const math::Quat orientation = to_double(now);
  const math::Quat t = to_double(o.target);
  const math::Quat target = glm::dot(orientation, t) < 0 ? -t : t;
  const auto it = extras_.find(slot);
  const Extra* extra = it == extras_.end() ? nullptr : &it->second;
  return ObjectInfo{ids_[slot],
                    orientation,
                    target,
                    o.turn < 0 && same_orientation(now, o.target),
                    o.max_speed,
                    extra ? extra->owner : std::string(),
                    extra ? extra->position : std::nullopt,
                    last_changed_of(slot)};
}

std::vector<ObjectInfo> Room::list_objects(std::string_view after,
                                           std::size_t limit) const {
  std::vector<std::uint32_t> matching;
  for (std::uint32_t slot = 0; slot < ids_.size(); ++slot) {
    if (ids_[slot] > after) matching.push_back(slot);
  }
  const std::size_t n = std::min(limit, matching.size());
  std::partial_sort(matching.begin(), matching.begin() + static_cast<std::ptrdiff_t>(n),
                    matching.end(),
                    [this](std::uint32_t a, std::uint32_t b) { return ids_[a] < ids_[b]; });
  std::vector<ObjectInfo> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(info(matching[i]));
  return out;
}

absl::Status Room::enqueue(Command command) {
  if (!has_object(command.object_id)) {
    return absl::NotFoundError("object '" + command.object_id +
                               "' not found in room '" + id_ + "'");
  }
  if (pending_.size() >= limits_.max_pending_commands) {
    return absl::ResourceExhaustedError(
        "room '" + id_ + "' has " + std::to_string(pending_.size()) +
        " commands waiting for the next tick, the configured maximum");
  }
  pending_.push_back(std::move(command));
  return absl::OkStatus();
}

absl::Status Room::enqueue_all(std::vector<Command> commands, std::uint64_t source) {
  for (const Command& c : commands) {
    if (!has_object(c.object_id)) {
      return absl::NotFoundError("object '" + c.object_id +
                                 "' not found in room '" + id_ + "'");
    }
  }
  if (pending_.size() + commands.size() > limits_.max_pending_commands) {
    return absl::ResourceExhaustedError(
        "room '" + id_ + "' cannot queue " + std::to_string(commands.size()) +
        " more commands (" + std::to_string(pending_.size()) +
        " waiting, configured maximum " +
        std::to_string(limits_.max_pending_commands) + ")");
  }
  const std::size_t mine = pending_from(source);
  if (mine + commands.size() > limits_.max_pending_per_source) {
    return absl::ResourceExhaustedError(
        "room '" + id_ + "' cannot queue " + std::to_string(commands.size()) +
        " more commands from this client (" + std::to_string(mine) +
        " of its commands waiting, configured maximum per client " +
        std::to_string(limits_.max_pending_per_source) + ")");
  }
  pending_by_source_[source] = static_cast<std::uint32_t>(mine + commands.size());
  for (Command& c : commands) pending_.push_back(std::move(c));
  return absl::OkStatus();
}

std::size_t Room::pending_from(std::uint64_t source) const {
  const auto it = pending_by_source_.find(source);
  return it == pending_by_source_.end() ? 0 : it->second;
}

void Room::apply(const Command& command, std::size_t index) {
  // Commands were checked against the objects when queued; an object
  // deleted since has nothing left to apply to, and one created again with
  // its id is another object: the commands queued before the deletion are
  // not for it. Only ids deleted since the last tick need the check.
  const auto slot = find(command.object_id);
  if (!slot) return;
  if (!deleted_.empty()) {
    const auto it = deleted_.find(command.object_id);
    if (it != deleted_.end() && index < it->second) return;
  }
  Object& o = objects_[*slot];
  std::visit(Visitor{
                 [&](const AbsoluteTarget& t) { o.target = to_float(t.orientation); },
                 [&](const RelativeTarget& t) {
                   const math::Quat current = to_double(o.target);
                   o.target = to_float(t.frame == RelativeFrame::kWorld
                                           ? math::compose(current, t.rotation)
                                           : math::compose(t.rotation, current));
                   if (t.snap) {
                     begin_snap(*slot);
                     o.orientation = o.target;
                   }
                 },
                 [&](const Snap& s) {
                   begin_snap(*slot);
                   o.target = to_float(s.orientation);
                   o.orientation = o.target;
                 },
                 [&](const SetSpeed& s) {
                   o.max_speed = static_cast<float>(s.max_speed_rad_per_s);
                 },
             },
             command.kind);
  dirty_.push_back(*slot);  // deduplicated by the tick
}

void Room::begin_snap(std::uint32_t slot) {
  snaps_.push_back(SnapRecord{slot, orientation_of(slot), last_changed_of(slot)});
  end_turn(slot, last_tick_);
}

void Room::start_or_stop_turn(std::uint32_t slot) {
  Object& o = objects_[slot];
  const double max_angle =
      static_cast<double>(o.max_speed) * (static_cast<double>(period().count()) * 1e-9);
  const bool needs_turn = max_angle > 0 && !same_orientation(orientation_of(slot), o.target);
  if (!needs_turn) {
    // Stopped where the previous tick left it.
    end_turn(slot, last_tick_);
    return;
  }
  if (o.turn >= 0) {
    // Restart from where the turn is now: the new target or speed applies
    // from this tick on.
    turns_.restart(static_cast<math::TurnSet::Index>(o.turn), to_double(o.target), max_angle);
  } else {
    o.turn = static_cast<std::int32_t>(
        turns_.add(slot, to_double(o.orientation), to_double(o.target), max_angle));
  }
}

TickStats Room::run_tick(Tick tick, Nanos server_time, std::uint64_t missed,
                         FrameSink& sink) {
  // 0. The ticks skipped before this one (an overrun) moved every turn too:
  // an orientation is a function of the tick number, so an overloaded server
  // sends fewer frames but never slows objects down. Commands received
  // meanwhile apply from this tick.
  std::size_t arrived = 0;
  if (missed > 0 && !turns_.empty()) {
    constexpr std::uint64_t kMax = static_cast<std::uint64_t>(math::TurnSet::kMaxSteps);
    arrived += turns_.step(static_cast<std::int32_t>(std::min<std::uint64_t>(missed, kMax)));
  }

  // 1. Commands, in arrival order.
  applying_.swap(pending_);
  pending_by_source_.clear();
  for (std::size_t i = 0; i < applying_.size(); ++i) apply(applying_[i], i);
  deleted_.clear();
  // Each touched object once, in slot order (deterministic either way).
  std::sort(dirty_.begin(), dirty_.end());
  dirty_.erase(std::unique(dirty_.begin(), dirty_.end()), dirty_.end());
  // Stable: an object's first snap of the tick comes first, with the state
  // the previous frames left it in.
  const auto by_slot = [](const SnapRecord& a, const SnapRecord& b) { return a.slot < b.slot; };
  std::stable_sort(snaps_.begin(), snaps_.end(), by_slot);
  std::vector<std::uint32_t> snapped;
  for (const std::uint32_t slot : dirty_) {
    Object& o = objects_[slot];
    // A command may leave the motion as it was (a speed an object at rest
    // does not use); reporting it again costs a few bytes, missing one a
    // wrong object.
    motion_since_[slot] = tick;
    // A snap ended any turn (apply()); a target that came after it in this
    // tick starts a new one from the snapped orientation, and the moving
    // objects' loop announces it.
    start_or_stop_turn(slot);
    if (o.turn >= 0) continue;
    const auto snap = std::lower_bound(snaps_.begin(), snaps_.end(),
                                       SnapRecord{slot, {}, 0}, by_slot);
    if (snap == snaps_.end() || snap->slot != slot) continue;
    if (same_orientation(o.orientation, snap->orientation)) {
      // Snapped to where it was (q or -q): no change, so no frame entry,
      // and the bits and tick the frames last carried stay.
      o.orientation = snap->orientation;
      o.last_changed = snap->last_changed;
    } else {
      o.last_changed = tick;
      snapped.push_back(slot);
    }
  }
  dirty_.clear();
  snaps_.clear();
  const std::size_t applied = applying_.size();
  applying_.clear();

  // 2. One step for every moving object.
  arrived += turns_.step();

  // 3. The frame.
  sink.begin(tick, server_time);
  for (const Removed& r : removed_) sink.removed(r.id, r.index);
  // Created (and still there, perhaps created again): new indexes first.
  created_slots_.clear();
  for (const std::string& id : created_) {
    if (const auto slot = find(id)) {
      sink.indexed(indexes_[*slot], id);
      created_slots_.push_back(*slot);
    }
  }
  std::size_t changed = 0;
  for (const std::uint32_t slot : created_slots_) {
    Object& o = objects_[slot];
    // Moving and snapped objects are announced below.
    if (o.turn < 0 && o.last_changed != tick) {
      o.last_changed = tick;
      sink.object(ids_[slot], indexes_[slot], o.orientation);
      ++changed;
    }
  }
  for (const std::uint32_t slot : snapped) {
    sink.object(ids_[slot], indexes_[slot], objects_[slot].orientation);
    ++changed;
  }
  // The hot loop of a big room: a turn, an id and an index per moving
  // object, nothing written (see Object).
  for (math::TurnSet::Index i = 0; i < turns_.size(); ++i) {
    const std::uint32_t slot = turns_.key(i);
    sink.object(ids_[slot], indexes_[slot], turns_.orientation_f(i));
  }
  changed += turns_.size();
  sink.end();
  // Arrived turns leave the set; walking backwards keeps the indices of the
  // turns not yet visited valid as erase() moves the last one forward.
  if (arrived > 0) {
    for (auto i = static_cast<math::TurnSet::Index>(turns_.size()); i-- > 0;) {
      if (turns_.arrived(i)) end_turn(turns_.key(i), tick);
    }
  }
  created_.clear();
  // A burst of creations (a big room being filled) must not keep its ids'
  // worth of capacity for the life of the room.
  if (created_.capacity() > 4096) std::vector<std::string>().swap(created_);
  for (Removed& r : removed_) {
    removal_log_.push_back(Removal{tick, std::move(r.id), r.index});
  }
  while (removal_log_.size() > limits_.removal_log) {
    removal_log_horizon_ = removal_log_.front().tick;
    removal_log_.pop_front();
  }
  removed_.clear();
  last_tick_ = tick;
  return TickStats{tick, Nanos(0), missed, applied, changed, turns_.size()};
}

std::optional<TickStats> Room::tick_if_due(Nanos now, FrameSink& sink) {
  const auto due = schedule_.poll(now);
  if (!due) return std::nullopt;
  TickStats stats = run_tick(due->tick, due->deadline, due->missed, sink);
  stats.lateness = due->lateness;
  return stats;
}

template <typename Sink>
void Room::report_removals_and_indexes(Tick since, Sink& sink) const {
  // An id deleted, re-created and deleted again is in the log more than
  // once: a frame lists it once.
  absl::flat_hash_set<std::string_view> removed;
  // The log is in tick order: a frame of every tick (SEGMENTS) reads only
  // its own tick's removals, not the whole log.
  const auto first = std::partition_point(removal_log_.begin(), removal_log_.end(),
                                          [since](const Removal& r) { return r.tick <= since; });
  for (auto r = first; r != removal_log_.end(); ++r) {
    // The first removal of an id after `since` is the one a reader at
    // `since` knows (with the index it knew); a later one is of an object
    // created after `since`, which it never saw.
    if (removed.insert(r->id).second) sink.removed(r->id, r->index);
  }
  // The reader knows the index of every object that existed at `since`.
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) {
    if (created_for_[slot] > since) sink.indexed(indexes_[slot], ids_[slot]);
  }
}

bool Room::changes_since(Tick since, FrameSink& sink) const {
  if (since < removal_log_horizon_) return false;
  sink.begin(last_tick_, schedule_.deadline(last_tick_));
  report_removals_and_indexes(since, sink);
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) {
    if (last_changed_of(slot) > since) {
      sink.object(ids_[slot], indexes_[slot], orientation_of(slot));
    }
  }
  sink.end();
  return true;
}

void Room::snapshot(FrameSink& sink) const {
  sink.begin(last_tick_, schedule_.deadline(last_tick_));
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) sink.indexed(indexes_[slot], ids_[slot]);
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) {
    sink.object(ids_[slot], indexes_[slot], orientation_of(slot));
  }
  sink.end();
}

Motion Room::motion_of(std::uint32_t slot) const {
  const Object& o = objects_[slot];
  Motion m;
  m.orientation = orientation_of(slot);
  if (o.turn < 0) return m;
  const auto i = static_cast<math::TurnSet::Index>(o.turn);
  m.turning = true;
  m.start = turns_.start_f(i);
  m.target = turns_.target_f(i);
  m.steps = turns_.steps_to_arrive(i);
  m.origin = static_cast<std::int64_t>(last_tick_) - turns_.steps_taken(i);
  // The arc as 4-vectors, by atan2 (acos loses half the digits near 0),
  // from the floats the turn steps from: the phase reaches it on arrival.
  const glm::dquat s(m.start), t(m.target);
  const double arc = 2 * std::atan2(glm::length(s - t), glm::length(s + t));
  m.fraction_per_step = arc > 0 ? turns_.phase_per_step(i) / arc : 1.0;
  return m;
}

bool Room::motions_since(Tick since, MotionSink& sink, KeyframeCursor* keyframes) const {
  if (since < removal_log_horizon_) return false;
  sink.begin(last_tick_, schedule_.deadline(last_tick_));
  report_removals_and_indexes(since, sink);
  const auto n = static_cast<std::uint32_t>(objects_.size());
  for (std::uint32_t slot = 0; slot < n; ++slot) {
    if (motion_since_[slot] > since) sink.motion(ids_[slot], indexes_[slot], motion_of(slot));
  }
  if (keyframes != nullptr && n > 0) {
    std::uint32_t slot = keyframes->next % n;
    for (std::size_t i = 0; i < std::min<std::size_t>(keyframes->count, n); ++i) {
      // Those reported above already have their motion in this frame.
      if (motion_since_[slot] <= since) sink.motion(ids_[slot], indexes_[slot], motion_of(slot));
      slot = slot + 1 == n ? 0 : slot + 1;
    }
    keyframes->next = slot;
  }
  sink.end();
  return true;
}

void Room::motion_snapshot(MotionSink& sink) const {
  sink.begin(last_tick_, schedule_.deadline(last_tick_));
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) sink.indexed(indexes_[slot], ids_[slot]);
  for (std::uint32_t slot = 0; slot < objects_.size(); ++slot) {
    sink.motion(ids_[slot], indexes_[slot], motion_of(slot));
  }
  sink.end();
}

}  // namespace rotsync::core
