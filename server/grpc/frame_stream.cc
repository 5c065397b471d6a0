#include "server/grpc/frame_stream.h"

#include <utility>

#include "server/metrics/metrics.h"

namespace rotsync::grpc_service {

FrameStream::FrameStream(Writer* writer, std::size_t max_queued, metrics::Metrics* metrics)
    : CallLifecycle(writer), writer_(writer), max_queued_(max_queued), metrics_(metrics) {}

bool FrameStream::waiting_for_snapshot() const {
  std::lock_guard lock(mu_);
  return !queue_ && !finish_status_;
}

FrameStream::Need FrameStream::need() const {
  std::lock_guard lock(mu_);
  if (finish_status_) return {};
  if (!queue_) return {Need::What::kSnapshot, 0};
  if (!queue_->lagging()) return {};
  if (write_in_flight_ || !queue_->needs_catch_up()) return {Need::What::kDraining, 0};
  return {Need::What::kCatchUp, queue_->covered_through()};
}

void FrameStream::start(core::Tick tick, const ::grpc::ByteBuffer& first, FrameType type) {
  {
    std::lock_guard lock(mu_);
    if (queue_ || finish_status_) return;
    queue_.emplace(max_queued_, tick);  // the first frame is its first write
    write_in_flight_ = true;
  }
  write(first, type);
}

bool FrameStream::offer(core::Tick prev_tick, core::Tick tick, const ::grpc::ByteBuffer& frame,
                        Charge* charge) {
  std::optional<::grpc::ByteBuffer> now;
  {
    std::lock_guard lock(mu_);
    if (!queue_ || finish_status_) return false;
    if (charge != nullptr && queue_->accepts(prev_tick, tick) &&
        !charge->budget->take_updates(charge->entries, charge->now)) {
      charge->refused = true;
      queue_->hold_back();
      return true;
    }
    now = queue_->offer(prev_tick, tick, frame);
    if (now) {
      write_in_flight_ = true;
    } else if (queue_->lagging()) {
      return true;
    }
  }
  if (now) write(*now, FrameType::kDelta);
  return false;
}

void FrameStream::offer_catch_up(core::Tick tick, const ::grpc::ByteBuffer& frame,
                                 FrameType type) {
  std::optional<::grpc::ByteBuffer> now;
  {
    std::lock_guard lock(mu_);
    if (!queue_ || finish_status_ || !queue_->needs_catch_up()) return;
    now = queue_->offer_catch_up({queue_->covered_through(), tick, frame});
    if (now) write_in_flight_ = true;
  }
  if (now) write(*now, type);
}

void FrameStream::on_write_done(bool ok) {
  std::optional<::grpc::ByteBuffer> next;
  std::optional<::grpc::Status> finish_now;
  {
    std::lock_guard lock(mu_);
    write_in_flight_ = false;
    if (!ok && !finish_status_) {
      // The peer is gone or the call was cancelled; OnCancel follows, but
      // nothing more can be written either way.
      finish_status_ = ::grpc::Status(::grpc::StatusCode::CANCELLED, "stream write failed");
    }
    if (!finish_status_) {
      next = queue_->write_done();
      if (next) write_in_flight_ = true;
    } else {
      finish_now = take_finish_locked();
    }
  }
  // A frame queued behind the one just written keeps its kind's count at
  // write start; queued frames are always deltas (catch-ups are written at
  // once, when the stream is drained).
  if (next) write(*next, FrameType::kDelta);
  if (finish_now) finish(*finish_now);
}

std::uint64_t FrameStream::frames_dropped() const {
  std::lock_guard lock(mu_);
  return queue_ ? queue_->dropped() : 0;
}

std::uint64_t FrameStream::frames_held_back() const {
  std::lock_guard lock(mu_);
  return queue_ ? queue_->held_back() : 0;
}

std::uint64_t FrameStream::catch_ups() const {
  std::lock_guard lock(mu_);
  return queue_ ? queue_->coalesced() : 0;
}

void FrameStream::write(const ::grpc::ByteBuffer& bytes, FrameType type) {
  if (metrics_) {
    const std::size_t size = bytes.Length();
    if (type == FrameType::kSnapshot) {
      metrics_->snapshot_sent(size);
    } else {
      metrics_->frame_sent(size, type == FrameType::kCoalesced);
    }
  }
  // The reactor cannot be done here: OnDone needs Finish, and Finish waits
  // for this write (write_in_flight_ is set).
  writer_->start_write(bytes);
}

}  // namespace rotsync::grpc_service
