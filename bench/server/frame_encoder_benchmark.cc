// The cost of a room's frame on the tick thread: codec::FrameEncoder, which
// every subscriber of a kind shares, against a baseline that builds and
// serialises a fresh message per frame (what a per-subscriber encoder would
// pay for each subscriber). Figures: docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <glm/ext/quaternion_float.hpp>

#include "rotsync/math/euler.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/frame_encoder.h"
#include "server/codec/geometry_codec.h"

namespace {

using rotsync::codec::FrameEncoder;

struct Objects {
  std::vector<std::string> ids;
  std::vector<glm::quat> orientations;
};

// n objects with ids like a game's ("obj-000042") and random orientations.
Objects make_objects(std::size_t n) {
  std::mt19937 rng(42);
  std::normal_distribution<float> g;
  Objects o;
  for (std::size_t i = 0; i < n; ++i) {
    std::string id = std::to_string(i);
    o.ids.push_back("obj-" + std::string(id.size() < 6 ? 6 - id.size() : 0, '0') + id);
    o.orientations.push_back(glm::normalize(glm::quat(g(rng), g(rng), g(rng), g(rng))));
  }
  return o;
}

void report(benchmark::State& state, std::size_t n, std::size_t bytes) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["ns_per_object"] = benchmark::Counter(
      static_cast<double>(state.iterations() * n),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bytes_per_frame"] = static_cast<double>(bytes);
}

void encode_with(benchmark::State& state, std::optional<rotsync::math::EulerSequence> euler) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Objects o = make_objects(n);
  FrameEncoder encoder("room", {}, euler, {});
  rotsync::core::Tick tick = 0;
  for (auto _ : state) {
    ++tick;
    encoder.begin(tick, rotsync::core::Nanos(static_cast<std::int64_t>(tick) * 16'666'667));
    for (std::size_t i = 0; i < n; ++i) encoder.object(o.ids[i], static_cast<rotsync::core::ObjectIndex>(i), o.orientations[i]);
    encoder.end();
    benchmark::DoNotOptimize(encoder.bytes().data());
  }
  report(state, n, encoder.bytes().size());
}

void BM_FrameEncoder(benchmark::State& state) { encode_with(state, std::nullopt); }

void BM_FrameEncoderEuler(benchmark::State& state) {
  encode_with(state, *rotsync::math::EulerSequence::parse("YXZ"));
}

// Baseline: a new message for every frame, serialised into a new string.
void BM_FreshMessagePerFrame(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Objects o = make_objects(n);
  std::size_t bytes = 0;
  rotsync::core::Tick tick = 0;
  for (auto _ : state) {
    rotsync::v1::SubscribeResponse message;
    rotsync::v1::Frame* frame = message.mutable_frame();
    frame->set_room_id("room");
    frame->set_tick(++tick);
    frame->set_kind(rotsync::v1::FRAME_KIND_DELTA);
    for (std::size_t i = 0; i < n; ++i) {
      rotsync::v1::ObjectState* s = frame->add_objects();
      s->set_object_id(o.ids[i]);
      rotsync::codec::to_proto(o.orientations[i], s->mutable_orientation());
    }
    std::string out = message.SerializeAsString();
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  report(state, n, bytes);
}

BENCHMARK(BM_FrameEncoder)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_FrameEncoderEuler)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_FreshMessagePerFrame)->Arg(100)->Arg(1000)->Arg(10000);

}  // namespace

BENCHMARK_MAIN();
