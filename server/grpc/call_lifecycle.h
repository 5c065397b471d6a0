// CallLifecycle: when a streaming call's reactor may start an operation and
// when it must Finish, in one place for every stream (Subscribe, Sync,
// PushTargets).
//
// gRPC's reactor rules, which this class enforces for its reactor:
//   * Finish exactly once, never while an operation the reactor started
//     (a read or a write) is being started or is in flight, and also after
//     OnCancel (or OnDone never runs);
//   * no StartRead or StartWrite after Finish.
// A reaction may run inline inside StartRead/StartWrite/Finish when they are
// called from a thread that is not gRPC's, so no lock is ever held while
// calling into the reactor: decisions are taken under the mutex, actions
// after it is released.
//
// The first request_finish() wins (client cancel, room deleted: NOT_FOUND,
// shutdown: UNAVAILABLE, a bad message: its status, an expired token:
// UNAUTHENTICATED); Finish happens as soon as nothing is in flight.
//
// A subclass that keeps more state under the same mutex (FrameStream, with
// its write in flight) tells busy_locked() when Finish must wait for it.
//
// Thread-safety: every public method is thread-safe.
#pragma once

#include <mutex>
#include <optional>

#include <grpcpp/grpcpp.h>

namespace rotsync::grpc_service {

class CallLifecycle {
 public:
  // The reactor's Finish. Called once, without any lock held.
  class Finisher {
   public:
    virtual ~Finisher() = default;
    virtual void finish(const ::grpc::Status& status) = 0;
  };

  // `finisher` outlives its use: the reactor calls detach() in OnDone
  // before it is deleted.
  explicit CallLifecycle(Finisher* finisher) : finisher_(finisher) {}
  virtual ~CallLifecycle() = default;
  CallLifecycle(const CallLifecycle&) = delete;
  CallLifecycle& operator=(const CallLifecycle&) = delete;

  // Ends the call with `status` as soon as the rules allow (the first
  // request wins; later ones are ignored).
  void request_finish(const ::grpc::Status& status);
  // Brackets a StartRead (or any operation) the reactor starts itself:
  // begin_op() is false once the call is finishing (do not start it);
  // otherwise Finish waits until end_op().
  bool begin_op();
  void end_op();
  bool finishing() const;
  // The reactor is done (OnDone): never call it again.
  void detach();

 protected:
  // Under mu_: a Finish now, if the rules allow, and its status.
  std::optional<::grpc::Status> take_finish_locked();
  // Under mu_: an operation of the subclass's own is in flight.
  virtual bool busy_locked() const { return false; }
  // Calls the finisher (no lock held).
  void finish(const ::grpc::Status& status);
  bool detached_locked() const { return finisher_ == nullptr; }

  mutable std::mutex mu_;
  std::optional<::grpc::Status> finish_status_;  // guarded by mu_: requested

 private:
  Finisher* finisher_;     // guarded by mu_; null after detach()
  int starting_ops_ = 0;   // guarded by mu_
  bool finished_ = false;  // guarded by mu_: Finish called
};

}  // namespace rotsync::grpc_service
