#include "load/streams.h"

#include "rotsync/wire/compact.h"
#include "rotsync/wire/segments.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace rotsync::load::internal {

void fill_subscribe(v1::SubscribeRequest& out, const Shared::Subscription& shape,
                    const std::string& room_id) {
  out.set_room_id(room_id);
  out.set_frame_interval_ticks(shape.frame_interval_ticks);
  if (shape.compact || shape.segments) {
    out.set_encoding(shape.segments ? v1::FRAME_ENCODING_SEGMENTS : v1::FRAME_ENCODING_COMPACT);
    out.set_max_error_deg(shape.max_error_deg);
  }
}

void fill_target(v1::ObjectTarget& out, const PendingTarget& t) {
  out.set_object_id(t.slot->object_id);
  v1::Quaternion* q = out.mutable_target()->mutable_quaternion();
  q->set_x(static_cast<float>(t.target.x));
  q->set_y(static_cast<float>(t.target.y));
  q->set_z(static_cast<float>(t.target.z));
  q->set_w(static_cast<float>(t.target.w));
}

std::int32_t Subscriber::slot_at(std::size_t position, std::string_view id) {
  if (position < hint_slot_.size()) {
    const std::int32_t hint = hint_slot_[position];
    if (hint >= 0 ? room_.slots[static_cast<std::size_t>(hint)]->object_id == id
                  : hint_other_id_[position] == id) {
      return hint;
    }
  }
  const auto it = room_.slot_of.find(std::string(id));
  const std::int32_t slot = it == room_.slot_of.end() ? -1 : static_cast<std::int32_t>(it->second);
  if (position >= hint_slot_.size()) {
    hint_slot_.resize(position + 1, -1);
    hint_other_id_.resize(position + 1);
  }
  hint_slot_[position] = slot;
  if (slot < 0) {
    hint_other_id_[position].assign(id);
  } else {
    hint_other_id_[position].clear();
  }
  return slot;
}

void Subscriber::on_frame(const grpc::ByteBuffer& buffer) {
  const Arrival at{SteadyClock::now(), wall_now_us()};
  const std::size_t bytes = buffer.Length();
  bool ok = false;
  slices_.clear();
  if (buffer.Dump(&slices_).ok()) {
    if (depth_ == Depth::kFrames) {
      // Counting needs no contiguous copy: read the slices as they are.
      pieces_.clear();
      for (const grpc::Slice& s : slices_) pieces_.push_back({s.begin(), s.size()});
      ok = reader_.count_pieces(pieces_.data(), pieces_.size());
      if (ok) record(at, bytes);
    } else if (slices_.size() == 1) {
      ok = on_frame_bytes(at, slices_[0].begin(), slices_[0].size(), bytes);
    } else {
      contiguous_.clear();
      for (const grpc::Slice& s : slices_) {
        contiguous_.append(reinterpret_cast<const char*>(s.begin()), s.size());
      }
      ok = on_frame_bytes(at, reinterpret_cast<const std::uint8_t*>(contiguous_.data()),
                          contiguous_.size(), bytes);
    }
  }
  slices_.clear();
  if (!ok) shared_.errors.add("MALFORMED_FRAME");
}

bool Subscriber::on_frame_bytes(const Arrival& at, const std::uint8_t* data, std::size_t size,
                                std::size_t bytes) {
  const std::int64_t now_us = steady_us(at.steady);
  if (!reader_.parse(data, size, FrameReader::Depth::kObjects)) return false;
  const std::int64_t server_us = reader_.seconds() * 1'000'000 + reader_.nanos() / 1'000;
  latencies_.clear();
  const WireCompact* indexed = reader_.compact().present    ? &reader_.compact()
                               : reader_.segments().present ? &reader_.segments()
                                                            : nullptr;
  if (indexed != nullptr) {
    if (!on_compact(*indexed, now_us, server_us)) return false;
    if (keep_states_ > 0) keep_state();
    record(at, bytes);
    return true;
  }
  const std::vector<WireObject>& objects = reader_.objects();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    // Only turning objects can have a push timed; the others are skipped
    // without decoding their orientation.
    const std::int32_t slot_index = slot_at(i, objects[i].id);
    if (slot_index < 0) continue;
    WireQuat wq;
    if (!FrameReader::orientation(objects[i], wq)) return false;
    credit(slot_index, wq, now_us, server_us);
  }
  if (keep_states_ > 0) keep_state();
  record(at, bytes);
  return true;
}

void Subscriber::keep_state() {
  TickState state;
  state.tick = reader_.tick();
  state.max_error_deg = max_error_deg_;
  state.q.resize(objects_.size(), WireQuat{std::numeric_limits<float>::quiet_NaN(), 0, 0, 0});
  const bool segments = shape().segments;
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (segments) {
      if (i >= has_motion_.size() || !has_motion_[i]) continue;
      const glm::dquat q = wire::turn_at_tick(motions_[i], static_cast<double>(state.tick));
      state.q[i] = WireQuat{static_cast<float>(q.x), static_cast<float>(q.y),
                            static_cast<float>(q.z), static_cast<float>(q.w)};
    } else if (objects_[i].known) {
      state.q[i] = objects_[i].q;
    }
  }
  std::lock_guard lock(states_mu_);
  states_.push_back(std::move(state));
  while (states_.size() > keep_states_) states_.pop_front();
}

