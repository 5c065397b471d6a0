#include "server/grpc/stream_pacer.h"

#include <string>

namespace rotsync::grpc_service {

StreamPacer::Decision StreamPacer::admit(CallGate& gate, const Caller& caller, std::size_t n,
                                         bool retry) {
  const limits::Client::TargetGrant grant = gate.take_targets(caller, n);
  if (grant.granted) {
    if (!retry) held_since_.reset();
    return {};
  }
  Decision d;
  if (!grant.retry_at) {
    d.what = Decision::What::kEnd;
    d.status = gate.targets_refused(caller, n, grant);
    return d;
  }
  const core::Nanos now = gate.now();
  if (!held_since_) held_since_ = now;
  if (now - *held_since_ > max_held_) {
    d.what = Decision::What::kEnd;
    d.status = absl::ResourceExhaustedError(
        std::string(gate.targets_refused(caller, n, grant).message()) + ", held back for " +
        std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(now - *held_since_)
                           .count()) +
        " ms without a break (--limit-stream-throttle)");
    return d;
  }
  d.what = Decision::What::kWait;
  d.resume_at = std::chrono::system_clock::now() + (*grant.retry_at - now);
  return d;
}

}  // namespace rotsync::grpc_service
