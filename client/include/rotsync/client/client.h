// rotsync::client::Client: the rotsync.v1 service from C++.
//
//   auto client = rotsync::client::Client::connect("127.0.0.1:50051");
//   if (!client.ok()) return client.status();
//   auto room = client->create_room("lobby", 60);
//   ObjectCreate spec;
//   spec.object_id = "ship";
//   spec.max_speed_rad_per_s = 3.14;  // half a turn per second
//   auto ship = client->create_object("lobby", spec);
//   auto q = client->set_target("lobby", "ship",
//       Target::euler("YXZ", {90, 0, 0}, math::AngleUnit::kDegrees));
//   auto sub = client->subscribe("lobby");
//   while (auto frame = sub.next()) { ... }
//   // sub.status(): why the stream ended
//
// Credentials (credentials.h): a bearer token from a TokenSource, attached
// to every call as `authorization: Bearer <token>`, and TLS or mTLS channel
// credentials:
//   TlsFiles files;
//   files.root_ca_path = "ca.pem";
//   auto tls = tls_credentials(files);
//   if (!tls.ok()) return tls.status();
//   ConnectOptions o;
//   o.credentials = *tls;
//   o.token = token_file("/run/secrets/rotsync-token");
//   auto client = Client::connect("rotsync.example:50051", o);
// rotsyncd refuses a call without a valid credential with UNAUTHENTICATED
// ("the call carries no credentials", "token expired at ...") and one its
// role, rooms or objects do not allow with PERMISSION_DENIED; both come back
// here with their code and message, as every status does.
//
// Errors: every call returns absl::Status or absl::StatusOr<T>. A status the
// server (or gRPC) gave keeps its code, one to one (gRPC's and Abseil's codes
// are the same list: INVALID_ARGUMENT with a message naming the field,
// NOT_FOUND, ALREADY_EXISTS, RESOURCE_EXHAUSTED, UNAVAILABLE when the server
// cannot be reached or is shutting down, DEADLINE_EXCEEDED when a call runs
// past ConnectOptions::call_timeout, CANCELLED after cancel()). Calls never
// throw for anything the server or the network does.
//
// Validation is the server's: the client sends what it is given (Target
// and ObjectCreate are not checked here), so that there is one authority and
// one set of messages.
//
// Units and frames: see types.h and target.h (radians, radians per second,
// hertz; x y z w quaternions; right-handed, world = q * local).
//
// Thread-safety: a Client is cheap to copy (copies share one gRPC channel)
// and every method of it may be called from any number of threads at once
// (ConnectOptions::token is then called from those threads too). Stream
// objects (streams.h) have their own rules.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "rotsync/client/credentials.h"
#include "rotsync/client/streams.h"
#include "rotsync/client/target.h"
#include "rotsync/client/types.h"
#include "rotsync/math/types.h"

namespace grpc {
class Channel;
class ChannelCredentials;
}  // namespace grpc

namespace rotsync::client {

namespace internal {
struct Connection;
}  // namespace internal

struct ConnectOptions {
  // Deadline of each unary call, from when it starts. Zero or negative: no
  // deadline. Streams (subscribe, sync, push_targets) never get one: they
  // are meant to last.
  std::chrono::milliseconds call_timeout{10'000};
  // Queue calls (unary and streams) while the channel connects or
  // reconnects, up to their deadline, instead of failing at once with
  // UNAVAILABLE when the server is not reachable.
  bool wait_for_ready = false;
  // Positive: connect() waits up to this long for the channel to connect
  // and returns UNAVAILABLE if it does not. Zero: connect() returns at once
  // and the channel connects at the first call.
  std::chrono::milliseconds connect_timeout{0};

  // --- credentials (credentials.h) ------------------------------------------

  // The channel's security: null for plaintext (insecure) gRPC; TLS or mTLS
  // from tls_credentials(), or any grpc::ChannelCredentials. Not used by
  // from_channel(), whose channel has its own.
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  // The name the server's TLS certificate must carry (and the TLS SNI),
  // when it is not the address's host: connecting to 10.0.0.5:50051 with a
  // certificate for rotsync.internal. gRPC applies it as a channel
  // argument (GRPC_SSL_TARGET_NAME_OVERRIDE_ARG), so it lives here rather
  // than in the credentials. Empty: the address's host. Ignored by
  // from_channel().
  std::string tls_server_name;
  // Called at the start of every unary call and stream for the bearer
  // token to attach (static_token(), token_file(), or your own); empty:
  // no token, e.g. for mTLS, or for a server without authentication (which
  // refuses calls that carry one).
  TokenSource token;
  // connect() refuses to send a token over a plaintext channel to an
  // address that is not loopback (127.0.0.0/8, ::1, localhost, a unix:
  // socket), where anyone on the path could read and replay it. Set this
  // when something else protects the link (a TLS-terminating sidecar, an
  // encrypted private network). Ignored by from_channel().
  bool allow_plaintext_token = false;
};

// Callback form of subscribe(). Both run on the CallbackSubscription's own
// thread, never concurrently; on_done runs exactly once, last, with the
// stream's final status (as Subscription::status(): CANCELLED after
// cancel(), NOT_FOUND when the room is deleted...).
using FrameCallback = std::function<void(Frame frame)>;
using DoneCallback = std::function<void(absl::Status status)>;

class Client {
 public:
  // A client of the server at `address` ("host:port", or any gRPC target
  // such as "dns:///rotsync.example:50051" or "unix:///run/rotsync.sock"),
  // over options.credentials (null: a plaintext channel).
  // Errors: INVALID_ARGUMENT for an empty address; FAILED_PRECONDITION when
  // options.token is set, the channel is plaintext (no credentials, or
  // insecure ones), the address is not loopback and
  // options.allow_plaintext_token is not set (nothing is sent; the message
  // says what to do); UNAVAILABLE when options.connect_timeout is positive
  // and the channel did not connect in time (a TLS handshake that fails,
  // say for an unknown CA, shows here or at the first call as UNAVAILABLE).
  static absl::StatusOr<Client> connect(std::string address,
                                        ConnectOptions options = {});

