// Room: a set of objects that tick together (a match, a world).
//
// An object has an orientation, a target, and a maximum angular speed. Each
// tick, the room
//   1. applies the commands received since the previous tick, in arrival
//      order (for an object's target the last one wins; relative rotations
//      compose in order; a snap sets the orientation at once; one to
//      where the object already is, q or -q, changes nothing),
//   2. advances every moving object toward its target by at most
//      max_speed * period of true 3D angle (rotsync::math::TurnSet, closed
//      form from the start of each turn, so nothing drifts); a tick after
//      skipped ones (run_tick's `missed`) first advances the turns by the
//      skipped ticks' steps, before its commands apply, so an orientation is
//      a function of the tick number whatever the server skipped,
//   3. reports to a FrameSink the objects whose orientation changed in this
//      tick, and the objects created and deleted since the previous tick
//      (an id at most once among the deletions; an id deleted and created
//      again is both deleted and created: a reader applies the deletions
//      first).
// Objects at rest cost nothing per tick.
//
// Units: radians, radians per second; time in nanoseconds of the server's
// monotonic clock, passed in by the caller (the room never reads a clock).
//
// Thread-safety: none. rotsyncd guards each room with a mutex of its own;
// tests drive a room from one thread.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <absl/container/flat_hash_map.h>
#include <absl/container/flat_hash_set.h>
#include <absl/hash/hash.h>
#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <glm/ext/quaternion_float.hpp>
#include <glm/ext/vector_float3.hpp>

#include "rotsync/math/turn_set.h"
#include "rotsync/math/types.h"
#include "server/core/clock.h"
#include "server/core/target.h"
#include "server/core/tick_schedule.h"

namespace rotsync::core {

struct ObjectSpec {
  std::string id;
  math::Quat orientation = math::identity();  // unit
  double max_speed_rad_per_s = 0;              // finite, >= 0
  std::string owner;                           // free-form label, may be empty
  std::optional<math::Vec3> position;          // for look-at-point targets
};

struct ObjectInfo {
  std::string id;
  math::Quat orientation;  // as of the last tick
  math::Quat target;       // sign-aligned with the orientation
  bool at_target;          // not moving: orientation == target
  double max_speed_rad_per_s;
  std::string owner;
  std::optional<math::Vec3> position;
  Tick last_changed_tick;  // tick whose frame last carried a new orientation
};

// An object's index in its room: a small number the room gives it at its
// creation and keeps for it until its deletion, then gives to a later
// object (the smallest free index first). Compact frames name objects by
// index instead of by id.
using ObjectIndex = std::uint32_t;

// Receives one tick's frame, or a snapshot, object by object. The room calls
// it synchronously from tick() / snapshot(); ids are valid only during the
// call. A frame reports, in this order: its removed ids, each once (with
// the index the object had); the indexes a reader may not know yet
// (indexed(): objects created since the previous frame: the previous tick,
// or changes_since()'s `since`; every object of a snapshot); then its
// objects. An id both removed and
// reported as an object was deleted and created again (a reader applies
// the removals first).
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void begin(Tick tick, Nanos server_time) = 0;
  virtual void removed(std::string_view id, ObjectIndex index) = 0;
  // From this frame on, `index` stands for `id`. Readers by id ignore it.
  virtual void indexed(ObjectIndex /*index*/, std::string_view /*id*/) {}
  virtual void object(std::string_view id, ObjectIndex index, const glm::quat& orientation) = 0;
  virtual void end() = 0;
};

// An object's motion, as SEGMENTS frames carry it: at rest, or a turn
// whose orientation at tick T is step k = T - origin of rotsync::math::
// TurnSet's closed form (the target from step `steps` on).
struct Motion {
  bool turning = false;
  glm::quat orientation{1, 0, 0, 0};  // at the frame's tick (at rest: always)
  // Turning only: the turn as the room steps it (float, as stored; the
  // target sign-aligned with the start), and the fraction of the arc from
  // start to target it covers per step (step k is slerp(start, target,
  // k * fraction), up to float rounding).
  std::int64_t origin = 0;  // -1 for a turn started at tick 0
  glm::quat start{1, 0, 0, 0};
  glm::quat target{1, 0, 0, 0};
  double fraction_per_step = 1;
  std::int32_t steps = 1;
};

