// A bound on how long a test may wait on a client stream: a stream that
// never ends fails its test instead of hanging it. Header-only.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace rotsync::testing {

// Calls `stream.cancel()` after `timeout` unless destroyed first; fired()
// says whether it did. `stream` must outlive the watchdog.
class StreamWatchdog {
 public:
  template <typename Stream>
  StreamWatchdog(Stream& stream, std::chrono::milliseconds timeout)
      : thread_([this, &stream, timeout] {
          std::unique_lock lock(mutex_);
          if (!cv_.wait_for(lock, timeout, [this] { return done_; })) {
            fired_ = true;
            stream.cancel();
          }
        }) {}
  StreamWatchdog(const StreamWatchdog&) = delete;
  StreamWatchdog& operator=(const StreamWatchdog&) = delete;
  ~StreamWatchdog() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool fired() const { return fired_.load(); }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::atomic<bool> fired_{false};
  std::thread thread_;  // last: it starts once the others exist
};

}  // namespace rotsync::testing
