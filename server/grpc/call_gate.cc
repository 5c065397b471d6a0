#include "server/grpc/call_gate.h"

#include <algorithm>
#include <cctype>
#include <utility>

#include <grpc/grpc_security_constants.h>
#include <spdlog/spdlog.h>

#include "server/auth/failure.h"
#include "server/metrics/metrics.h"

namespace rotsync::grpc_service {
namespace {

limits::LimitConfig limit_config(const config::ServerConfig& c) {
  limits::LimitConfig l;
  l.rpcs_per_s = c.limit_rpcs_per_s;
  l.rpc_burst = c.limit_rpc_burst;
  l.targets_per_s = c.limit_targets_per_s;
  l.target_burst = c.limit_target_burst;
  l.updates_per_s = c.limit_updates_per_s;
  l.update_burst = c.limit_update_burst;
  l.max_streams = c.limit_streams;
  l.max_rooms = c.limit_rooms;
  return l;
}

std::string_view view(const ::grpc::string_ref& s) { return {s.data(), s.size()}; }

// "Bearer <token>": the scheme is case-insensitive (RFC 7235), then one
// space, then the token. Anything else is malformed.
std::optional<std::string_view> bearer_token(std::string_view value) {
  constexpr std::string_view kScheme = "bearer ";
  if (value.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(value[i])) != kScheme[i]) return std::nullopt;
  }
  return value.substr(kScheme.size());
}

std::string rate_text(double per_s) {
  return per_s == static_cast<double>(static_cast<std::int64_t>(per_s))
             ? std::to_string(static_cast<std::int64_t>(per_s))
             : std::to_string(per_s);
}

}  // namespace

CallGate::CallGate(Deps deps)
    : deps_(std::move(deps)),
      required_(!deps_.config.auth_keys.empty() ||
                deps_.config.tls_client_auth != config::TlsClientAuth::kNone),
      clients_(limit_config(deps_.config)),
      anonymous_(std::make_shared<const auth::Principal>(auth::Principal::anonymous_backend())),
      log_budget_(10, 20, deps_.clock.now()) {}

std::int64_t CallGate::now_unix_s() const {
  const std::int64_t ns = deps_.wall_clock.unix_nanos(deps_.clock.now());
  // Floor, also before 1970 (tests may start their clocks anywhere).
  return ns >= 0 ? ns / 1'000'000'000 : -((-ns + 999'999'999) / 1'000'000'000);
}

void CallGate::log_refusal(std::string_view line) {
  std::uint64_t suppressed = 0;
  {
    std::lock_guard lock(log_mu_);
    if (!log_budget_.try_take(1, deps_.clock.now())) {
      ++log_suppressed_;
      return;
    }
    suppressed = std::exchange(log_suppressed_, 0);
  }
  if (suppressed > 0) {
    spdlog::info("{} (and {} more refusals not logged)", line, suppressed);
  } else {
    spdlog::info("{}", line);
  }
}

absl::Status CallGate::refuse(std::string_view reason, std::string_view who,
                              std::string_view peer, std::string_view method,
                              absl::Status status) {
  if (deps_.metrics) {
    if (status.code() == absl::StatusCode::kResourceExhausted) {
      deps_.metrics->rate_limited(reason);
    } else {
      deps_.metrics->auth_failure(reason);
    }
  }
  // The status message is the client's: it never holds the token.
  log_refusal(std::string("refused ") + std::string(method) + " of " + std::string(who) +
              " from " + std::string(peer) + ": " + absl::StatusCodeToString(status.code()) +
              " (" + std::string(reason) + ") " + std::string(status.message()));
  return status;
}

absl::StatusOr<std::shared_ptr<const auth::Principal>> CallGate::verify_bearer(
    std::string_view value, std::string_view method, std::string_view peer,
    std::string_view who) {
  const std::optional<std::string_view> token = bearer_token(value);
  if (!token) {
    return refuse("malformed", who, peer, method,
                  absl::UnauthenticatedError(
                      "the authorization metadata must be 'Bearer <token>'"));
  }
  if (deps_.tokens == nullptr) {
    return refuse("unknown_kid", who, peer, method,
                  absl::UnauthenticatedError(
                      "this server accepts no tokens (it has no --auth-keys)"));
  }
  auth::Verified v = deps_.tokens->verify(*token, now_unix_s());
  if (!v.ok()) {
    return refuse(auth::failure_label(v.failure), who, peer, method,
                  absl::UnauthenticatedError(v.message));
  }
  return std::move(v.principal);
}

