#include "load/streams.h"

#include <cstdint>

namespace rotsync::load::internal {

void fill_target(v1::ObjectTarget& out, const PendingTarget& t) {
  out.set_object_id(t.slot->object_id);
  v1::Quaternion* q = out.mutable_target()->mutable_quaternion();
  q->set_x(static_cast<float>(t.target.x));
  q->set_y(static_cast<float>(t.target.y));
  q->set_z(static_cast<float>(t.target.z));
  q->set_w(static_cast<float>(t.target.w));
}

void Subscriber::on_frame(const v1::Frame& frame, std::size_t bytes) {
  const auto now = SteadyClock::now();
  const std::int64_t now_us = steady_us(now);
  const std::int64_t wall_us = wall_now_us();
  const std::int64_t server_us =
      frame.server_time().seconds() * 1'000'000 + frame.server_time().nanos() / 1'000;
  const std::int64_t window_start = shared_.measure_start_us.load(std::memory_order_relaxed);
  const std::int64_t window_end = shared_.measure_end_us.load(std::memory_order_relaxed);
  latencies_.clear();
  for (const v1::ObjectState& os : frame.objects()) {
    const auto it = room_.slot_of.find(os.object_id());
    if (it == room_.slot_of.end()) continue;
    ObjectView& view = objects_[it->second];
    const Quat q{os.orientation().x(), os.orientation().y(), os.orientation().z(),
                 os.orientation().w()};
    PushView push;
    if (view.known && read_slot(*room_.slots[it->second], push) && push.push_id != 0 &&
        push.push_id != view.credited && push.sent_wall_us != 0 &&
        server_us >= push.sent_wall_us &&
        abs_dot(q, push.target) > abs_dot(view.q, push.target) + 1e-9) {
      view.credited = push.push_id;
      if (push.intended_us >= window_start && push.intended_us < window_end) {
        latencies_.push_back(positive_us(now_us - push.intended_us));
        PushSlot& slot = *room_.slots[it->second];
        std::uint64_t seen = slot.seen_push_id.load(std::memory_order_relaxed);
        while (seen < push.push_id &&
               !slot.seen_push_id.compare_exchange_weak(seen, push.push_id)) {
        }
        if (seen < push.push_id) shared_.pushes_visible.fetch_add(1, std::memory_order_relaxed);
      }
    }
    view.q = q;
    view.known = true;
  }
  std::lock_guard lock(mu_);
  ++interval_.frames;
  interval_.updates += static_cast<std::uint64_t>(frame.objects_size());
  interval_.bytes += bytes;
  if (have_last_) interval_.gap.record(positive_us(now_us - steady_us(last_)));
  interval_.staleness.record(positive_us(wall_us - server_us));
  for (std::uint64_t l : latencies_) interval_.push_to_visible.record(l);
  if (!have_last_) shared_.first_frames.fetch_add(1, std::memory_order_relaxed);
  have_last_ = true;
  last_ = now;
}

}  // namespace rotsync::load::internal
