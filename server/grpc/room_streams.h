// RoomStreams: a room's subscribers, and the room's publisher.
//
// Each tick (runtime::RoomPublisher):
//   sink()       the room reports its frame; it is encoded once per kind of
//                subscription (object filter, Euler sequence, encoding and
//                precision, frame interval) in use, never per subscriber;
//                with no subscribers nothing is encoded. Kinds with a frame
//                interval N > 1, and SEGMENTS kinds, are not encoded here;
//   after_tick() under the room's lock: at ticks that are multiples of N,
//                the frame of each of those kinds, built from the room
//                (Room::changes_since, or motions_since, the kind's
//                previous frame: what changed in between, coalesced);
//                snapshots for new
//                subscribers (or, for one that resumes from a tick the room
//                still remembers, a COALESCED catch-up since it) and
//                catch-up frames for drained lagging ones, each built once
//                per kind of subscription and starting tick;
//   publish()    without the room's lock: hands every stream its frame
//                (shared, reference-counted bytes). A stream that cannot
//                take it drops it and catches up later; nobody waits.
//
// A new subscriber is sent its snapshot at the room's next tick, so the
// snapshot and the frames after it come from the same tick sequence.
//
// Idle streams: a tick that changes nothing a kind of subscription watches
// makes an empty frame, which is sent only as a heartbeat, to each stream
// once every `idle_frame_ticks` ticks (0: to every stream every tick). The
// streams' heartbeats are spread over that interval by order of arrival, so
// an idle tick visits 1/idle_frame_ticks of the streams, not all of them. A
// stream of interval N gets its heartbeat at the first frame of its kind
// at or after its turn.
//
// Per tick, the work is: encoding once per kind; a visit to every stream of
// each kind whose frame has changes; the streams whose heartbeat is due;
// new streams (snapshots); lagging ones (catch-ups).
//
// Update budgets: a stream may be added with its principal's limits
// (limits::Client::take_updates, --limit-updates-per-s). Every frame
// offered to it is charged its object entries (objects and removed ids)
// first; a frame the budget cannot pay is not sent, and the stream lags
// as if it were slow: it is sent one catch-up (COALESCED) frame with what
// it missed once the budget pays for one. A snapshot or catch-up is
// charged, before it is built, the most objects it may hold (the room's
// object count, or the subscription's filter if smaller), so that a
// stream over its budget costs no encoding until it can be sent. Frames
// held back are counted in rotsync_rate_limited_total{limit="updates"}
// (one per frame). An empty frame (a heartbeat) is free.
//
// Thread-safety: add(), remove(), close() and finish_all() from any thread;
// sink(), after_tick() and publish() from the tick thread only (which the
// RoomHub's lock and TickDriver guarantee).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <absl/container/flat_hash_map.h>
#include <grpcpp/grpcpp.h>

#include "server/codec/frame_writer.h"
#include "server/codec/model_codec.h"
#include "server/core/clock.h"
#include "server/grpc/frame_stream.h"
#include "server/limits/client_limits.h"
#include "server/runtime/room_registry.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::grpc_service {

class RoomStreams final : public runtime::RoomPublisher {
 public:
  // `limits_clock`: the time the update budgets are charged at (the call
  // gate's clock); it and `metrics` may be null only when no stream is
  // added with a budget.
  // `keyframe_ticks`: SEGMENTS streams are sent every object's motion
  // again within about this many ticks (0: never).
  RoomStreams(std::string room_id, codec::WallClock clock, core::Tick idle_frame_ticks = 0,
              const core::Clock* limits_clock = nullptr, metrics::Metrics* metrics = nullptr,
              core::Tick keyframe_ticks = 0);
  ~RoomStreams() override;

  // The heartbeat interval in ticks of a room ticking at `tick_hz` for an
  // idle interval of `idle_ms` milliseconds, rounded up: 0 for 0 (every
  // tick). Also the keyframe interval's ticks, for `keyframe_ms`.
  static core::Tick idle_frame_ticks(std::uint32_t idle_ms, double tick_hz);

  // Subscribes `stream` with `options` (room_id already checked), its
  // frames charged to `budget` (null: not limited). False when the room was
  // closed (deleted): the caller answers NOT_FOUND.
  // With options.resume_from_tick, the first frame is a catch-up since that
  // tick when the room's tick has options.resume_tick_unix_nanos as its
  // time and the room still remembers its removals since; a snapshot
  // otherwise.
  bool add(std::shared_ptr<FrameStream> stream, const codec::SubscribeOptions& options,
           std::shared_ptr<limits::Client> budget = nullptr);
  void remove(const FrameStream* stream);
  std::size_t subscriber_count() const override;

  // Ends every stream with `status` (server shutdown).
  void finish_all(const ::grpc::Status& status);

  // runtime::RoomPublisher
  core::FrameSink& sink() override;
  void after_tick(const core::Room& room) override;
  void publish() override;
  void close() override;  // the room was deleted: streams end NOT_FOUND

