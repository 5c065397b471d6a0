#include "server/grpc/call_lifecycle.h"

namespace rotsync::grpc_service {

void CallLifecycle::request_finish(const ::grpc::Status& status) {
  std::optional<::grpc::Status> finish_now;
  {
    std::lock_guard lock(mu_);
    if (finish_status_) return;
    finish_status_ = status;
    finish_now = take_finish_locked();
  }
  if (finish_now) finish(*finish_now);
}

bool CallLifecycle::begin_op() {
  std::lock_guard lock(mu_);
  if (finish_status_) return false;
  ++starting_ops_;
  return true;
}

void CallLifecycle::end_op() {
  std::optional<::grpc::Status> finish_now;
  {
    std::lock_guard lock(mu_);
    --starting_ops_;
    if (finish_status_) finish_now = take_finish_locked();
  }
  if (finish_now) finish(*finish_now);
}

bool CallLifecycle::finishing() const {
  std::lock_guard lock(mu_);
  return finish_status_.has_value();
}

void CallLifecycle::detach() {
  std::lock_guard lock(mu_);
  finisher_ = nullptr;
  finished_ = true;
  if (!finish_status_) finish_status_ = ::grpc::Status::CANCELLED;
}

std::optional<::grpc::Status> CallLifecycle::take_finish_locked() {
  if (finished_ || starting_ops_ > 0 || finisher_ == nullptr || busy_locked()) {
    return std::nullopt;
  }
  finished_ = true;
  return finish_status_;
}

void CallLifecycle::finish(const ::grpc::Status& status) {
  // Not detached before this call: OnDone (which detaches) needs Finish,
  // which is this call. Read under the mutex, called without it.
  Finisher* finisher = nullptr;
  {
    std::lock_guard lock(mu_);
    finisher = finisher_;
  }
  if (finisher) finisher->finish(status);
}

}  // namespace rotsync::grpc_service