// Receives objects' motions (Room::motions_since, motion_snapshot), with
// removals and new indexes in the order and with the meaning FrameSink
// gives them. Called synchronously; ids valid only during the call.
class MotionSink {
 public:
  virtual ~MotionSink() = default;
  virtual void begin(Tick tick, Nanos server_time) = 0;
  virtual void removed(std::string_view id, ObjectIndex index) = 0;
  virtual void indexed(ObjectIndex index, std::string_view id) = 0;
  virtual void motion(std::string_view id, ObjectIndex index, const Motion& motion) = 0;
  virtual void end() = 0;
};

// A round-robin over a room's objects, for motions_since's keyframes: the
// next `count` objects from `next` (a position in the room's storage,
// wrapping; objects move in it when others are deleted, so "every object
// in turn" holds up to those moves).
struct KeyframeCursor {
  std::uint32_t next = 0;
  std::size_t count = 0;
};

struct RoomLimits {
  std::uint32_t max_objects = 100'000;
  std::uint32_t max_pending_commands = 1'000'000;
  // Of those, queued by one source (enqueue_all's `source`: one client), so
  // that no client can fill the room's queue for the others.
  std::uint32_t max_pending_per_source = 1'000'000;
  // Deletions remembered for changes_since().
  std::uint32_t removal_log = 4096;
};

struct TickStats {
  Tick tick;
  Nanos lateness;            // start of the tick's work minus its deadline
  std::uint64_t missed;      // ticks skipped before this one (overrun)
  std::size_t commands;      // applied in this tick
  std::size_t changed;       // objects in the frame
  std::size_t moving;        // objects still turning after this tick
};

class Room {
 public:
  // Precondition: 1 <= tick_hz <= 240 (validated by the caller's config).
  Room(std::string id, double tick_hz, Nanos start, RoomLimits limits = {});
  // Not copyable or movable: slots_ refers to ids_.
  Room(const Room&) = delete;
  Room& operator=(const Room&) = delete;

  const std::string& id() const noexcept { return id_; }
  double tick_hz() const noexcept { return tick_hz_; }
  Nanos period() const noexcept { return schedule_.period(); }
  std::size_t object_count() const noexcept { return objects_.size(); }
  std::size_t moving_count() const noexcept { return turns_.size(); }
  // The last tick run (0 before the first).
  Tick last_tick() const noexcept { return last_tick_; }
  const TickSchedule& schedule() const noexcept { return schedule_; }

  // INVALID_ARGUMENT for a bad spec, ALREADY_EXISTS, RESOURCE_EXHAUSTED at
  // limits.max_objects. The object appears in the next tick's frame.
  absl::Status create_object(const ObjectSpec& spec);
  // NOT_FOUND. The deletion appears in the next tick's frame. Commands
  // queued for the object are dropped with it: an object created again
  // with the same id before the next tick starts from its creation state.
  absl::Status delete_object(std::string_view id);
  absl::StatusOr<ObjectInfo> get_object(std::string_view id) const;
  // Ordered by id, from the first id greater than `after` (pagination),
  // at most `limit` objects.
  std::vector<ObjectInfo> list_objects(std::string_view after,
                                       std::size_t limit) const;
  bool has_object(std::string_view id) const;
  // The object's position, for resolving a look-at-point target.
  absl::StatusOr<std::optional<math::Vec3>> position(std::string_view id) const;
  // What the service needs of an object to accept a target for it: its
  // owner label (empty when it has none; valid until the room changes) and
  // its position. NOT_FOUND.
  struct Labels {
    std::string_view owner;
    std::optional<math::Vec3> position;
  };
  absl::StatusOr<Labels> labels(std::string_view id) const;
  // The object's index (see ObjectIndex); NOT_FOUND.
  absl::StatusOr<ObjectIndex> index_of(std::string_view id) const;

