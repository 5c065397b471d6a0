#include "server/grpc/room_streams.h"

#include <algorithm>
#include <tuple>
#include <utility>

namespace rotsync::grpc_service {
namespace {

::grpc::ByteBuffer to_byte_buffer(const std::string& bytes) {
  // One copy into a gRPC slice; copies of the ByteBuffer share it.
  ::grpc::Slice slice(bytes.data(), bytes.size());
  return ::grpc::ByteBuffer(&slice, 1);
}

}  // namespace

RoomStreams::RoomStreams(std::string room_id, codec::WallClock clock)
    : room_id_(std::move(room_id)), clock_(clock) {}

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
                      const codec::SubscribeOptions& options) {
  std::lock_guard lock(mu_);
  if (closed_) return false;
  std::string key = kind_key(options);
  auto& kind = kinds_[key];
  if (!kind) kind = std::make_shared<Kind>(std::move(key), room_id_, options, clock_);
  ++kind->streams;
  subscribers_.push_back({std::move(stream), kind});
  return true;
}

void RoomStreams::remove(const FrameStream* stream) {
  std::lock_guard lock(mu_);
  const auto it = std::find_if(subscribers_.begin(), subscribers_.end(),
                               [&](const Subscriber& s) { return s.stream.get() == stream; });
  if (it == subscribers_.end()) return;
  if (--it->kind->streams == 0) kinds_.erase(it->kind->key);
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
  prev_tick_ = published_any_ ? tick_ : room.last_tick();
  tick_ = room.last_tick();
  published_any_ = true;
  prepared_.clear();

  std::vector<Subscriber> waiting;
  {
    std::lock_guard lock(mu_);
    for (const Subscriber& s : subscribers_) {
      if (s.stream->waiting_for_snapshot() || s.stream->catch_up_since()) waiting.push_back(s);
    }
  }
  // Streams of one kind that need the same frame share it: built once.
  struct Built {
    const Kind* kind;
    bool snapshot;
    core::Tick since;
    ::grpc::ByteBuffer frame;
    FrameStream::FrameType type;
  };
  std::vector<Built> built;
  for (Subscriber& s : waiting) {
    const bool snapshot = s.stream->waiting_for_snapshot();
    const auto since = snapshot ? std::optional<core::Tick>() : s.stream->catch_up_since();
    if (!snapshot && !since) continue;
    const core::Tick from = since.value_or(0);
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

  sending_.clear();
  {
    std::lock_guard lock(mu_);
    sending_ = subscribers_;
  }
  // Without mu_: a write may complete inline and end its stream.
  for (const Subscriber& s : sending_) {
    if (s.kind->frame_tick != tick_) continue;  // kind new since sink()
    s.stream->offer(prev_tick_, tick_, s.kind->frame);
  }
  sending_.clear();
}

}  // namespace rotsync::grpc_service
