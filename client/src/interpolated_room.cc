#include "rotsync/client/interpolated_room.h"

#include <algorithm>
#include <cmath>

#include "rotsync/math/quaternion.h"

namespace rotsync::client {
namespace {

using Ns = std::int64_t;
constexpr double kGapIntervals = 1.5;
constexpr std::size_t kIntervalDiffs = 15;

Ns ns(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
std::chrono::system_clock::time_point at_ns(Ns n) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(n)));
}

}  // namespace

absl::StatusOr<InterpolatedRoom> InterpolatedRoom::create(InterpolationOptions o) {
  if (o.delay && o.delay->count() < 0) {
    return absl::InvalidArgumentError("delay must be >= 0, got " +
                                      std::to_string(o.delay->count()) + " ns");
  }
  if (o.max_extrapolation.count() < 0) {
    return absl::InvalidArgumentError("max_extrapolation must be >= 0, got " +
                                      std::to_string(o.max_extrapolation.count()) + " ns");
  }
  if (o.frame_interval && o.frame_interval->count() <= 0) {
    return absl::InvalidArgumentError("frame_interval must be > 0, got " +
                                      std::to_string(o.frame_interval->count()) + " ns");
  }
  if (o.history < 2) {
    return absl::InvalidArgumentError("history must be at least 2 frames, got " +
                                      std::to_string(o.history));
  }
  if (o.offset_window < 1) return absl::InvalidArgumentError("offset_window must be at least 1");
  if (o.tick_period && o.tick_period->count() <= 0) {
    return absl::InvalidArgumentError("tick_period must be > 0, got " +
                                      std::to_string(o.tick_period->count()) + " ns");
  }
  return InterpolatedRoom(o, 0);
}

absl::Status InterpolatedRoom::add_frame(const Frame& frame,
                                         std::chrono::system_clock::time_point received) {
  const Ns t = ns(frame.server_time);
  const bool snapshot = frame.kind == FrameKind::kSnapshot;
  std::optional<Ns> previous = newest_;
  if (previous && t < *previous && !snapshot) {
    return absl::InvalidArgumentError("frame at " + std::to_string(t) +
                                      " ns is older than the previous one (" +
                                      std::to_string(*previous) + " ns)");
  }
  arrivals_.push_back(ns(received) - t);
  if (arrivals_.size() > options_.offset_window) arrivals_.pop_front();
  if (frame.encoding == FrameEncoding::kSegments) return add_segments(frame, t);
  if (snapshot || !frame.objects.empty() || !frame.removed_object_ids.empty()) {
    if (last_content_ && t > *last_content_) {
      diffs_.push_back(t - *last_content_);
      if (diffs_.size() > kIntervalDiffs) diffs_.pop_front();
    }
    last_content_ = t;
  }
  if (snapshot) {
    tracks_.clear();
    frame_times_.clear();
    previous.reset();
  }
  std::optional<Ns> hold = previous;
  const auto interval = frame_interval();
  if (frame.kind == FrameKind::kDelta && previous && interval &&
      static_cast<double>(t - *previous) > kGapIntervals * static_cast<double>(interval->count())) {
    hold = t - interval->count();  // idle until the frame slot before this one
  }
  frame_times_.push_back(t);
  if (frame_times_.size() > options_.history) frame_times_.pop_front();
  const Ns boundary = frame_times_.front();
  const std::size_t limit = 2 * options_.history + 1;

  for (const std::string& id : frame.removed_object_ids) {
    if (auto it = tracks_.find(id); it != tracks_.end()) tracks_.erase(it);
  }
  for (const ObjectState& s : frame.objects) {
    math::Quat q = math::normalized(s.orientation);
    auto it = tracks_.find(s.object_id);
    if (it == tracks_.end()) {
      tracks_.emplace(s.object_id, Track{{t}, {q}});
      continue;
    }
    Track& track = it->second;
    const math::Quat last = track.quats.back();
    if (hold && *hold > track.times.back()) {
      track.times.push_back(*hold);
      track.quats.push_back(last);
    }
    if (glm::dot(last, q) < 0) q = -q;
    if (t == track.times.back()) {
      track.quats.back() = q;
    } else {
      track.times.push_back(t);
      track.quats.push_back(q);
    }
    // Keep one sample at or before the boundary: it holds until the next.
    const auto upto = std::upper_bound(track.times.begin(), track.times.end(), boundary);
    const std::ptrdiff_t before = (upto - track.times.begin()) - 1;
    const std::ptrdiff_t over = static_cast<std::ptrdiff_t>(track.times.size()) -
                                static_cast<std::ptrdiff_t>(limit);
    const std::ptrdiff_t drop = std::max(before, over);
    if (drop > 0) {
      track.times.erase(track.times.begin(), track.times.begin() + drop);
      track.quats.erase(track.quats.begin(), track.quats.begin() + drop);
    }
  }
  newest_ = t;
  return absl::OkStatus();
}

