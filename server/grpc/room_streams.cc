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
                         metrics::Metrics* metrics)
    : room_id_(std::move(room_id)),
      clock_(clock),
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
  std::string key = options.euler ? options.euler->name() : std::string();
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
  if (!kind) kind = std::make_shared<Kind>(std::move(key), room_id_, options, clock_);
  kind->streams.push_back({stream, budget});
  Subscriber s{std::move(stream), kind, std::move(budget)};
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
  {
    std::lock_guard lock(mu_);
    for (const auto& [key, kind] : kinds_) fan_out_.kinds.push_back(kind);
  }
  encoded_ = !fan_out_.kinds.empty();
  if (!encoded_) return null_sink_;  // nobody listens: encode nothing
  return fan_out_;
}

void RoomStreams::FanOut::begin(core::Tick tick, core::Nanos server_time) {
  for (const auto& k : kinds) {
    k->encoder.set_kind(v1::FRAME_KIND_DELTA);
    k->encoder.begin(tick, server_time);
  }
}

void RoomStreams::FanOut::object(std::string_view id, const glm::quat& orientation) {
  for (const auto& k : kinds) k->encoder.object(id, orientation);
}

void RoomStreams::FanOut::removed(std::string_view id) {
  for (const auto& k : kinds) k->encoder.removed(id);
}

void RoomStreams::FanOut::end() {
  for (const auto& k : kinds) {
    k->encoder.end();
    k->frame = to_byte_buffer(k->encoder.bytes());
    k->frame_tick = k->encoder.tick();
    k->frame_entries = k->encoder.object_count() + k->encoder.removed_count();
    k->frame_empty = k->frame_entries == 0;
    k->frame_prev_tick = k->last_change_tick;
    if (!k->frame_empty) k->last_change_tick = k->encoder.tick();
  }
}

::grpc::ByteBuffer RoomStreams::encode_once(Kind& kind, const core::Room& room,
                                            v1::FrameKind frame_kind, core::Tick since,
                                            bool* coalesced) {
  *coalesced = false;
  if (frame_kind == v1::FRAME_KIND_COALESCED) {
    kind.encoder.set_kind(v1::FRAME_KIND_COALESCED);
    if (room.changes_since(since, kind.encoder)) {
      *coalesced = true;
      return to_byte_buffer(kind.encoder.bytes());
    }
    // Deletions that old are forgotten: only a snapshot is complete.
  }
  kind.encoder.set_kind(v1::FRAME_KIND_SNAPSHOT);
  room.snapshot(kind.encoder);
  return to_byte_buffer(kind.encoder.bytes());
}

void RoomStreams::after_tick(const core::Room& room) {
  tick_ = room.last_tick();
  prepared_.clear();
  // One reading for the tick's charges, not one per stream.
  if (limits_clock_ != nullptr) charge_now_ = limits_clock_->now();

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
    const bool snapshot = need.what == FrameStream::Need::What::kSnapshot;
    // Paid before it is built, at the most it can hold; a stream that
    // cannot pay is looked at again next tick.
    const std::size_t most = s.kind->filter_size == 0
                                 ? room.object_count()
                                 : std::min(s.kind->filter_size, room.object_count());
    if (!charge(s, most)) {
      watch_.push_back(std::move(s));
      continue;
    }
    const core::Tick from = snapshot ? 0 : need.since;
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
    prepared_.push_back({std::move(s.stream), it->frame, it->type});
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
    if (p.type == FrameStream::FrameType::kSnapshot && p.stream->waiting_for_snapshot()) {
      p.stream->start(tick_, p.frame);
    } else {
      p.stream->offer_catch_up(tick_, p.frame, p.type);
    }
  }
  prepared_.clear();
  if (!encoded_) return;

  // Every stream of a kind whose frame has changes (or, without idle
  // heartbeats, of every kind); then the heartbeats due this tick. Copies
  // are taken under mu_ and offered without it: a write may complete
  // inline and end its stream.
  for (const auto& kind : fan_out_.kinds) {
    if (kind->frame_tick != tick_ || (kind->frame_empty && idle_frame_ticks_ > 0)) continue;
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
      if (!beats_.empty()) {
        for (const Subscriber& s : beats_[tick_ % idle_frame_ticks_]) {
          if (s.kind->frame_empty) sending_.push_back(s);
        }
      }
    }
    for (const Subscriber& s : sending_) offer(s);
  }
  sending_.clear();
}

}  // namespace rotsync::grpc_service