  // Queues a command for the next tick. NOT_FOUND for an unknown object,
  // RESOURCE_EXHAUSTED when limits.max_pending_commands are queued; nothing
  // is queued then. Precondition: the command's values are valid (unit
  // quaternions, finite speeds >= 0): the boundary checks them.
  absl::Status enqueue(Command command);
  // All or nothing: either every command is queued or none is (the first
  // unknown object is named in the status). `source` identifies who sent
  // them (a client; 0 for in-process callers): RESOURCE_EXHAUSTED when the
  // source would hold more than limits.max_pending_per_source of them.
  absl::Status enqueue_all(std::vector<Command> commands, std::uint64_t source = 0);
  // Commands queued for the next tick, in all and from one source.
  std::size_t pending_count() const noexcept { return pending_.size(); }
  std::size_t pending_from(std::uint64_t source) const;
  const RoomLimits& limits() const noexcept { return limits_; }

  // Runs the tick due at `now`, if any (see TickSchedule), and reports its
  // frame to `sink`. Returns nothing when no tick is due.
  std::optional<TickStats> tick_if_due(Nanos now, FrameSink& sink);
  // Runs one tick with the given number and time, whatever the schedule
  // says (for callers that schedule many rooms themselves, and tests).
  TickStats run_tick(Tick tick, Nanos server_time, std::uint64_t missed,
                     FrameSink& sink);

  // Every object's current orientation as one frame at the last tick (what
  // a new subscriber starts from).
  void snapshot(FrameSink& sink) const;

  // What a subscriber whose last frame was tick `since` has missed, as one
  // frame at the last tick: every object whose orientation changed (or that
  // was created) after `since`, and every object deleted after it (each id
  // once; one deleted and created again is in both lists). Returns
  // false, reporting nothing, when deletions that old are no longer
  // remembered (limits.removal_log entries are kept): the subscriber then
  // needs a snapshot. Cost: one pass over the room's objects.
  bool changes_since(Tick since, FrameSink& sink) const;

  // Motions (SEGMENTS): as changes_since, one frame at the last tick, with
  // the motion of every object whose motion changed (a turn started or
  // ended early, a snap, a creation) after `since`; a turn's arrival is no
  // change (a reader computes it). With `keyframes`, also the motions of
  // keyframes->count other objects from keyframes->next on, which is
  // advanced. False, reporting nothing, when removals that old are
  // forgotten. Cost: one pass over the room's objects.
  bool motions_since(Tick since, MotionSink& sink, KeyframeCursor* keyframes = nullptr) const;
  // Every object's motion as one frame at the last tick.
  void motion_snapshot(MotionSink& sink) const;

 private:
  // Per object, kept small (48 bytes, plus its id in ids_): a tick walks
  // the moving ones, and a room may hold a million. While an object turns,
  // its current orientation lives in turns_ (written there by each step)
  // and `orientation` / `last_changed` here are stale: orientation_of() and
  // last_changed_of() read the right one, and ending a turn writes both
  // back. So a tick touches a moving object's turn and its id only. The
  // owner and position, which most objects lack, live in extras_.
  struct Object {
    glm::quat orientation;  // float storage: what frames carry
    glm::quat target;       // float too: "arrived" compares bit for bit
    Tick last_changed = 0;
    float max_speed = 0;
    std::int32_t turn = -1;  // index in turns_, -1 at rest
  };
  static_assert(sizeof(Object) == 48, "a tick walks a million of them: keep 48 bytes");
  struct Extra {
    std::string owner;
    std::optional<math::Vec3> position;
  };
  // slots_ holds slot numbers and finds them by id: hashing and comparing
  // go through ids_[slot], so an id is stored once (4 bytes of index per
  // object in the set, instead of a second copy of the id).
  struct SlotHash {
    using is_transparent = void;
    const std::vector<std::string>* ids;
    std::size_t operator()(std::uint32_t slot) const { return (*this)((*ids)[slot]); }
    std::size_t operator()(std::string_view id) const {
      return absl::Hash<absl::string_view>{}(absl::string_view(id.data(), id.size()));
    }
  };
  struct SlotEq {
    using is_transparent = void;
    const std::vector<std::string>* ids;
    bool operator()(std::uint32_t a, std::uint32_t b) const { return a == b; }
    bool operator()(std::uint32_t a, std::string_view id) const { return (*ids)[a] == id; }
    bool operator()(std::string_view id, std::uint32_t a) const { return (*ids)[a] == id; }
  };

