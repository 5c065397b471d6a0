// InterpolatedRoom: a stream's objects shown a little in the past, slerped
// between the frames around the render time (netcode's "render 100 ms
// behind and interpolate between snapshots"). The same view as the Python
// and Node clients' InterpolatedRoom (same rules, same defaults).
//
// A frame comes every few ticks (20 a second at 60 Hz with
// frame_interval_ticks = 3) while a display draws at 60 to 144 Hz. The view
// runs `delay` behind the server (default: two frame intervals, so one late
// frame still leaves a frame on each side of the render time):
//
//   InterpolatedRoom room;
//   while (running) {                       // once per display frame
//     for (Frame& f : arrived) room.add_frame(f, std::chrono::system_clock::now());
//     const InterpolatedView view = room.sample(std::chrono::system_clock::now());
//     for (const auto& [id, o] : view.objects) draw(id, o.orientation);
//   }
//
// SEGMENTS frames (Frame::encoding kSegments) carry motions, not samples:
// each object's orientation is its motion evaluated exactly at the render
// time's tick, fractional (render time minus the delay, mapped to ticks by
// the frames' ticks and server times, or InterpolationOptions::tick_period).
// The default delay is then 2 ticks, not two frame intervals: nothing has
// to wait for the next frame, but a change (a new target) reaches the
// client a little after its tick, and 2 ticks let it arrive before it is
// shown. A change that comes later still takes over from its own tick (a
// turn from its origin, a rest from its frame's; not before the previous
// frame), the motions before it kept, so the view jumps only by what was
// shown wrong. Statuses: kInterpolated up to the newest frame's tick, then
// kExtrapolated (exact unless a change is on its way), kHeld before the
// first frame and while the tick period is unknown.
//
// Rules (as RoomState's, plus time):
//   * a SNAPSHOT replaces everything, history included; removals apply at
//     once, then creations and changes;
//   * an object absent from a frame did not change: it holds its previous
//     orientation until that frame's time;
//   * a DELTA more than 1.5 frame intervals after the previous frame
//     follows an idle gap (the server sends nothing while nothing changes):
//     the objects it changes hold until one interval before it;
//   * clock offset: local time minus server time, the smallest
//     received - server_time over the last `offset_window` frames (the
//     least-delayed frame; jitter only adds); set_clock_offset() fixes it;
//   * frame interval: the median of the last 15 differences between
//     consecutive frames that carry something (heartbeats left out), or
//     InterpolationOptions::frame_interval;
//   * past the newest frame: held there, or with max_extrapolation > 0 each
//     object's last step continued for at most that long, then held.
//
// Times: server times as the frames carry them (system_clock), local times
// on the caller's clock in the same type. Orientations: unit, sign-
// continuous along each object's history.
//
// A value type: no threads, no I/O; one thread at a time.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "rotsync/client/types.h"

namespace rotsync::client {

enum class SampleStatus {
  kInterpolated,  // between two samples (or a known hold)
  kHeld,          // no sample that far: the nearest one, unchanged
  kExtrapolated,  // past the newest frame, continuing the last step
};

struct InterpolatedObject {
  math::Quat orientation;
  SampleStatus status = SampleStatus::kHeld;
};

struct InterpolatedView {
  // The server time shown; unset before any frame.
  std::optional<std::chrono::system_clock::time_point> render_server_time;
  // Where that time is in the stream's window: kHeld before its oldest kept
  // frame (or before any) and past the newest without extrapolation.
  SampleStatus status = SampleStatus::kHeld;
  std::map<std::string, InterpolatedObject, std::less<>> objects;
};

struct InterpolationOptions {
  // How far behind the server to render; unset: two frame intervals.
  std::optional<std::chrono::nanoseconds> delay = std::nullopt;
  std::chrono::nanoseconds max_extrapolation{0};
  // The server time between frames (tick period x frame_interval_ticks);
  // unset: measured.
  std::optional<std::chrono::nanoseconds> frame_interval = std::nullopt;
  // SEGMENTS frames: the room's tick period; unset: measured from the
  // frames' ticks and server times.
  std::optional<std::chrono::nanoseconds> tick_period = std::nullopt;
  std::size_t history = 32;       // frames of samples kept per object, >= 2
  std::size_t offset_window = 64;  // frames the clock offset is the minimum over, >= 1
};

class InterpolatedRoom {
 public:
  // INVALID_ARGUMENT for a negative delay or extrapolation, a frame
  // interval <= 0, history < 2, offset_window < 1.
  static absl::StatusOr<InterpolatedRoom> create(InterpolationOptions options);
  InterpolatedRoom() : InterpolatedRoom(InterpolationOptions{}, 0) {}

  // Applies one frame received at `received` (local clock). Frames come in
  // order of server time (a SNAPSHOT may start anywhere): an older one is
  // INVALID_ARGUMENT and changes nothing.
  absl::Status add_frame(const Frame& frame, std::chrono::system_clock::time_point received);
  // Fixes local time minus server time; nullopt: measured again.
  void set_clock_offset(std::optional<std::chrono::nanoseconds> offset) { fixed_offset_ = offset; }

  std::optional<std::chrono::nanoseconds> clock_offset() const;
  std::optional<std::chrono::nanoseconds> frame_interval() const;
  // SEGMENTS: the tick period (set, or measured once two frames have come).
  std::optional<std::chrono::nanoseconds> tick_period() const;
  std::chrono::nanoseconds delay() const;  // 0 while the interval is unknown
  std::size_t size() const noexcept { return segments_ ? motions_.size() : tracks_.size(); }

  // Every object at server time render - clock_offset() - delay().
  InterpolatedView sample(std::chrono::system_clock::time_point render) const;
  // Every object at a server time, without offset or delay.
  InterpolatedView sample_at_server(std::chrono::system_clock::time_point server) const;

 private:
  InterpolatedRoom(InterpolationOptions options, int /*checked*/) : options_(options) {}
  using Ns = std::int64_t;  // nanoseconds since the epoch
  struct Track {
    std::vector<Ns> times;  // increasing
    std::vector<math::Quat> quats;  // each sign-aligned with the one before
  };
  InterpolatedObject at(const Track& track, Ns t) const;
  // SEGMENTS: each object's motions, each from the tick it is in force
  // from (increasing; the last `history`).
  using MotionTrack = std::deque<std::pair<std::uint64_t, ObjectMotion>>;
  absl::Status add_segments(const Frame& frame, Ns t);
  InterpolatedView sample_motions(Ns t) const;

  InterpolationOptions options_;
  std::map<std::string, Track, std::less<>> tracks_;
  std::deque<Ns> frame_times_;  // since the last SNAPSHOT, at most history
  std::optional<Ns> newest_;    // the last frame's server time
  std::deque<Ns> arrivals_;     // received - server, per frame
  std::deque<Ns> diffs_;        // between frames that carry something
  std::optional<Ns> last_content_;
  std::optional<std::chrono::nanoseconds> fixed_offset_;
  bool segments_ = false;  // the stream's frames are SEGMENTS
  std::map<std::string, MotionTrack, std::less<>> motions_;
  std::optional<std::pair<std::uint64_t, Ns>> first_tick_, newest_tick_;  // (tick, server time)
};

}  // namespace rotsync::client
