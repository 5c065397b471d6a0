// The streaming calls of rotsync::client::Client (client.h): reading frames
// (Subscription, CallbackSubscription), pushing targets (TargetPusher), and
// both on one stream (SyncStream).
//
// Common rules
//   * A stream object is move-only and owns its gRPC call. Destroying one
//     that has not ended cancels the call and waits for gRPC to release it,
//     so destruction never leaks a call and never blocks for long.
//   * cancel() is thread-safe: any thread may call it, any number of times,
//     also while another thread is blocked in the object's next()/write().
//     It ends the stream promptly; the final status is then CANCELLED
//     (unless the stream had already ended for another reason).
//   * Everything else is for one thread at a time, except that SyncStream
//     allows one thread pushing while another reads (what gRPC allows).
//   * The connection's token source (ConnectOptions::token) is called once,
//     when the stream starts; if it fails, the stream object is made
//     already ended, with UNAUTHENTICATED and the source's message as its
//     status (next() returns nullopt, write()/push() false, finish() the
//     status). A stream outlives its token: rotsyncd ends it with
//     UNAUTHENTICATED once the token expires (exp plus the server's
//     leeway), unless a SyncStream sends a fresh one (refresh_token()).
//   * Frames carry orientations the server computed in float, widened to
//     math::Quat (double); Euler angles, when asked for, are in degrees.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "rotsync/client/target.h"
#include "rotsync/client/types.h"

namespace rotsync::client {

class Client;

// A COMPACT stream's index table: ids[i] is the object index i stands for
// (empty: none). A stream's table is what resumes a COMPACT stream on a new
// one (SubscribeOptions::resume_compact_table): object indexes are the
// room's, so the table stays right across streams.
struct CompactIndexTable {
  std::vector<std::string> ids;
};

struct SubscribeOptions {
  // Only these objects; empty for every object of the room, including those
  // created later.
  std::vector<std::string> object_ids;
  // Also send each orientation as Euler angles in this sequence ("YXZ"
  // intrinsic, "xyz" extrinsic), in degrees; empty for none. kProto only.
  std::string euler_sequence;
  // A frame only at ticks that are multiples of this (0 or 1: every tick
  // that changed something), with everything changed since the previous
  // one: 3 at 60 Hz is 20 frames a second.
  std::uint32_t frame_interval_ticks = 1;
  // kCompact: objects by room index and orientations quantised to within
  // max_error_deg of the server's (0: 0.3 degrees), about 4 bytes per
  // object instead of about 33. Frames are decoded here: the caller sees
  // the same Frame values, with Frame::max_error_deg set. A frame that
  // cannot be decoded ends the stream with DATA_LOSS.
  // kSegments: each object's motion when it changes (Frame::motions: at
  // rest, or a turn evaluated at any tick with ObjectMotion::orientation_at,
  // within max_error_deg of the server at every tick; below about 0.006
  // degrees, float orientations, within 1e-5 rad); a steady turn is sent
  // once. Objects by room index, as kCompact.
  FrameEncoding encoding = FrameEncoding::kProto;
  double max_error_deg = 0;
  // Resume after a reconnect: the tick and server_time of the last frame
  // applied from a previous stream with the same options (RoomState keeps
  // both). The first frame is then COALESCED (what changed since; apply it
  // to the state kept) when the server still can, else a SNAPSHOT. A
  // COMPACT or SEGMENTS resume also needs the old stream's index table as of that frame
  // (compact_table()); without it the stream ends at once with
  // INVALID_ARGUMENT, as it would be unable to decode the first frame.
  std::uint64_t resume_from_tick = 0;
  std::chrono::system_clock::time_point resume_tick_time{};
  std::optional<CompactIndexTable> resume_compact_table = std::nullopt;
};

// A blocking reader of a room's frames: a snapshot first, then one frame per
// tick that changed something.
class Subscription {
 public:
  Subscription(Subscription&&) noexcept;
  Subscription& operator=(Subscription&&) noexcept;
  ~Subscription();

