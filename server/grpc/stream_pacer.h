// StreamPacer: how a stream's target messages (PushTargets, Sync pushes)
// meet the caller's target rate (--limit-targets-per-s, its burst).
//
// A unary call over the limit is refused at once. A stream is held back
// instead: its reactor stops reading until the caller's bucket has the
// message's targets (HTTP/2 flow control then slows the client down, and
// the message is applied whole, late, rather than lost), and ends the
// stream with RESOURCE_EXHAUSTED, naming the message, when
//   - one message has more targets than the burst (it could never pass), or
//   - the stream has been held back for longer than --limit-stream-throttle
//     without a message passing at once: sustained abuse, not a burst.
//
// Thread-safety: none; one per stream, used from its reactor's reactions
// (which gRPC serialises) and its resume timer (which runs only while no
// read is pending).
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>

#include <absl/status/status.h>

#include "server/core/clock.h"
#include "server/grpc/call_gate.h"

namespace rotsync::grpc_service {

class StreamPacer {
 public:
  struct Decision {
    enum class What { kGo, kWait, kEnd } what = What::kGo;
    std::chrono::system_clock::time_point resume_at;  // kWait: when to try again
    absl::Status status;                              // kEnd: the stream's status
  };

  explicit StreamPacer(std::chrono::milliseconds max_held) : max_held_(max_held) {}

  // Takes n targets of the caller's for one message (gate.take_targets).
  // `retry`: the message was held back and its timer fired; its passing
  // then does not end the stream's being held back (only a message that
  // passes at its first try does), so that a stream over the rate for good
  // is ended after --limit-stream-throttle.
  Decision admit(CallGate& gate, const Caller& caller, std::size_t n, bool retry);

 private:
  const std::chrono::milliseconds max_held_;
  std::optional<core::Nanos> held_since_;  // the stream is being held back since
};

}  // namespace rotsync::grpc_service