  // A client over a channel made by the caller (its own credentials,
  // channel arguments, interceptors, or one shared with other stubs).
  // options.call_timeout, wait_for_ready, connect_timeout and token apply;
  // credentials, tls_server_name and allow_plaintext_token do not: the
  // library cannot see where such a channel leads or whether it is
  // encrypted, so it does not make the plaintext check, and the caller,
  // who built the channel, answers for sending options.token over it.
  // Errors: INVALID_ARGUMENT for a null channel; UNAVAILABLE as connect().
  static absl::StatusOr<Client> from_channel(
      std::shared_ptr<grpc::Channel> channel, ConnectOptions options = {});

  // The address given to connect(); empty for from_channel().
  const std::string& address() const noexcept;

  // --- rooms ----------------------------------------------------------------

  // tick_hz: ticks per second, 1 to 240; 0 for the server's default.
  absl::StatusOr<Room> create_room(std::string_view room_id,
                                   double tick_hz = 0) const;
  absl::StatusOr<Room> get_room(std::string_view room_id) const;
  // One page of rooms ordered by id. page_size 1 to 1000, 0 for the
  // server's default (100); page_token from the previous page, empty first.
  absl::StatusOr<Page<Room>> list_rooms_page(
      std::uint32_t page_size = 0, std::string_view page_token = {}) const;
  // Every room, following next_page_token through all pages. Not a
  // snapshot: rooms created or deleted meanwhile may or may not appear.
  // Error INTERNAL if the server returns a page token twice (a loop).
  absl::StatusOr<std::vector<Room>> list_rooms(
      std::uint32_t page_size = 0) const;
  // Deletes the room and its objects; its subscriptions end with NOT_FOUND.
  absl::Status delete_room(std::string_view room_id) const;

  // --- objects --------------------------------------------------------------

  // The object appears in the room's next frame.
  absl::StatusOr<Object> create_object(std::string_view room_id,
                                       const ObjectCreate& object) const;
  // As of the room's last tick.
  absl::StatusOr<Object> get_object(std::string_view room_id,
                                    std::string_view object_id) const;
  absl::StatusOr<Page<Object>> list_objects_page(
      std::string_view room_id, std::uint32_t page_size = 0,
      std::string_view page_token = {}) const;
  // Every object of the room, ordered by id, through all pages.
  absl::StatusOr<std::vector<Object>> list_objects(
      std::string_view room_id, std::uint32_t page_size = 0) const;
  // The deletion appears in the room's next frame.
  absl::Status delete_object(std::string_view room_id,
                             std::string_view object_id) const;
  // From the next tick on. Radians per second, finite, >= 0.
  absl::Status set_object_speed(std::string_view room_id,
                                std::string_view object_id,
                                double max_speed_rad_per_s) const;

  // --- targets --------------------------------------------------------------

  // Takes effect at the room's next tick. Returns the target as a
  // quaternion; for a relative target, the rotation (which the room
  // composes with the current target when it applies it).
  absl::StatusOr<math::Quat> set_target(std::string_view room_id,
                                        std::string_view object_id,
                                        const Target& target) const;
  // All accepted, or none (the status names the first bad entry by index).
  // Returns the number accepted: targets.size().
  absl::StatusOr<std::uint32_t> batch_set_targets(
      std::string_view room_id, const TargetList& targets) const;
  // A stream of targets for one room, for a high-rate producer.
  TargetPusher push_targets(std::string room_id) const;

  // --- frames ---------------------------------------------------------------

  // The room's frames: a snapshot, then one frame per tick that changed
  // something (or coalesced frames, if the reader falls behind).
  Subscription subscribe(std::string room_id,
                         SubscribeOptions options = {}) const;
  // The same, delivered to callbacks on a thread the returned object owns
  // (see FrameCallback). Destroying it cancels the stream and joins the
  // thread, after on_done has run.
  std::unique_ptr<CallbackSubscription> subscribe(
      std::string room_id, SubscribeOptions options, FrameCallback on_frame,
      DoneCallback on_done) const;
  // One bidirectional stream: push targets and read the room's frames.
  SyncStream sync(std::string room_id, SubscribeOptions options = {}) const;

  // --- health ---------------------------------------------------------------

  // The server's answer to the standard gRPC health check (grpc.health.v1)
  // for `service`: "" for the server as a whole, "rotsync.v1.RotsyncService"
  // for the service. rotsyncd answers SERVING while it serves and
  // NOT_SERVING once it shuts down. Errors: NOT_FOUND for a service the
  // server does not know; UNAVAILABLE when it cannot be reached.
  absl::StatusOr<HealthStatus> health(std::string_view service = "") const;

 private:
  explicit Client(std::shared_ptr<const internal::Connection> connection)
      : connection_(std::move(connection)) {}
  std::shared_ptr<const internal::Connection> connection_;
};

}  // namespace rotsync::client