absl::StatusOr<std::shared_ptr<const auth::Principal>> CallGate::authenticate(
    const ::grpc::ServerContextBase& context, std::string_view method, std::string_view peer) {
  // With no authentication configured every caller is the anonymous
  // backend (on loopback, config validation sees to that): a token is not
  // read, so that a client set up for a secured server (ROTSYNC_TOKEN in
  // its environment) still works against a local one.
  if (!required_) return anonymous_;
  const auto& metadata = context.client_metadata();
  const auto [first, last] = metadata.equal_range("authorization");
  if (first != last) {
    if (std::next(first) != last) {
      return refuse("malformed", "an unauthenticated caller", peer, method,
                    absl::UnauthenticatedError(
                        "the call carries more than one authorization metadata entry"));
    }
    return verify_bearer(view(first->second), method, peer, "an unauthenticated caller");
  }
  const std::shared_ptr<const ::grpc::AuthContext> auth = context.auth_context();
  if (auth && auth->IsPeerAuthenticated()) {
    // SAN entries first, then the CN: the first one listed as a backend.
    std::string shown;
    for (const char* property : {GRPC_X509_SAN_PROPERTY_NAME, GRPC_X509_CN_PROPERTY_NAME}) {
      for (const ::grpc::string_ref& name : auth->FindPropertyValues(property)) {
        const std::string n(name.data(), name.size());
        if (shown.empty()) shown = n;
        const auto& backends = deps_.config.auth_backend_principals;
        if (std::find(backends.begin(), backends.end(), n) != backends.end()) {
          return std::make_shared<const auth::Principal>(auth::Principal::certificate_backend(n));
        }
      }
    }
    return refuse("certificate", "certificate '" + shown + "'", peer, method,
                  absl::PermissionDeniedError(
                      "the client certificate '" + shown +
                      "' is not a backend's (--auth-backend-principals), and the call "
                      "carries no token"));
  }
  return refuse("missing", "an unauthenticated caller", peer, method,
                absl::UnauthenticatedError(
                    deps_.config.tls_client_auth == config::TlsClientAuth::kNone
                        ? "the call carries no credentials: send 'authorization: Bearer "
                          "<token>' metadata"
                        : "the call carries no credentials: send 'authorization: Bearer "
                          "<token>' metadata or present a client certificate"));
}

absl::StatusOr<Caller> CallGate::admit(const ::grpc::ServerContextBase& context,
                                       auth::Action action, const char* method) {
  Caller caller;
  caller.peer = context.peer();
  caller.method = method;
  auto principal = authenticate(context, method, caller.peer);
  if (!principal.ok()) return principal.status();
  caller.principal = std::move(*principal);
  const core::Nanos now = deps_.clock.now();
  caller.client = clients_.get(caller.principal->limit_key(), now);
  if (!caller.client->take_rpc(now)) {
    return refuse(limits::limit_label(limits::Limit::kRpcs), caller.principal->describe(),
                  caller.peer, method,
                  absl::ResourceExhaustedError(
                      caller.principal->describe() + " is over its limit of " +
                      rate_text(deps_.config.limit_rpcs_per_s) +
                      " calls per second (--limit-rpcs-per-s, burst --limit-rpc-burst)"));
  }
  if (absl::Status s = auth::authorize_action(*caller.principal, action, method); !s.ok()) {
    return refuse("permission_denied", caller.principal->describe(), caller.peer, method,
                  std::move(s));
  }
  return caller;
}

absl::Status CallGate::authorize_room(const Caller& caller, std::string_view room_id) {
  if (absl::Status s = auth::authorize_room(*caller.principal, room_id); !s.ok()) {
    return refuse("permission_denied", caller.principal->describe(), caller.peer, caller.method,
                  std::move(s));
  }
  return absl::OkStatus();
}

absl::Status CallGate::authorize_target(const Caller& caller, std::string_view room_id,
                                        std::string_view object_id, std::string_view owner) {
  if (absl::Status s = auth::authorize_target(*caller.principal, room_id, object_id, owner);
      !s.ok()) {
    return refuse("permission_denied", caller.principal->describe(), caller.peer, caller.method,
                  std::move(s));
  }
  return absl::OkStatus();
}

std::optional<std::chrono::system_clock::time_point> CallGate::expiry(
    const Caller& caller) const {
  if (caller.principal->expires_at == 0) return std::nullopt;
  // The steady clock's equivalent of exp + leeway, as a system_clock
  // deadline for gRPC's timers.
  const std::int64_t end_unix_s =
      caller.principal->expires_at + deps_.config.auth_leeway.count();
  const std::int64_t left_ns = end_unix_s * 1'000'000'000 -
                               deps_.wall_clock.unix_nanos(deps_.clock.now());
  return std::chrono::system_clock::now() + std::chrono::nanoseconds(std::max<std::int64_t>(left_ns, 0));
}