bool Subscriber::on_compact(const WireCompact& c, std::int64_t now_us, std::int64_t server_us) {
  const int bits = static_cast<int>(c.component_bits);
  const bool floats = c.segments && bits == wire::kFloatComponentBits;
  max_error_deg_ = c.max_error_deg;
  if (!floats && (bits < wire::kMinComponentBits || bits > wire::kMaxComponentBits)) return false;
  // The index table, as turning-object slots (removals first, then entries).
  if (reader_.kind() == v1::FRAME_KIND_SNAPSHOT) slot_by_index_.assign(slot_by_index_.size(), -1);
  constexpr std::size_t kMaxIndexes = 1u << 24;
  if (!wire::read_index_list(c.removed, kMaxIndexes, indexes_, nullptr)) return false;
  for (const std::uint32_t i : indexes_) {
    if (i < slot_by_index_.size()) slot_by_index_[i] = -1;
  }
  for (const auto& [index, id] : c.entries) {
    if (index >= kMaxIndexes) return false;
    if (index >= slot_by_index_.size()) slot_by_index_.resize(index + 1, -1);
    const auto it = room_.slot_of.find(std::string(id));
    slot_by_index_[index] = it == room_.slot_of.end() ? -1 : static_cast<std::int32_t>(it->second);
  }
  if (c.segments) return on_segments(c, now_us, server_us);
  if (!wire::read_index_list(c.changed, kMaxIndexes, indexes_, nullptr)) return false;
  wire::BitReader in(c.orientations);
  for (const std::uint32_t i : indexes_) {
    const std::optional<glm::dquat> q = wire::get_orientation(in, bits);
    if (!q) return false;
    const std::int32_t slot_index = i < slot_by_index_.size() ? slot_by_index_[i] : -1;
    if (slot_index < 0) continue;
    credit(slot_index,
           WireQuat{static_cast<float>(q->x), static_cast<float>(q->y), static_cast<float>(q->z),
                    static_cast<float>(q->w)},
           now_us, server_us);
  }
  return true;
}

// SEGMENTS: a rest is credited with its orientation, a turn with its
// target (a turn toward a pushed target shows it from its first frame on).
bool Subscriber::on_segments(const WireCompact& c, std::int64_t now_us, std::int64_t server_us) {
  const int bits = static_cast<int>(c.component_bits);
  constexpr std::size_t kMaxIndexes = 1u << 24;
  const auto slot_of = [&](std::uint32_t index) {
    return index < slot_by_index_.size() ? slot_by_index_[index] : -1;
  };
  // --reference: the motions, to evaluate at any tick.
  const auto hold = [&](std::int32_t slot, const wire::Turn& turn) {
    if (keep_states_ == 0 || slot < 0) return;
    if (motions_.size() != objects_.size()) {
      motions_.resize(objects_.size());
      has_motion_.resize(objects_.size(), false);
    }
    motions_[static_cast<std::size_t>(slot)] = turn;
    has_motion_[static_cast<std::size_t>(slot)] = true;
  };
  const auto credit_at = [&](std::uint32_t index, const glm::dquat& q) {
    const std::int32_t slot_index = slot_of(index);
    if (slot_index < 0) return;
    credit(slot_index,
           WireQuat{static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z),
                    static_cast<float>(q.w)},
           now_us, server_us);
  };
  if (!wire::read_index_list(c.rested, kMaxIndexes, indexes_, nullptr)) return false;
  wire::BitReader rests(c.rest_orientations);
  for (const std::uint32_t i : indexes_) {
    const std::optional<glm::dquat> q = wire::get_segment_orientation(rests, bits);
    if (!q) return false;
    wire::Turn rest;
    rest.start = rest.target = *q;
    hold(slot_of(i), rest);
    credit_at(i, *q);
  }
  if (!wire::read_index_list(c.turning, kMaxIndexes, indexes_, nullptr)) return false;
  wire::BitReader turns(c.turn_orientations);
  std::size_t at = 0;
  for (const std::uint32_t i : indexes_) {
    wire::TurnRecord record;
    if (!wire::get_turn_record(c.turns, at, record, nullptr)) return false;
    const std::optional<glm::dquat> start = wire::get_segment_orientation(turns, bits);
    const std::optional<glm::dquat> target = wire::get_segment_orientation(turns, bits);
    if (!start || !target) return false;
    wire::Turn turn;
    turn.origin = static_cast<std::int64_t>(reader_.tick()) -
                  static_cast<std::int64_t>(std::min<std::uint64_t>(record.step_now, reader_.tick() + 1));
    turn.start = *start;
    turn.target = record.negate ? -*target : *target;
    turn.fraction = static_cast<double>(record.fraction);
    turn.steps = record.steps;
    hold(slot_of(i), turn);
    // The turn's target: the view of a SEGMENTS stream is not updated
    // between frames, so "closer to the pushed target than the last
    // orientation seen" must compare targets.
    credit_at(i, turn.target);
  }
  return true;
}