absl::Status InterpolatedRoom::add_segments(const Frame& frame, Ns t) {
  segments_ = true;
  if (frame.kind == FrameKind::kSnapshot) {
    motions_.clear();
    first_tick_.reset();
  }
  // A turn is in force from its origin (where it starts from the
  // orientation the object had), but not before the previous frame, whose
  // motions were right until then; anything else from the frame's tick.
  const std::uint64_t previous = first_tick_ ? newest_tick_->first : frame.tick;
  if (!first_tick_) first_tick_.emplace(frame.tick, t);
  newest_tick_.emplace(frame.tick, t);
  newest_ = t;
  for (const std::string& id : frame.removed_object_ids) {
    if (auto it = motions_.find(id); it != motions_.end()) motions_.erase(it);
  }
  const auto tick = static_cast<double>(frame.tick);
  for (const ObjectMotion& m : frame.motions) {
    MotionTrack& track = motions_[m.object_id];
    ObjectMotion next = m;
    // Sign-continuous: q and -q are one orientation, and a view that
    // flipped sign would make its users' own interpolation go the long way.
    if (!track.empty() &&
        glm::dot(track.back().second.orientation_at(tick), next.orientation_at(tick)) < 0) {
      next.orientation = -next.orientation;
      next.start = -next.start;
      next.target = -next.target;
    }
    const std::uint64_t from =
        next.turning ? static_cast<std::uint64_t>(std::clamp<std::int64_t>(
                           next.origin, static_cast<std::int64_t>(previous),
                           static_cast<std::int64_t>(frame.tick)))
                     : frame.tick;
    while (!track.empty() && track.back().first >= from) track.pop_back();
    track.emplace_back(from, std::move(next));
    while (track.size() > options_.history) track.pop_front();
  }
  return absl::OkStatus();
}

std::optional<std::chrono::nanoseconds> InterpolatedRoom::tick_period() const {
  if (options_.tick_period) return options_.tick_period;
  if (!first_tick_ || !newest_tick_ || newest_tick_->first <= first_tick_->first) {
    return std::nullopt;
  }
  const Ns span = newest_tick_->second - first_tick_->second;
  const auto ticks = static_cast<Ns>(newest_tick_->first - first_tick_->first);
  return std::chrono::nanoseconds((span + ticks / 2) / ticks);
}

InterpolatedView InterpolatedRoom::sample_motions(Ns t) const {
  InterpolatedView view;
  view.render_server_time = at_ns(t);
  const auto period = tick_period();
  const bool timed = period && newest_tick_;
  double tick = 0;
  if (timed) {
    tick = static_cast<double>(newest_tick_->first) +
           static_cast<double>(t - newest_tick_->second) / static_cast<double>(period->count());
  }
  const bool before = !timed || (first_tick_ && tick < static_cast<double>(first_tick_->first));
  view.status = before ? SampleStatus::kHeld
                : tick <= static_cast<double>(newest_tick_->first) ? SampleStatus::kInterpolated
                                                                  : SampleStatus::kExtrapolated;
  for (const auto& [id, track] : motions_) {
    if (before) {
      // No time to evaluate at: the newest frame's orientations, held.
      view.objects.emplace(id, InterpolatedObject{track.back().second.orientation,
                                                  SampleStatus::kHeld});
      continue;
    }
    // The motion in force at `tick`: the last that came at or before it
    // (the first, held at its start, before any did).
    auto it = std::upper_bound(track.begin(), track.end(), tick,
                               [](double k, const auto& e) { return k < static_cast<double>(e.first); });
    if (it == track.begin()) {
      view.objects.emplace(id, InterpolatedObject{track.front().second.orientation,
                                                  SampleStatus::kHeld});
      continue;
    }
    --it;
    view.objects.emplace(id, InterpolatedObject{it->second.orientation_at(tick), view.status});
  }
  return view;
}

