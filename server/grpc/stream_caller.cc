#include "server/grpc/stream_caller.h"

#include <string>
#include <utility>

#include "server/grpc/rotsync_service.h"
#include "server/metrics/metrics.h"

#include <spdlog/spdlog.h>

namespace rotsync::grpc_service {

StreamCaller::~StreamCaller() {
  // Destroying the alarm cancels it; its callback then sees ok == false.
  expiry_.reset();
  if (slot_) service_.gate().close_stream(caller_);
  if (counted_) service_.close_stream(kind_, call_key_);
}

absl::Status StreamCaller::open(const ::grpc::ServerContextBase& context, auth::Action action,
                                const char* method, const std::shared_ptr<CallLifecycle>& call) {
  call_ = call;
  call_key_ = call.get();
  if (auto s = service_.check_serving(); !s.ok()) return s;
  auto caller = service_.gate().admit(context, action, method);
  if (!caller.ok()) return caller.status();
  caller_ = std::move(*caller);
  if (auto s = service_.open_stream(kind_, call); !s.ok()) return s;
  counted_ = true;
  if (auto s = service_.gate().open_stream(caller_); !s.ok()) return s;
  slot_ = true;
  arm();
  return absl::OkStatus();
}

void StreamCaller::replace(Caller next) {
  caller_ = std::move(next);
  arm();
}

void StreamCaller::arm() {
  expiry_.reset();
  const auto deadline = service_.gate().expiry(caller_);
  if (!deadline) return;
  const ::grpc::Status expired(
      ::grpc::StatusCode::UNAUTHENTICATED,
      "the stream's token expired (exp " + std::to_string(caller_.principal->expires_at) +
          " unix seconds, plus the server's leeway): open a new stream with a fresh token, "
          "or send one on a Sync stream (bearer_token) before it expires");
  // The callback touches neither the reactor nor the service: only the
  // call's lifecycle (if it is still there) and the metrics, which outlive
  // the server.
  metrics::Metrics* metrics = service_.deps().metrics;
  // The log line is made now: at expiry only what the callback holds is
  // used (the global logger outlives the server).
  const std::string line = std::string("refused ") + caller_.method + " of " +
                           caller_.principal->describe() + " from " + caller_.peer +
                           ": UNAUTHENTICATED (expired) " + expired.error_message();
  expiry_ = std::make_unique<::grpc::Alarm>();
  expiry_->Set(*deadline, [call = call_, expired, metrics, line](bool ok) {
    if (!ok) return;  // cancelled: the stream ended or was refreshed
    if (auto c = call.lock()) {
      if (!c->finishing()) {
        if (metrics) metrics->auth_failure("expired");
        spdlog::info("{}", line);
      }
      c->request_finish(expired);
    }
  });
}

}  // namespace rotsync::grpc_service
