// ResumeTimer: runs a held-back stream's next step later, on gRPC's timer
// thread, without racing the stream's end (StreamPacer's waits).
//
// The step runs only if the stream's lifecycle still exists and is not
// finishing, and between its begin_op() and end_op(): the stream cannot
// finish, so its reactor cannot be deleted, while the step runs. A new
// arm() replaces the pending one; the timer whose callback is running is
// kept alive until the next arm() (it may be the one calling arm()), and
// destroying the ResumeTimer cancels what is pending.
//
// Thread-safety: arm() from the reactor's reactions or from the step
// itself (never both at once: while a stream waits, no read is pending).
#pragma once

#include <chrono>
#include <functional>
#include <memory>

#include <grpcpp/alarm.h>

#include "server/grpc/call_lifecycle.h"

namespace rotsync::grpc_service {

class ResumeTimer {
 public:
  void arm(std::chrono::system_clock::time_point at, std::weak_ptr<CallLifecycle> call,
           std::function<void()> step) {
    retired_ = std::move(pending_);
    pending_ = std::make_unique<::grpc::Alarm>();
    pending_->Set(at, [call = std::move(call), step = std::move(step)](bool ok) {
      if (!ok) return;  // cancelled
      const auto c = call.lock();
      if (!c || !c->begin_op()) return;
      step();
      c->end_op();
    });
  }

 private:
  std::unique_ptr<::grpc::Alarm> pending_;
  std::unique_ptr<::grpc::Alarm> retired_;
};

}  // namespace rotsync::grpc_service
