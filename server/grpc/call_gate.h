// CallGate: the one place where every call is authenticated, authorized
// and charged to its caller's limits, before any room is touched.
//
// Who calls (admit):
//   1. a bearer token (`authorization: Bearer <token>` metadata), verified
//      by the Authenticator (auth/authenticator.h): the token's principal;
//   2. else a client certificate that TLS verified, whose SAN entry or CN
//      is listed in --auth-backend-principals: a backend;
//   3. when no authentication is configured (no --auth-keys and
//      --tls-client-auth none, which config validation allows on loopback
//      listeners alone, or with --insecure): every caller is the anonymous
//      backend, and a token it sends is not read.
//   Otherwise UNAUTHENTICATED (no credential, a bad token: its reason) or
//   PERMISSION_DENIED (a certificate that is not a backend's).
// Then one RPC is charged to the caller's rate (RESOURCE_EXHAUSTED beyond
// --limit-rpcs-per-s and its burst), and the caller's role must allow the
// method (PERMISSION_DENIED: auth/policy.h). The room (authorize_room) and,
// for targets, each object's owner (authorize_target) are checked by the
// service once it knows them.
//
// Limits are per principal (auth::Principal::limit_key: a token's issuer
// and subject, a certificate's name, or every anonymous caller together):
// RPCs and targets per second (token buckets), open streams, and rooms
// created and not deleted (limits/client_limits.h).
//
// Every refusal is counted (rotsync_auth_failures_total{reason},
// rotsync_rate_limited_total{limit}) and logged at info with the reason,
// the principal and the peer, never the token; at most 10 lines a second
// (a burst of 20), the rest counted in the next line, so that a client
// hammering with bad tokens cannot fill the disk.
//
// Thread-safety: every member may be called from any thread at once.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <grpcpp/grpcpp.h>

#include "server/auth/authenticator.h"
#include "server/auth/policy.h"
#include "server/auth/principal.h"
#include "server/codec/model_codec.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/limits/client_limits.h"
#include "server/limits/token_bucket.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::grpc_service {

// A caller admitted by the gate: who it is and its limits. Cheap to copy.
struct Caller {
  std::shared_ptr<const auth::Principal> principal;
  std::shared_ptr<limits::Client> client;
  std::string peer;            // "ipv4:127.0.0.1:50312", for logs
  const char* method = "";     // the RPC ("SetTarget"), for logs
};

class CallGate {
 public:
  struct Deps {
    const config::ServerConfig& config;
    auth::Authenticator* tokens;  // null: tokens are not accepted (no --auth-keys)
    const core::Clock& clock;     // the limits' and the tokens' time
    codec::WallClock wall_clock;  // unix time of clock's times, for token exp/nbf/iat
    metrics::Metrics* metrics;    // may be null
  };
  explicit CallGate(Deps deps);

  // Authentication is configured: anonymous callers are refused.
  bool authentication_required() const noexcept { return required_; }

  // Who calls `method`, charged one RPC, its role allowing `action`.
  // `method` is a string literal (the RPC's name).
  absl::StatusOr<Caller> admit(const ::grpc::ServerContextBase& context, auth::Action action,
                               const char* method);
  // The caller may use room `room_id` (checked before the room is looked up).
  absl::Status authorize_room(const Caller& caller, std::string_view room_id);
  // The caller may steer object `object_id` of `room_id`, owned by `owner`.
  absl::Status authorize_target(const Caller& caller, std::string_view room_id,
                                std::string_view object_id, std::string_view owner);
  // UNAUTHENTICATED once the caller's token has expired (exp + leeway):
  // streams check each message, as the cache checks each unary call.
  absl::Status check_unexpired(const Caller& caller);
  // When the caller's credential stops being valid (exp + leeway), for a
  // stream's timer; nullopt when it does not expire.
  std::optional<std::chrono::system_clock::time_point> expiry(const Caller& caller) const;

  // A Sync stream's fresh token: the same principal (issuer and subject)
  // for the same room, still allowed to Sync. UNAUTHENTICATED for a bad
  // token, PERMISSION_DENIED for another subject or a room out of scope,
  // INVALID_ARGUMENT when the stream was not opened with a token.
  absl::StatusOr<Caller> refresh(const Caller& current, std::string_view token,
                                 std::string_view room_id);

  // n targets from the caller now (limits::Client::take_targets); counts a
  // refusal in rotsync_rate_limited_total{limit="targets"}.
  limits::Client::TargetGrant take_targets(const Caller& caller, std::size_t n);
  // RESOURCE_EXHAUSTED naming the target limit, for a refused grant.
  absl::Status targets_refused(const Caller& caller, std::size_t n,
                               const limits::Client::TargetGrant& grant) const;

  // A stream slot of the caller's (--limit-streams): RESOURCE_EXHAUSTED.
  // On success the caller holds it until close_stream().
  absl::Status open_stream(const Caller& caller);
  void close_stream(const Caller& caller);
  // A room slot of the caller's (--limit-rooms), held by the returned
  // claim until it is destroyed (when the room is deleted).
  absl::StatusOr<std::shared_ptr<void>> claim_room(const Caller& caller);

  // A refusal the service decided (a room's queue share): counted under
  // `limit` and logged like the gate's own.
  void note_limited(const Caller& caller, std::string_view limit, const absl::Status& status);

  // The gate's clock, as the limits see it.
  core::Nanos now() const { return deps_.clock.now(); }
  std::int64_t now_unix_s() const;
  limits::ClientRegistry& clients() { return clients_; }

 private:
  absl::StatusOr<std::shared_ptr<const auth::Principal>> authenticate(
      const ::grpc::ServerContextBase& context, std::string_view method, std::string_view peer);
  // `who` names the caller in refusal logs ("an unauthenticated caller", or
  // the principal refreshing its stream).
  absl::StatusOr<std::shared_ptr<const auth::Principal>> verify_bearer(std::string_view value,
                                                                       std::string_view method,
                                                                       std::string_view peer,
                                                                       std::string_view who);
  // Counts and logs a refusal; returns `status` for the caller to answer.
  absl::Status refuse(std::string_view reason, std::string_view who, std::string_view peer,
                      std::string_view method, absl::Status status);
  void log_refusal(std::string_view line);

  const Deps deps_;
  const bool required_;
  limits::ClientRegistry clients_;
  std::shared_ptr<const auth::Principal> anonymous_;

  std::mutex log_mu_;
  limits::TokenBucket log_budget_;     // guarded by log_mu_
  std::uint64_t log_suppressed_ = 0;  // guarded by log_mu_
};

}  // namespace rotsync::grpc_service