  // Blocks until the next frame arrives, or returns nullopt once the stream
  // has ended (see status()). An unknown room or a bad euler_sequence shows
  // here: nullopt at once and NOT_FOUND / INVALID_ARGUMENT.
  std::optional<Frame> next();
  // Why the stream ended, once next() has returned nullopt: CANCELLED after
  // cancel(), NOT_FOUND when the room was deleted, UNAVAILABLE when the
  // server went away, OK if the server ended it normally. OK before the end.
  absl::Status status() const;
  // Thread-safe: ends the stream; a blocked next() returns nullopt soon.
  void cancel();
  // COMPACT streams: the index table as of the last frame next() returned.
  CompactIndexTable compact_table() const;

 private:
  friend class Client;
  friend class CallbackSubscription;
  struct Impl;
  explicit Subscription(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Subscription delivered to callbacks: on_frame for every frame, then
// on_done once with the final status (as Subscription::status()). Both run
// on a thread this object owns, one at a time and in order, never on the
// caller's thread. Callbacks may call cancel() but must not block for long
// (frames queue up in gRPC meanwhile; the server then coalesces them).
class CallbackSubscription {
 public:
  CallbackSubscription(const CallbackSubscription&) = delete;
  CallbackSubscription& operator=(const CallbackSubscription&) = delete;
  // Cancels the stream and joins the thread, after on_done has run. From
  // inside a callback it cancels and lets the thread finish on its own
  // (on_done still runs, after the current callback returns).
  ~CallbackSubscription();

  // Thread-safe, also from inside the callbacks.
  void cancel();
  // Blocks until on_done has returned. Must not be called from a callback.
  void wait();
  // True once on_done has returned. Thread-safe.
  bool done() const;

 private:
  friend class Client;
  struct State;
  explicit CallbackSubscription(std::shared_ptr<State> state);
  std::shared_ptr<State> state_;
};

// A client-streaming push of targets to one room. Each write() is one
// PushTargetsRequest, which the server accepts as it arrives; a bad target
// ends the stream (its status names the message's index) and the targets
// accepted before it stay.
class TargetPusher {
 public:
  TargetPusher(TargetPusher&&) noexcept;
  TargetPusher& operator=(TargetPusher&&) noexcept;
  // If finish() was not called: cancels the stream (targets already
  // accepted stay) and waits for gRPC to release it.
  ~TargetPusher();

  // Sends the targets as one message. Blocks while gRPC's flow control
  // holds it back. False: the stream has ended (a bad target, the server
  // went away, cancel()); finish() says why.
  bool write(const TargetList& targets);
  bool write(std::string_view object_id, const Target& target);
  // Closes the stream and returns the number of targets the server
  // accepted over its whole life, or the status that ended it. Call once;
  // a second call returns FAILED_PRECONDITION.
  absl::StatusOr<std::uint64_t> finish();
  // Thread-safe.
  void cancel();

 private:
  friend class Client;
  struct Impl;
  explicit TargetPusher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One bidirectional stream of a game client: push targets (as
// TargetPusher::write) and read frames (as Subscription::next). One thread
// may push while another reads.
class SyncStream {
 public:
  SyncStream(SyncStream&&) noexcept;
  SyncStream& operator=(SyncStream&&) noexcept;
  ~SyncStream();

  // Sends the targets as one message. False: the stream has ended, or
  // close() was called; next() then drains what is left and status() says
  // why. A bad target ends the whole stream with INVALID_ARGUMENT.
  bool push(const TargetList& targets);
  // Sends a fresh bearer token for this stream (SyncRequest.bearer_token),
  // which the server otherwise ends with UNAUTHENTICATED when the token it
  // was opened with expires. The token (without "Bearer ") must be for the
  // same principal (issuer and subject) and still allow Sync on the room;
  // it replaces the stream's credentials from this message on. Send it
  // before the old token's exp plus the server's --auth-leeway (30 s by
  // default). A token the server refuses ends the stream (UNAUTHENTICATED,
  // or PERMISSION_DENIED for another principal; INVALID_ARGUMENT when the
  // stream was not opened with a token). Thread-safety and the return
  // value as push(). The token is sent as given, never logged.
  bool refresh_token(std::string token);
  // As Subscription::next().
  std::optional<Frame> next();
  // No more pushes (half-close). Frames keep coming until the server ends
  // the stream or cancel() is called.
  void close();
  // As Subscription::status().
  absl::Status status() const;
  // Thread-safe.
  void cancel();
  // As Subscription::compact_table(); the reading side's.
  CompactIndexTable compact_table() const;

 private:
  friend class Client;
  struct Impl;
  explicit SyncStream(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rotsync::client
