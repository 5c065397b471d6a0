#include "server/grpc/room_streams.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <tuple>
#include <utility>

#include "server/metrics/metrics.h"

namespace rotsync::grpc_service {
namespace {

::grpc::ByteBuffer to_byte_buffer(std::string_view bytes) {
  // One copy into a gRPC slice; copies of the ByteBuffer share it.
  ::grpc::Slice slice(bytes.data(), bytes.size());
  return ::grpc::ByteBuffer(&slice, 1);
}

}  // namespace

RoomStreams::RoomStreams(std::string room_id, codec::WallClock clock,
                         core::Tick idle_frame_ticks, const core::Clock* limits_clock,
                         metrics::Metrics* metrics, core::Tick keyframe_ticks)
    : room_id_(std::move(room_id)),
      clock_(clock),
      writer_settings_{clock, keyframe_ticks},
      idle_frame_ticks_(idle_frame_ticks),
      limits_clock_(limits_clock),
      metrics_(metrics) {}

core::Tick RoomStreams::idle_frame_ticks(std::uint32_t idle_ms, double tick_hz) {
  if (idle_ms == 0) return 0;
  return static_cast<core::Tick>(std::max(1.0, std::ceil(idle_ms * tick_hz / 1000.0 - 1e-9)));
}

RoomStreams::~RoomStreams() = default;

std::string RoomStreams::kind_key(const codec::SubscribeOptions& options) {
  // Ids cannot contain control characters, so '\n' separates unambiguously.
  std::string key;
  switch (options.encoding) {
    case codec::SubscribeOptions::Encoding::kProto:
      key = "proto";
      break;
    case codec::SubscribeOptions::Encoding::kCompact:
      key = "compact/" + std::to_string(options.component_bits);
      break;
    case codec::SubscribeOptions::Encoding::kSegments:
      key = "segments/" + std::to_string(options.component_bits);
      break;
  }
  key += '/' + std::to_string(options.frame_interval_ticks) + '/';
  if (options.euler) key += options.euler->name();
  for (const std::string& id : options.object_ids) {
    key += '\n';
    key += id;
  }
  return key;
}

bool RoomStreams::add(std::shared_ptr<FrameStream> stream,
                      const codec::SubscribeOptions& options,
                      std::shared_ptr<limits::Client> budget) {
  // A budget needs a clock to be charged at: a wiring error, not input.
  assert(budget == nullptr || limits_clock_ != nullptr);
  std::lock_guard lock(mu_);
  if (closed_) return false;
  std::string key = kind_key(options);
  auto& kind = kinds_[key];
  if (!kind) kind = std::make_shared<Kind>(std::move(key), room_id_, options, writer_settings_);
  kind->streams.push_back({stream, budget});
  Subscriber s{std::move(stream), kind, std::move(budget), options.resume_from_tick,
               options.resume_tick_unix_nanos};
  if (idle_frame_ticks_ > 0) {
    if (beats_.empty()) beats_.resize(idle_frame_ticks_);
    beats_[subscribed_ % idle_frame_ticks_].push_back(s);
  }
  ++subscribed_;
  fresh_.push_back(s);
  subscribers_.push_back(std::move(s));
  return true;
}

namespace {

// Removes the entry whose stream is `stream` (order not kept).
template <typename T, typename Get>
void erase_stream(std::vector<T>& v, const FrameStream* stream, Get get) {
  const auto it = std::find_if(v.begin(), v.end(), [&](const T& e) { return get(e) == stream; });
  if (it == v.end()) return;
  *it = std::move(v.back());
  v.pop_back();
}

}  // namespace

void RoomStreams::remove(const FrameStream* stream) {
  std::lock_guard lock(mu_);
  const auto it = std::find_if(subscribers_.begin(), subscribers_.end(),
                               [&](const Subscriber& s) { return s.stream.get() == stream; });
  if (it == subscribers_.end()) return;
  const auto of_subscriber = [](const Subscriber& s) { return s.stream.get(); };
  Kind& kind = *it->kind;
  erase_stream(kind.streams, stream, [](const Kind::Member& m) { return m.stream.get(); });
  if (kind.streams.empty()) kinds_.erase(kind.key);
  erase_stream(fresh_, stream, of_subscriber);
  for (auto& bucket : beats_) erase_stream(bucket, stream, of_subscriber);
  *it = std::move(subscribers_.back());
  subscribers_.pop_back();
}

std::size_t RoomStreams::subscriber_count() const {
  std::lock_guard lock(mu_);
  return subscribers_.size();
}

void RoomStreams::finish_all(const ::grpc::Status& status) {
  std::vector<std::shared_ptr<FrameStream>> streams;
  {
    std::lock_guard lock(mu_);
    for (const Subscriber& s : subscribers_) streams.push_back(s.stream);
  }
  // Outside mu_: finishing may run OnDone inline, which calls remove().
  for (const auto& s : streams) s->request_finish(status);
}

void RoomStreams::close() {
  {
    std::lock_guard lock(mu_);
    closed_ = true;
  }
  finish_all(::grpc::Status(::grpc::StatusCode::NOT_FOUND,
                            "room '" + room_id_ + "' was deleted"));
}

core::FrameSink& RoomStreams::sink() {
  fan_out_.kinds.clear();
  ticking_.clear();
  {
    std::lock_guard lock(mu_);
    for (const auto& [key, kind] : kinds_) ticking_.push_back(kind);
  }
  for (const auto& kind : ticking_) {
    if (kind->fed()) fan_out_.kinds.push_back(kind);
  }
  if (fan_out_.kinds.empty()) return null_sink_;  // nobody listens every tick
  return fan_out_;
}

namespace {

// What a kind's frame of this tick is, once its encoder has written it.
template <typename Kind>
void keep_frame(Kind& k, ::grpc::ByteBuffer bytes) {
  const codec::FrameWriter& e = *k.encoder;
  k.frame = std::move(bytes);
  k.frame_tick = e.tick();
  k.frame_entries = e.object_count() + e.removed_count();
  k.frame_empty = k.frame_entries == 0;
  k.frame_prev_tick = k.last_change_tick;
  if (!k.frame_empty) k.last_change_tick = e.tick();
}

}  // namespace

void RoomStreams::FanOut::begin(core::Tick tick, core::Nanos server_time) {
  for (const auto& k : kinds) {
    k->encoder->set_kind(v1::FRAME_KIND_DELTA);
    k->tick_sink->begin(tick, server_time);
  }
}

void RoomStreams::FanOut::removed(std::string_view id, core::ObjectIndex index) {
  for (const auto& k : kinds) k->tick_sink->removed(id, index);
}

void RoomStreams::FanOut::indexed(core::ObjectIndex index, std::string_view id) {
  for (const auto& k : kinds) k->tick_sink->indexed(index, id);
}

void RoomStreams::FanOut::object(std::string_view id, core::ObjectIndex index,
                                 const glm::quat& orientation) {
  for (const auto& k : kinds) k->tick_sink->object(id, index, orientation);
}

void RoomStreams::FanOut::end() {
  for (const auto& k : kinds) {
    k->tick_sink->end();
    keep_frame(*k, to_byte_buffer(k->encoder->bytes()));
  }
}

void RoomStreams::build_interval_frame(Kind& kind, const core::Room& room) {
  // Everything since the kind's last frame with a change, coalesced: the
  // frames between were never made. A room that forgot removals that old
  // (a burst of deletions) sends its kind a snapshot, which replaces state.
  codec::FrameWriter& e = *kind.encoder;
  e.set_kind(v1::FRAME_KIND_DELTA);
  if (!e.write_since(room, kind.last_change_tick, /*regular=*/true)) {
    e.set_kind(v1::FRAME_KIND_SNAPSHOT);
    e.write_snapshot(room);
  }
  keep_frame(kind, to_byte_buffer(e.bytes()));
}

bool RoomStreams::same_tick_time(const core::Room& room, core::Tick tick,
                                 std::int64_t unix_nanos) const {
  return tick <= room.last_tick() &&
         clock_.unix_nanos(room.schedule().deadline(tick)) == unix_nanos;
}

::grpc::ByteBuffer RoomStreams::encode_once(Kind& kind, const core::Room& room,
                                            v1::FrameKind frame_kind, core::Tick since,
                                            bool* coalesced) {
  *coalesced = false;
  codec::FrameWriter& e = *kind.encoder;
  if (frame_kind == v1::FRAME_KIND_COALESCED) {
    e.set_kind(v1::FRAME_KIND_COALESCED);
    if (e.write_since(room, since, /*regular=*/false)) {
      *coalesced = true;
      return to_byte_buffer(e.bytes());
    }
    // Deletions that old are forgotten: only a snapshot is complete.
  }
  e.set_kind(v1::FRAME_KIND_SNAPSHOT);
  e.write_snapshot(room);
  return to_byte_buffer(e.bytes());
}

void RoomStreams::after_tick(const core::Room& room) {
  tick_ = room.last_tick();
  prepared_.clear();
  // One reading for the tick's charges, not one per stream.
  if (limits_clock_ != nullptr) charge_now_ = limits_clock_->now();

  // Kinds not fed by the tick's report: their frame, when one is due.
  for (const auto& kind : ticking_) {
    if (kind->fed()) continue;
    if (!kind->started) {
      // Its streams start from snapshots at this tick or later.
      kind->started = true;
      kind->last_change_tick = tick_;
    } else if (tick_ % kind->interval == 0) {
      build_interval_frame(*kind, room);
    }
  }

  // Only new and lagging streams can need a frame built for them.
  std::vector<Subscriber> look;
  {
    std::lock_guard lock(mu_);
    look.swap(fresh_);
  }
  look.insert(look.end(), std::make_move_iterator(watch_.begin()),
              std::make_move_iterator(watch_.end()));
  watch_.clear();
  std::sort(look.begin(), look.end(),
            [](const Subscriber& a, const Subscriber& b) { return a.stream < b.stream; });
  look.erase(std::unique(look.begin(), look.end(),
                         [](const Subscriber& a, const Subscriber& b) {
                           return a.stream == b.stream;
                         }),
             look.end());

  // Streams of one kind that need the same frame share it: built once.
  struct Built {
    const Kind* kind;
    bool snapshot;
    core::Tick since;
    ::grpc::ByteBuffer frame;
    FrameStream::FrameType type;
  };
  std::vector<Built> built;
  for (Subscriber& s : look) {
    const FrameStream::Need need = s.stream->need();
    if (need.what == FrameStream::Need::What::kNothing) continue;
    if (need.what == FrameStream::Need::What::kDraining) {
      watch_.push_back(std::move(s));
      continue;
    }
    // A new stream that resumes from a tick of this room gets what changed
    // since then; any other new one a snapshot.
    const bool resumes = need.what == FrameStream::Need::What::kSnapshot &&
                         s.resume_from_tick != 0 &&
                         same_tick_time(room, s.resume_from_tick, s.resume_tick_unix_nanos);
    const bool snapshot = need.what == FrameStream::Need::What::kSnapshot && !resumes;
    // Paid before it is built, at the most it can hold; a stream that
    // cannot pay is looked at again next tick.
    const std::size_t most = s.kind->filter_size == 0
                                 ? room.object_count()
                                 : std::min(s.kind->filter_size, room.object_count());
    if (!charge(s, most)) {
      watch_.push_back(std::move(s));
      continue;
    }
    const core::Tick from = snapshot ? 0 : resumes ? s.resume_from_tick : need.since;
    auto it = std::find_if(built.begin(), built.end(), [&](const Built& b) {
      return b.kind == s.kind.get() && b.snapshot == snapshot && b.since == from;
    });
    if (it == built.end()) {
      bool coalesced = false;
      ::grpc::ByteBuffer frame =
          encode_once(*s.kind, room, snapshot ? v1::FRAME_KIND_SNAPSHOT : v1::FRAME_KIND_COALESCED,
                      from, &coalesced);
      built.push_back({s.kind.get(), snapshot, from, std::move(frame),
                       coalesced ? FrameStream::FrameType::kCoalesced
                                 : FrameStream::FrameType::kSnapshot});
      it = built.end() - 1;
    }
    prepared_.push_back({std::move(s.stream), it->frame, it->type, resumes || snapshot});
  }
}

bool RoomStreams::charge(const Subscriber& s, std::size_t n) {
  if (s.budget == nullptr || n == 0) return true;
  if (s.budget->take_updates(n, charge_now_)) return true;
  if (metrics_) metrics_->rate_limited(limits::limit_label(limits::Limit::kUpdates));
  return false;
}

void RoomStreams::offer(const Subscriber& s) {
  const Kind& kind = *s.kind;
  if (kind.frame_tick != tick_) return;  // kind new since sink()
  bool lagging = false;
  if (s.budget == nullptr || kind.frame_entries == 0) {
    lagging = s.stream->offer(kind.frame_prev_tick, tick_, kind.frame);
  } else {
    FrameStream::Charge charge{s.budget.get(), kind.frame_entries, charge_now_};
    lagging = s.stream->offer(kind.frame_prev_tick, tick_, kind.frame, &charge);
    if (charge.refused && metrics_) {
      metrics_->rate_limited(limits::limit_label(limits::Limit::kUpdates));
    }
  }
  if (lagging) watch_.push_back(s);
}

void RoomStreams::publish() {
  // Snapshots and catch-ups first: they cover this tick, so the tick's
  // frame is then skipped for those streams.
  for (Prepared& p : prepared_) {
    if (p.first) {
      p.stream->start(tick_, p.frame, p.type);
    } else {
      p.stream->offer_catch_up(tick_, p.frame, p.type);
    }
  }
  prepared_.clear();
  if (ticking_.empty()) return;  // nobody listened this tick

  // Every stream of a kind whose frame has changes (or, without idle
  // heartbeats, of every kind); then the heartbeats due this tick. Copies
  // are taken under mu_ and offered without it: a write may complete
  // inline and end its stream.
  core::Tick widest = 1;  // the longest frame interval with a frame this tick
  for (const auto& kind : ticking_) {
    if (kind->frame_tick != tick_) continue;
    widest = std::max(widest, kind->interval);
    if (kind->frame_empty && idle_frame_ticks_ > 0) continue;
    sending_.clear();
    {
      std::lock_guard lock(mu_);
      for (const Kind::Member& m : kind->streams) sending_.push_back({m.stream, kind, m.budget});
    }
    for (const Subscriber& s : sending_) offer(s);
  }
  if (idle_frame_ticks_ > 0) {
    sending_.clear();
    {
      std::lock_guard lock(mu_);
      // A stream's turn comes every idle_frame_ticks_ ticks; one whose kind
      // sends every N ticks takes it at the first frame at or after it.
      const core::Tick back = std::min(widest, idle_frame_ticks_);
      for (core::Tick j = 0; j < back && !beats_.empty(); ++j) {
        const core::Tick phase = (tick_ + idle_frame_ticks_ - j) % idle_frame_ticks_;
        for (const Subscriber& s : beats_[phase]) {
          if (s.kind->frame_empty && s.kind->frame_tick == tick_ && s.kind->interval > j) {
            sending_.push_back(s);
          }
        }
      }
    }
    for (const Subscriber& s : sending_) offer(s);
  }
  sending_.clear();
}

}  // namespace rotsync::grpc_service