void Subscriber::credit(std::int32_t slot_index, const WireQuat& wq, std::int64_t now_us,
                        std::int64_t server_us) {
  const std::int64_t window_start = shared_.measure_start_us.load(std::memory_order_relaxed);
  const std::int64_t window_end = shared_.measure_end_us.load(std::memory_order_relaxed);
  ObjectView& view = objects_[static_cast<std::size_t>(slot_index)];
  const auto wide = [](const WireQuat& w) {
    return Quat{static_cast<double>(w.x), static_cast<double>(w.y), static_cast<double>(w.z),
                static_cast<double>(w.w)};
  };
  const Quat q = wide(wq);
  const Quat previous = wide(view.q);
  PushSlot& slot = *room_.slots[static_cast<std::size_t>(slot_index)];
  PushView push;
  if (proto_) {
    // A reference only keeps the orientation: its pushes seen are not the run's.
    view.q = wq;
    view.known = true;
    return;
  }
  if (view.known && read_slot(slot, push) && push.push_id != 0 &&
      push.push_id != view.credited && push.sent_wall_us != 0 &&
      server_us >= push.sent_wall_us &&
      abs_dot(q, push.target) > abs_dot(previous, push.target) + 1e-9) {
    view.credited = push.push_id;
    if (push.intended_us >= window_start && push.intended_us < window_end) {
      latencies_.push_back(positive_us(now_us - push.intended_us));
      std::uint64_t seen = slot.seen_push_id.load(std::memory_order_relaxed);
      while (seen < push.push_id &&
             !slot.seen_push_id.compare_exchange_weak(seen, push.push_id)) {
      }
      if (seen < push.push_id) shared_.pushes_visible.fetch_add(1, std::memory_order_relaxed);
    }
  }
  view.q = wq;
  view.known = true;
}

void Subscriber::record(const Arrival& at, std::size_t bytes) {
  const std::int64_t now_us = steady_us(at.steady);
  const std::int64_t server_us = reader_.seconds() * 1'000'000 + reader_.nanos() / 1'000;
  std::lock_guard lock(mu_);
  ++interval_.frames;
  interval_.updates += static_cast<std::uint64_t>(reader_.object_count());
  interval_.bytes += bytes;
  // A message travels with gRPC's 5-byte prefix, in HTTP/2 DATA frames of at
  // most 16,384 bytes (the default SETTINGS_MAX_FRAME_SIZE) with a 9-byte
  // header each.
  const std::size_t framed = bytes + 5;
  interval_.wire_bytes += framed + 9 * ((framed + 16'383) / 16'384);
  if (have_last_) interval_.gap.record(positive_us(now_us - steady_us(last_)));
  interval_.staleness.record(positive_us(at.wall_us - server_us));
  for (std::uint64_t l : latencies_) interval_.push_to_visible.record(l);
  if (!have_last_) shared_.first_frames.fetch_add(1, std::memory_order_relaxed);
  have_last_ = true;
  last_ = at.steady;
  last_tick_ = reader_.tick();
  last_seconds_ = reader_.seconds();
  last_nanos_ = reader_.nanos();
  last_kind_ = reader_.kind();
}

SubscribeReader::Call* SubscribeReader::add_call(bool resumed) {
  auto call = std::make_unique<Call>(*this, resumed);
  fill_subscribe(call->request, shape(), room_.id);
  if (resumed) {
    std::uint64_t tick = 0;
    std::int64_t seconds = 0;
    std::int32_t nanos = 0;
    last_frame(tick, seconds, nanos);
    call->request.set_resume_from_tick(tick);
    call->request.mutable_resume_tick_time()->set_seconds(seconds);
    call->request.mutable_resume_tick_time()->set_nanos(nanos);
  }
  authorize(shared_, call->context);
  shared_.streams.add();
  // A long run with --resume opens a call per stream per resume: free the
  // finished ones but the last (whose OnDone may still be returning).
  if (calls_.size() > 2) {
    const auto keep_from = calls_.end() - 1;
    calls_.erase(std::remove_if(calls_.begin(), keep_from,
                                [](const std::unique_ptr<Call>& c) { return c->finished; }),
                 keep_from);
  }
  calls_.push_back(std::move(call));
  return calls_.back().get();
}

void SubscribeReader::begin(Call& call) {
  grpc::internal::ClientCallbackReaderFactory<grpc::ByteBuffer>::Create(
      channel_, subscribe_method(), &call.context, &call.request, &call);
  call.StartRead(&call.response);
  call.StartCall();
}

void SubscribeReader::call_done(Call& call, const grpc::Status& status) {
  Call* next = nullptr;
  {
    std::lock_guard lock(calls_mu_);
    call.finished = true;
    if (call.resuming && !ending_ && !shared_.stopping.load()) {
      shared_.resumes.fetch_add(1, std::memory_order_relaxed);
      next = add_call(true);
    }
  }
  if (next != nullptr) {
    begin(*next);
  } else if (!call.resuming) {
    on_done(status);
  }
  shared_.streams.done();  // last: the run may destroy this once all are done
}

}  // namespace rotsync::load::internal