absl::Status CallGate::check_unexpired(const Caller& caller) {
  const std::int64_t exp = caller.principal->expires_at;
  if (exp == 0 || now_unix_s() < exp + deps_.config.auth_leeway.count()) return absl::OkStatus();
  return refuse("expired", caller.principal->describe(), caller.peer, caller.method,
                absl::UnauthenticatedError(
                    "the stream's token expired at " + std::to_string(exp) +
                    " (unix seconds; leeway " + std::to_string(deps_.config.auth_leeway.count()) +
                    " s): open a new stream with a fresh token, or send one on this Sync "
                    "stream (bearer_token) before it expires"));
}

absl::StatusOr<Caller> CallGate::refresh(const Caller& current, std::string_view token,
                                         std::string_view room_id) {
  if (current.principal->source != auth::Principal::Source::kToken) {
    return absl::InvalidArgumentError(
        "bearer_token: this stream was not opened with a token, so it has none to refresh");
  }
  auto principal = verify_bearer(std::string("Bearer ") + std::string(token), "Sync", current.peer,
                                 current.principal->describe() + " (refreshing its stream)");
  if (!principal.ok()) return principal.status();
  if ((*principal)->issuer != current.principal->issuer ||
      (*principal)->subject != current.principal->subject) {
    return refuse("permission_denied", current.principal->describe(), current.peer, "Sync",
                  absl::PermissionDeniedError(
                      "bearer_token: a stream's fresh token must be for the principal that "
                      "opened it, " + current.principal->describe() + "; it is for " +
                      (*principal)->describe()));
  }
  Caller next = current;
  next.principal = std::move(*principal);
  if (absl::Status s = auth::authorize_action(*next.principal, auth::Action::kSync, "Sync");
      !s.ok()) {
    return refuse("permission_denied", next.principal->describe(), next.peer, "Sync",
                  std::move(s));
  }
  if (absl::Status s = authorize_room(next, room_id); !s.ok()) return s;
  return next;
}

limits::Client::TargetGrant CallGate::take_targets(const Caller& caller, std::size_t n) {
  limits::Client::TargetGrant grant = caller.client->take_targets(n, deps_.clock.now());
  if (!grant.granted && deps_.metrics) {
    deps_.metrics->rate_limited(limits::limit_label(limits::Limit::kTargets));
  }
  return grant;
}

absl::Status CallGate::targets_refused(const Caller& caller, std::size_t n,
                                       const limits::Client::TargetGrant& grant) const {
  if (!grant.retry_at) {
    return absl::ResourceExhaustedError(
        std::to_string(n) + " targets at once are more than " +
        caller.principal->describe() + " may ever send at once (--limit-target-burst " +
        std::to_string(deps_.config.limit_target_burst) + ")");
  }
  return absl::ResourceExhaustedError(
      caller.principal->describe() + " is over its limit of " +
      rate_text(deps_.config.limit_targets_per_s) +
      " targets per second (--limit-targets-per-s, burst --limit-target-burst)");
}

absl::Status CallGate::open_stream(const Caller& caller) {
  if (caller.client->open_stream()) return absl::OkStatus();
  return refuse(limits::limit_label(limits::Limit::kStreams), caller.principal->describe(),
                caller.peer, caller.method,
                absl::ResourceExhaustedError(
                    caller.principal->describe() + " has " +
                    std::to_string(caller.client->open_streams()) +
                    " open streams, its limit (--limit-streams)"));
}

void CallGate::close_stream(const Caller& caller) { caller.client->close_stream(); }

absl::StatusOr<std::shared_ptr<void>> CallGate::claim_room(const Caller& caller) {
  if (!caller.client->add_room()) {
    return refuse(limits::limit_label(limits::Limit::kRooms), caller.principal->describe(),
                  caller.peer, "CreateRoom",
                  absl::ResourceExhaustedError(
                      caller.principal->describe() + " holds " +
                      std::to_string(caller.client->rooms()) +
                      " rooms, its limit (--limit-rooms); delete one first"));
  }
  // The claim releases the slot when the room goes (or its creation fails).
  std::shared_ptr<limits::Client> client = caller.client;
  return std::shared_ptr<void>(nullptr, [client](void*) { client->remove_room(); });
}

void CallGate::note_limited(const Caller& caller, std::string_view limit,
                            const absl::Status& status) {
  refuse(limit, caller.principal->describe(), caller.peer, caller.method, status).IgnoreError();
}

}  // namespace rotsync::grpc_service
