// StreamCaller: the caller of one stream (Subscribe, Sync, PushTargets) for
// as long as the stream lasts: admitted by the call gate when the stream
// starts, counted against the server's --max-streams and the caller's
// --limit-streams, and timed: a stream opened with a token ends with
// UNAUTHENTICATED when the token expires (exp + --auth-leeway), unless a
// Sync stream refreshes it first (replace()).
//
// Thread-safety: none; owned by one reactor, used from its reactions.
#pragma once

#include <memory>

#include <absl/status/status.h>
#include <grpcpp/alarm.h>
#include <grpcpp/grpcpp.h>

#include "server/auth/policy.h"
#include "server/grpc/call_gate.h"
#include "server/grpc/call_lifecycle.h"

namespace rotsync::grpc_service {

class RotsyncService;

class StreamCaller {
 public:
  // `kind`: "subscribe", "sync", "push_targets" (the open-streams metric).
  StreamCaller(RotsyncService& service, const char* kind) : service_(service), kind_(kind) {}
  // Releases what open() counted. Destroy it in OnDone, before the call's
  // lifecycle object.
  ~StreamCaller();
  StreamCaller(const StreamCaller&) = delete;
  StreamCaller& operator=(const StreamCaller&) = delete;

  // Admits the caller for `action` and counts the stream; arms the expiry
  // timer, which ends `call`. The stream's status on error.
  absl::Status open(const ::grpc::ServerContextBase& context, auth::Action action,
                    const char* method, const std::shared_ptr<CallLifecycle>& call);
  // A refreshed caller (Sync's bearer_token): the timer is armed again.
  void replace(Caller next);
  const Caller& caller() const { return caller_; }

 private:
  void arm();

  RotsyncService& service_;
  const char* const kind_;
  Caller caller_;
  std::weak_ptr<CallLifecycle> call_;
  const CallLifecycle* call_key_ = nullptr;  // its key in the service's open streams
  bool counted_ = false;       // in the service's --max-streams
  bool slot_ = false;          // in the caller's --limit-streams
  std::unique_ptr<::grpc::Alarm> expiry_;
};

}  // namespace rotsync::grpc_service
