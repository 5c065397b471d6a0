// RoomStreams: a room's subscribers, and the room's publisher.
//
// Each tick (runtime::RoomPublisher):
//   sink()       the room reports its frame; it is encoded once per kind of
//                subscription (object filter, Euler sequence) in use, never
//                per subscriber; with no subscribers nothing is encoded;
//   after_tick() under the room's lock: snapshots for new subscribers and
//                catch-up frames for drained lagging ones, each built once
//                per kind of subscription and starting tick;
//   publish()    without the room's lock: hands every stream its frame
//                (shared, reference-counted bytes). A stream that cannot
//                take it drops it and catches up later; nobody waits.
//
// A new subscriber is sent its snapshot at the room's next tick, so the
// snapshot and the frames after it come from the same tick sequence.
//
// Thread-safety: add(), remove(), close() and finish_all() from any thread;
// sink(), after_tick() and publish() from the tick thread only (which the
// RoomHub's lock and TickDriver guarantee).
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <absl/container/flat_hash_map.h>
#include <grpcpp/grpcpp.h>

#include "server/codec/frame_encoder.h"
#include "server/codec/model_codec.h"
#include "server/grpc/frame_stream.h"
#include "server/runtime/room_registry.h"

namespace rotsync::grpc_service {

class RoomStreams final : public runtime::RoomPublisher {
 public:
  RoomStreams(std::string room_id, codec::WallClock clock);
  ~RoomStreams() override;

  // Subscribes `stream` with `options` (room_id already checked). False
  // when the room was closed (deleted): the caller answers NOT_FOUND.
  bool add(std::shared_ptr<FrameStream> stream, const codec::SubscribeOptions& options);
  void remove(const FrameStream* stream);
  std::size_t subscriber_count() const;

  // Ends every stream with `status` (server shutdown).
  void finish_all(const ::grpc::Status& status);

  // runtime::RoomPublisher
  core::FrameSink& sink() override;
  void after_tick(const core::Room& room) override;
  void publish() override;
  void close() override;  // the room was deleted: streams end NOT_FOUND

 private:
  // One kind of subscription: its encoder and this tick's frame.
  struct Kind {
    Kind(std::string key_in, std::string room_id, const codec::SubscribeOptions& options,
         codec::WallClock clock)
        : key(std::move(key_in)),
          encoder(std::move(room_id), options.object_ids, options.euler, clock) {}
    const std::string key;
    codec::FrameEncoder encoder;  // tick thread only
    ::grpc::ByteBuffer frame;     // tick thread only: the last tick's frame...
    std::optional<core::Tick> frame_tick;  // ...and its tick
    std::size_t streams = 0;      // guarded by mu_
  };
  struct Subscriber {
    std::shared_ptr<FrameStream> stream;
    std::shared_ptr<Kind> kind;
  };
  // Reports one frame to every kind of this tick.
  class FanOut final : public core::FrameSink {
   public:
    std::vector<std::shared_ptr<Kind>> kinds;
    void begin(core::Tick tick, core::Nanos server_time) override;
    void object(std::string_view id, const glm::quat& orientation) override;
    void removed(std::string_view id) override;
    void end() override;
  };
  // A frame prepared under the room's lock for one stream.
  struct Prepared {
    std::shared_ptr<FrameStream> stream;
    ::grpc::ByteBuffer frame;
    FrameStream::FrameType type;
  };

  static std::string kind_key(const codec::SubscribeOptions& options);
  ::grpc::ByteBuffer encode_once(Kind& kind, const core::Room& room, v1::FrameKind frame_kind,
                                 core::Tick since, bool* coalesced);

  const std::string room_id_;
  const codec::WallClock clock_;

  mutable std::mutex mu_;
  bool closed_ = false;                                            // guarded by mu_
  std::vector<Subscriber> subscribers_;                            // guarded by mu_
  absl::flat_hash_map<std::string, std::shared_ptr<Kind>> kinds_;  // guarded by mu_

  // Tick thread only.
  FanOut fan_out_;
  class NullSink final : public core::FrameSink {
    void begin(core::Tick, core::Nanos) override {}
    void object(std::string_view, const glm::quat&) override {}
    void removed(std::string_view) override {}
    void end() override {}
  } null_sink_;
  bool encoded_ = false;            // this tick's frame was encoded
  core::Tick tick_ = 0;             // the last tick published
  core::Tick prev_tick_ = 0;        // the tick published before it
  bool published_any_ = false;
  std::vector<Prepared> prepared_;  // catch-ups and snapshots for publish()
  std::vector<Subscriber> sending_; // publish()'s copy of subscribers_
};

}  // namespace rotsync::grpc_service