  // `index`: the command's position in the tick's list.
  void apply(const Command& command, std::size_t index);
  void start_or_stop_turn(std::uint32_t slot);
  // Ends the object's turn, if any, keeping the orientation it reached;
  // `moved_at` is the tick of that orientation's frame.
  void end_turn(std::uint32_t slot, Tick moved_at);
  // Records the object's state, then ends its turn (a snap follows).
  void begin_snap(std::uint32_t slot);
  void remove_slot(std::uint32_t slot);
  glm::quat orientation_of(std::uint32_t slot) const noexcept;
  Tick last_changed_of(std::uint32_t slot) const noexcept;
  // The object's motion now (after the last tick).
  Motion motion_of(std::uint32_t slot) const;
  // Reports the removals after `since` (each id once) and the indexes
  // given after it, to a FrameSink or a MotionSink.
  template <typename Sink>
  void report_removals_and_indexes(Tick since, Sink& sink) const;
  ObjectInfo info(std::uint32_t slot) const;
  std::optional<std::uint32_t> find(std::string_view id) const;

  std::string id_;
  double tick_hz_;
  RoomLimits limits_;
  TickSchedule schedule_;
  Tick last_tick_ = 0;

  std::vector<Object> objects_;  // by slot
  std::vector<std::string> ids_;  // by slot, the one copy of each id
  std::vector<ObjectIndex> indexes_;  // by slot (apart from Object: frames read it, ticks don't)
  // By slot: the first tick whose frame can carry the object's creation (a
  // reader whose last frame is older has not seen its index).
  std::vector<Tick> created_for_;
  // By slot: the first tick whose frame carries the object's current
  // motion (see Motion; a turn's arrival does not change it).
  std::vector<Tick> motion_since_;
  std::vector<ObjectIndex> free_indexes_;  // a min-heap: the smallest is given first
  ObjectIndex next_index_ = 0;             // never given yet, from here on
  absl::flat_hash_set<std::uint32_t, SlotHash, SlotEq> slots_{
      0, SlotHash{&ids_}, SlotEq{&ids_}};
  absl::flat_hash_map<std::uint32_t, Extra> extras_;  // by slot, only objects with either
  math::TurnSet turns_;
  std::vector<Command> pending_;
  // Queued commands by source, until the tick applies them.
  absl::flat_hash_map<std::uint64_t, std::uint32_t> pending_by_source_;
  std::vector<Command> applying_;  // the tick's commands (keeps its capacity)
  std::vector<std::uint32_t> dirty_;     // slots touched by this tick's commands
  // A snap by this tick's commands, with the object's state before it: a
  // snap that leaves the object where it was is no change.
  struct SnapRecord {
    std::uint32_t slot;
    glm::quat orientation;  // as the last frame carried it
    Tick last_changed;
  };
  std::vector<SnapRecord> snaps_;        // in command order
  std::vector<std::string> created_;     // ids created since the last tick
  std::vector<std::uint32_t> created_slots_;  // the tick's: those still there (keeps capacity)
  struct Removed {
    std::string id;
    ObjectIndex index;
  };
  std::vector<Removed> removed_;         // deleted since the last tick
  // The same ids, each with the number of commands queued before its
  // latest deletion: those were sent to the deleted object, and an object
  // created again with its id before the tick must not receive them.
  // (A per-object incarnation number would cost 8 bytes per object: it
  // does not fit in Object's padding.)
  absl::flat_hash_map<std::string, std::size_t> deleted_;
  struct Removal {
    Tick tick;  // the first tick whose frame carried it
    std::string id;
    ObjectIndex index;
  };
  std::deque<Removal> removal_log_;      // oldest first, bounded
  Tick removal_log_horizon_ = 0;         // removals at or before it forgotten
};

}  // namespace rotsync::core