 private:
  struct Subscriber;
  // One kind of subscription: its encoder, this tick's frame, its streams.
  struct Kind {
    Kind(std::string key_in, std::string room_id, const codec::SubscribeOptions& options,
         const codec::WriterSettings& settings)
        : key(std::move(key_in)),
          encoder(codec::make_frame_writer(std::move(room_id), options, settings)),
          tick_sink(encoder->tick_sink()),
          filter_size(options.object_ids.size()),
          interval(options.frame_interval_ticks) {}
    const std::string key;
    const std::unique_ptr<codec::FrameWriter> encoder;  // tick thread only
    core::FrameSink* const tick_sink;  // the encoder's (null: SEGMENTS), looked up once
    // Fed by the tick's report (interval 1 and a writer with a tick sink),
    // or built in after_tick() from the room.
    bool fed() const { return interval == 1 && tick_sink != nullptr; }
    const std::size_t filter_size;  // 0: every object
    const core::Tick interval;      // frames at ticks that are multiples of it
    bool started = false;           // tick thread: has seen a tick (interval > 1)
    // Tick thread only: the last tick's frame, its tick, whether it is
    // empty, and the tick it covers changes after: the kind's last tick
    // with a change before it (so streams that skipped empty ticks chain).
    ::grpc::ByteBuffer frame;
    std::optional<core::Tick> frame_tick;
    bool frame_empty = false;
    std::size_t frame_entries = 0;  // objects and removed ids
    core::Tick frame_prev_tick = 0;
    core::Tick last_change_tick = 0;
    struct Member {
      std::shared_ptr<FrameStream> stream;
      std::shared_ptr<limits::Client> budget;  // null: not limited
    };
    std::vector<Member> streams;  // guarded by mu_
  };
  struct Subscriber {
    std::shared_ptr<FrameStream> stream;
    std::shared_ptr<Kind> kind;
    std::shared_ptr<limits::Client> budget;  // null: not limited
    core::Tick resume_from_tick = 0;         // 0: starts with a snapshot
    std::int64_t resume_tick_unix_nanos = 0;
  };
  // Reports one frame to every kind of this tick.
  class FanOut final : public core::FrameSink {
   public:
    std::vector<std::shared_ptr<Kind>> kinds;
    void begin(core::Tick tick, core::Nanos server_time) override;
    void removed(std::string_view id, core::ObjectIndex index) override;
    void indexed(core::ObjectIndex index, std::string_view id) override;
    void object(std::string_view id, core::ObjectIndex index,
                const glm::quat& orientation) override;
    void end() override;
  };
  // A frame prepared under the room's lock for one stream.
  struct Prepared {
    std::shared_ptr<FrameStream> stream;
    ::grpc::ByteBuffer frame;
    FrameStream::FrameType type;
    bool first;  // the stream's first frame (a snapshot, or a resume's catch-up)
  };

  static std::string kind_key(const codec::SubscribeOptions& options);
  ::grpc::ByteBuffer encode_once(Kind& kind, const core::Room& room, v1::FrameKind frame_kind,
                                 core::Tick since, bool* coalesced);
  // The frame of a kind not fed by the tick (interval N > 1, or SEGMENTS)
  // at a tick that is a multiple of N.
  void build_interval_frame(Kind& kind, const core::Room& room);
  // Whether `room`'s tick `tick` had the wall time `unix_nanos`.
  bool same_tick_time(const core::Room& room, core::Tick tick, std::int64_t unix_nanos) const;
  // Offers this tick's frame of s.kind to s.stream; a stream that lags is
  // remembered in watch_.
  void offer(const Subscriber& s);
  // Charges s's budget n updates; false (counted) when it cannot pay.
  bool charge(const Subscriber& s, std::size_t n);

  const std::string room_id_;
  const codec::WallClock clock_;
  const codec::WriterSettings writer_settings_;
  const core::Tick idle_frame_ticks_;
  const core::Clock* const limits_clock_;
  metrics::Metrics* const metrics_;

  mutable std::mutex mu_;
  bool closed_ = false;                                            // guarded by mu_
  std::vector<Subscriber> subscribers_;                            // guarded by mu_
  absl::flat_hash_map<std::string, std::shared_ptr<Kind>> kinds_;  // guarded by mu_
  // Guarded by mu_: streams added since the last tick (they need their
  // snapshot), and with idle_frame_ticks_ > 0 every stream by heartbeat
  // phase (tick % idle_frame_ticks_), in order of arrival.
  std::vector<Subscriber> fresh_;
  std::vector<std::vector<Subscriber>> beats_;
  core::Tick subscribed_ = 0;  // streams ever added: the next phase

  // Tick thread only.
  FanOut fan_out_;  // the kinds fed by the tick's report
  std::vector<std::shared_ptr<Kind>> ticking_;  // every kind of this tick
  class NullSink final : public core::FrameSink {
    void begin(core::Tick, core::Nanos) override {}
    void object(std::string_view, core::ObjectIndex, const glm::quat&) override {}
    void removed(std::string_view, core::ObjectIndex) override {}
    void end() override {}
  } null_sink_;
  core::Tick tick_ = 0;             // the last tick published
  core::Nanos charge_now_{0};       // limits_clock_ at after_tick(): the tick's charges
  std::vector<Prepared> prepared_;  // catch-ups and snapshots for publish()
  // Streams to look at after the next tick: lagging ones, until caught up.
  std::vector<Subscriber> watch_;
  std::vector<Subscriber> sending_;  // publish()'s copy of a list under mu_
};

}  // namespace rotsync::grpc_service
