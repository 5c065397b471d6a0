// Fuzz target: rotsync-load's wire reader of frames (load/frame_wire.h),
// both entry points: FrameReader::parse at both depths, and count_pieces
// over the same bytes split in pieces (as gRPC hands a message over in
// slices), plus orientation() of every object.
//
// The first byte chooses how the rest is split for count_pieces: pieces of
// (byte & 0x3f) + 1 bytes, with an empty piece after each when bit 6 is
// set; the rest is a SubscribeResponse (or SyncResponse: the same bytes).
//
// Invariants beyond not crashing or reading out of bounds:
//   - count_pieces agrees with parse at kCount on every input: the same
//     verdict, and when it reads, the same tick, time, kind and counts;
//   - what parse reads at kObjects it reads at kCount too, with the same
//     results, and the objects it lists are as many as it counts;
//   - where protobuf also parses the bytes, the reader decodes what
//     protobuf does: tick, time, kind, counts, every id and orientation
//     (bit for bit).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "load/frame_wire.h"
#include "rotsync/v1/rotsync.pb.h"
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/stubs/logging.h>

#include "tests/fuzz/fuzz_check.h"

namespace {

using rotsync::load::internal::FrameReader;
using rotsync::load::internal::WireObject;
using rotsync::load::internal::WireQuat;

bool same_head(const FrameReader& a, const FrameReader& b) {
  return a.tick() == b.tick() && a.seconds() == b.seconds() && a.nanos() == b.nanos() &&
         a.kind() == b.kind() && a.removed_count() == b.removed_count() &&
         a.object_count() == b.object_count();
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The indexes in a COMPACT index list (pairs of varints (gap, extra)), read
// with protobuf's own varint reader; the reader accepted the frame, so the
// list is well formed.
std::uint64_t index_list_size(const std::string& list) {
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const std::uint8_t*>(list.data()),
                                            static_cast<int>(list.size()));
  std::uint64_t n = 0, gap = 0, extra = 0;
  while (in.ReadVarint64(&gap) && in.ReadVarint64(&extra)) n += extra + 1;
  return n;
}

}  // namespace

// Protobuf logs every string field that is not UTF-8: quiet, as the
// fuzzer makes many.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned control = data[0];
  const std::uint8_t* bytes = data + 1;
  const std::size_t n = size - 1;

  FrameReader objects, counted, pieced;
  const bool read_objects = objects.parse(bytes, n, FrameReader::Depth::kObjects);
  const bool read_count = counted.parse(bytes, n, FrameReader::Depth::kCount);

  std::vector<FrameReader::Piece> pieces;
  const std::size_t step = (control & 0x3fu) + 1;
  for (std::size_t at = 0; at < n; at += step) {
    pieces.push_back({bytes + at, std::min(step, n - at)});
    if ((control & 0x40u) != 0) pieces.push_back({bytes + at, 0});
  }
  const bool read_pieces = pieced.count_pieces(pieces.data(), pieces.size());

  FUZZ_CHECK(read_pieces == read_count, "count_pieces and parse(kCount) agree on validity");
  if (read_count) {
    FUZZ_CHECK(same_head(pieced, counted), "count_pieces reads what parse(kCount) reads");
    FUZZ_CHECK(counted.objects().empty(), "kCount lists no objects");
  }
  if (read_objects) {
    FUZZ_CHECK(read_count, "what kObjects reads, kCount reads");
    FUZZ_CHECK(same_head(objects, counted), "both depths read the same frame");
    FUZZ_CHECK(objects.objects().size() + objects.indexed_object_count() ==
                   objects.object_count(),
               "the objects listed (and the COMPACT and SEGMENTS ones) are the objects counted");
  }

  rotsync::v1::SubscribeResponse response;
  const bool protobuf = response.ParseFromArray(bytes, static_cast<int>(n));
  if (!read_objects) {
    // Orientation of nothing; but the reader must still not have crashed.
    return 0;
  }
  std::vector<WireQuat> orientations;
  std::vector<bool> decoded;
  for (const WireObject& o : objects.objects()) {
    WireQuat q;
    decoded.push_back(FrameReader::orientation(o, q));
    orientations.push_back(q);
  }
  if (!protobuf) return 0;
  const rotsync::v1::Frame& f = response.frame();
  FUZZ_CHECK(objects.tick() == f.tick(), "the tick protobuf reads");
  FUZZ_CHECK(objects.seconds() == f.server_time().seconds() &&
                 objects.nanos() == f.server_time().nanos(),
             "the time protobuf reads");
  FUZZ_CHECK(objects.kind() == static_cast<std::int32_t>(f.kind()), "the kind protobuf reads");
  const std::uint64_t compact_removed = index_list_size(f.compact().removed()) +
                                         index_list_size(f.segments().removed());
  const std::uint64_t compact_changed = index_list_size(f.compact().changed()) +
                                         index_list_size(f.segments().rested()) +
                                         index_list_size(f.segments().turning());
  FUZZ_CHECK(objects.removed_count() ==
                 static_cast<std::size_t>(f.removed_object_ids_size()) + compact_removed,
             "the removals protobuf reads");
  FUZZ_CHECK(objects.object_count() ==
                 static_cast<std::size_t>(f.objects_size()) + compact_changed,
             "the objects protobuf reads");
  FUZZ_CHECK(objects.compact().present == f.has_compact(), "COMPACT where protobuf sees it");
  FUZZ_CHECK(objects.segments().present == f.has_segments(), "SEGMENTS where protobuf sees it");
  FUZZ_CHECK(objects.segments().component_bits == f.segments().component_bits() &&
                 objects.segments().turns == f.segments().turns() &&
                 objects.segments().turn_orientations == f.segments().turn_orientations() &&
                 objects.segments().rest_orientations == f.segments().rest_orientations() &&
                 objects.segments().entries.size() ==
                     static_cast<std::size_t>(f.segments().index_entries_size()),
             "the SEGMENTS pieces protobuf reads");
  FUZZ_CHECK(objects.compact().component_bits == f.compact().component_bits(),
             "the component bits protobuf reads");
  FUZZ_CHECK(objects.compact().orientations == f.compact().orientations(),
             "the orientations protobuf reads");
  FUZZ_CHECK(objects.compact().entries.size() ==
                 static_cast<std::size_t>(f.compact().index_entries_size()),
             "the index entries protobuf reads");
  for (int i = 0; i < f.compact().index_entries_size(); ++i) {
    const auto& e = f.compact().index_entries(i);
    const auto& mine = objects.compact().entries[static_cast<std::size_t>(i)];
    FUZZ_CHECK(mine.first == e.index() && mine.second == e.object_id(),
               "the index entry protobuf reads");
  }
  for (int i = 0; i < f.objects_size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const rotsync::v1::ObjectState& o = f.objects(i);
    FUZZ_CHECK(objects.objects()[k].id == o.object_id(), "the id protobuf reads");
    FUZZ_CHECK(decoded[k], "an orientation protobuf reads is read");
    const WireQuat& q = orientations[k];
    const rotsync::v1::Quaternion& p = o.orientation();
    FUZZ_CHECK(same_bits(q.x, p.x()) && same_bits(q.y, p.y()) && same_bits(q.z, p.z()) &&
                   same_bits(q.w, p.w()),
               "the orientation protobuf reads, bit for bit");
  }
  return 0;
}