std::optional<std::chrono::nanoseconds> InterpolatedRoom::clock_offset() const {
  if (fixed_offset_) return fixed_offset_;
  if (arrivals_.empty()) return std::nullopt;
  return std::chrono::nanoseconds(*std::min_element(arrivals_.begin(), arrivals_.end()));
}

std::optional<std::chrono::nanoseconds> InterpolatedRoom::frame_interval() const {
  if (options_.frame_interval) return options_.frame_interval;
  if (diffs_.empty()) return std::nullopt;
  std::vector<Ns> sorted(diffs_.begin(), diffs_.end());
  std::sort(sorted.begin(), sorted.end());
  return std::chrono::nanoseconds(sorted[(sorted.size() - 1) / 2]);  // the lower median
}

std::chrono::nanoseconds InterpolatedRoom::delay() const {
  if (options_.delay) return *options_.delay;
  if (segments_) {
    const auto period = tick_period();
    return period ? 2 * *period : std::chrono::nanoseconds(0);
  }
  const auto interval = frame_interval();
  return interval ? 2 * *interval : std::chrono::nanoseconds(0);
}

InterpolatedView InterpolatedRoom::sample(std::chrono::system_clock::time_point render) const {
  const auto offset = clock_offset();
  if (!offset) return {};
  return sample_at_server(at_ns(ns(render) - offset->count() - delay().count()));
}

InterpolatedObject InterpolatedRoom::at(const Track& track, Ns t) const {
  const std::vector<Ns>& times = track.times;
  const std::vector<math::Quat>& quats = track.quats;
  if (t < times.front()) return {quats.front(), SampleStatus::kHeld};
  const Ns last = times.back();
  const Ns newest = newest_.value_or(last);
  if (t >= last) {
    // Every frame after the last sample left the object unchanged.
    if (t <= newest) return {quats.back(), SampleStatus::kInterpolated};
    const Ns cap = options_.max_extrapolation.count();
    if (cap <= 0) return {quats.back(), SampleStatus::kHeld};
    if (newest > last || times.size() < 2) return {quats.back(), SampleStatus::kExtrapolated};
    const Ns dt = std::min(t - newest, cap);
    const double u =
        1.0 + static_cast<double>(dt) / static_cast<double>(last - times[times.size() - 2]);
    return {math::slerp(quats[quats.size() - 2], quats.back(), u), SampleStatus::kExtrapolated};
  }
  const auto it = std::upper_bound(times.begin(), times.end(), t);  // *(it-1) <= t < *it
  const std::size_t i = static_cast<std::size_t>(it - times.begin());
  const double u = static_cast<double>(t - times[i - 1]) / static_cast<double>(times[i] - times[i - 1]);
  return {math::slerp(quats[i - 1], quats[i], u), SampleStatus::kInterpolated};
}

InterpolatedView InterpolatedRoom::sample_at_server(
    std::chrono::system_clock::time_point server) const {
  const Ns t = ns(server);
  if (segments_) return sample_motions(t);
  InterpolatedView view;
  view.render_server_time = server;
  if (!newest_ || frame_times_.empty() || t < frame_times_.front()) {
    view.status = SampleStatus::kHeld;
  } else if (t <= *newest_) {
    view.status = SampleStatus::kInterpolated;
  } else {
    view.status = options_.max_extrapolation.count() > 0 ? SampleStatus::kExtrapolated
                                                         : SampleStatus::kHeld;
  }
  for (const auto& [id, track] : tracks_) view.objects.emplace(id, at(track, t));
  return view;
}

}  // namespace rotsync::client
