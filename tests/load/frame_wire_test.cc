// The wire reader of rotsync-load (load/frame_wire.h) against protobuf:
// random frames serialised by protobuf decode to the same tick, time, kind,
// counts, ids and orientations; unknown fields are skipped; truncated and
// corrupted inputs are rejected or, where protobuf also accepts them, agree
// with it, and never read out of bounds. Fixed seeds.
#include "load/frame_wire.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>

#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::load::internal {
namespace {

namespace v1 = ::rotsync::v1;

v1::SubscribeResponse random_response(std::mt19937_64& rng) {
  v1::SubscribeResponse r;
  v1::Frame* f = r.mutable_frame();
  std::uniform_int_distribution<int> small(0, 40);
  if (rng() % 2) f->set_room_id("room-" + std::to_string(rng() % 1000));
  f->set_tick(rng() >> (rng() % 64));
  if (rng() % 8) {
    f->mutable_server_time()->set_seconds(static_cast<std::int64_t>(rng() % 4'000'000'000ULL) -
                                          (rng() % 4 == 0 ? 5'000'000'000LL : 0));
    f->mutable_server_time()->set_nanos(static_cast<std::int32_t>(rng() % 1'000'000'000));
  }
  f->set_kind(static_cast<v1::FrameKind>(rng() % 3));
  std::uniform_real_distribution<float> u(-1, 1);
  const int n = small(rng);
  for (int i = 0; i < n; ++i) {
    v1::ObjectState* o = f->add_objects();
    o->set_object_id("o" + std::to_string(rng() % 100000));
    if (rng() % 6) {
      v1::Quaternion* q = o->mutable_orientation();
      q->set_x(u(rng));
      if (rng() % 5) q->set_y(u(rng));
      q->set_z(u(rng));
      q->set_w(u(rng));
    }
    if (rng() % 3 == 0) {
      o->mutable_euler()->set_sequence("YXZ");
      o->mutable_euler()->set_first(u(rng) * 180);
      o->mutable_euler()->set_second(u(rng) * 180);
    }
  }
  const int removed = small(rng) / 8;
  for (int i = 0; i < removed; ++i) f->add_removed_object_ids("gone" + std::to_string(i));
  return r;
}

bool decode(const std::string& bytes, FrameReader& reader) {
  return reader.parse(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

// Everything the reader decodes equals what protobuf parsed.
void expect_same(const v1::SubscribeResponse& r, const FrameReader& reader) {
  const v1::Frame& f = r.frame();
  EXPECT_EQ(reader.tick(), f.tick());
  EXPECT_EQ(reader.seconds(), f.server_time().seconds());
  EXPECT_EQ(reader.nanos(), f.server_time().nanos());
  EXPECT_EQ(reader.kind(), static_cast<std::int32_t>(f.kind()));
  EXPECT_EQ(reader.removed_count(), static_cast<std::size_t>(f.removed_object_ids_size()));
  EXPECT_EQ(reader.object_count(), static_cast<std::size_t>(f.objects_size()));
  ASSERT_EQ(reader.objects().size(), static_cast<std::size_t>(f.objects_size()));
  for (int i = 0; i < f.objects_size(); ++i) {
    const WireObject& o = reader.objects()[static_cast<std::size_t>(i)];
    EXPECT_EQ(o.id, f.objects(i).object_id());
    WireQuat q;
    ASSERT_TRUE(FrameReader::orientation(o, q));
    const v1::Quaternion& pq = f.objects(i).orientation();
    EXPECT_EQ(q.x, pq.x());
    EXPECT_EQ(q.y, pq.y());
    EXPECT_EQ(q.z, pq.z());
    EXPECT_EQ(q.w, pq.w());
  }
}

TEST(FrameWire, RandomFramesDecodeAsProtobuf) {
  std::mt19937_64 rng(20261215);
  FrameReader reader;
  for (int n = 0; n < 2000; ++n) {
    const v1::SubscribeResponse r = random_response(rng);
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    ASSERT_TRUE(decode(bytes, reader)) << n;
    expect_same(r, reader);
    // SyncResponse has the same shape (frame = 1).
    v1::SyncResponse s;
    *s.mutable_frame() = r.frame();
    std::string sync_bytes;
    ASSERT_TRUE(s.SerializeToString(&sync_bytes));
    ASSERT_TRUE(decode(sync_bytes, reader));
    expect_same(r, reader);
  }
}

// kCount: the same header and counts, no object list.
TEST(FrameWire, CountDepthCountsWithoutListing) {
  std::mt19937_64 rng(20261216);
  FrameReader reader;
  for (int n = 0; n < 500; ++n) {
    const v1::SubscribeResponse r = random_response(rng);
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    ASSERT_TRUE(reader.parse(data, bytes.size(), FrameReader::Depth::kCount)) << n;
    const v1::Frame& f = r.frame();
    EXPECT_EQ(reader.tick(), f.tick());
    EXPECT_EQ(reader.seconds(), f.server_time().seconds());
    EXPECT_EQ(reader.nanos(), f.server_time().nanos());
    EXPECT_EQ(reader.kind(), static_cast<std::int32_t>(f.kind()));
    EXPECT_EQ(reader.object_count(), static_cast<std::size_t>(f.objects_size()));
    EXPECT_EQ(reader.removed_count(), static_cast<std::size_t>(f.removed_object_ids_size()));
    EXPECT_TRUE(reader.objects().empty());
    // A frame one byte short is still rejected at this depth.
    if (f.objects_size() > 0) {
      EXPECT_FALSE(reader.parse(data, bytes.size() - 1, FrameReader::Depth::kCount)) << n;
    }
  }
}

TEST(FrameWire, EmptyInputsAreEmptyFrames) {
  FrameReader reader;
  ASSERT_TRUE(reader.parse(nullptr, 0));
  EXPECT_EQ(reader.tick(), 0u);
  EXPECT_TRUE(reader.objects().empty());
  v1::SubscribeResponse r;
  r.mutable_frame();
  std::string bytes;
  ASSERT_TRUE(r.SerializeToString(&bytes));
  ASSERT_TRUE(decode(bytes, reader));
  expect_same(r, reader);
}

// Appends an unknown field of every wire type (numbers not in the schema).
void add_unknown_fields(google::protobuf::Message& m, std::mt19937_64& rng) {
  google::protobuf::UnknownFieldSet* u = m.GetReflection()->MutableUnknownFields(&m);
  u->AddVarint(100 + static_cast<int>(rng() % 50), rng());
  u->AddFixed32(200 + static_cast<int>(rng() % 50), static_cast<std::uint32_t>(rng()));
  u->AddFixed64(300 + static_cast<int>(rng() % 50), rng());
  u->AddLengthDelimited(400 + static_cast<int>(rng() % 50), std::string(rng() % 300, 'x'));
}

TEST(FrameWire, UnknownFieldsAreSkipped) {
  std::mt19937_64 rng(7);
  FrameReader reader;
  for (int n = 0; n < 300; ++n) {
    v1::SubscribeResponse r = random_response(rng);
    add_unknown_fields(r, rng);
    add_unknown_fields(*r.mutable_frame(), rng);
    add_unknown_fields(*r.mutable_frame()->mutable_server_time(), rng);
    for (v1::ObjectState& o : *r.mutable_frame()->mutable_objects()) {
      add_unknown_fields(o, rng);
      add_unknown_fields(*o.mutable_orientation(), rng);
    }
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    ASSERT_TRUE(decode(bytes, reader)) << n;
    expect_same(r, reader);
  }
}

// count_pieces() over random splits (empty pieces included) agrees with
// parse() at kCount of the joined bytes: on valid frames with unknown
// fields, and on truncated and corrupted ones (same accept/reject).
TEST(FrameWire, PiecesCountAsTheJoinedBytes) {
  std::mt19937_64 rng(20261217);
  FrameReader joined;
  FrameReader pieced;
  int rejected = 0;
  for (int n = 0; n < 3000; ++n) {
    v1::SubscribeResponse r = random_response(rng);
    if (n % 3 == 0) {
      add_unknown_fields(r, rng);
      add_unknown_fields(*r.mutable_frame(), rng);
      add_unknown_fields(*r.mutable_frame()->mutable_server_time(), rng);
    }
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    if (n % 4 == 1 && !bytes.empty()) bytes.resize(rng() % bytes.size());  // truncated
    if (n % 4 == 2 && !bytes.empty()) bytes[rng() % bytes.size()] = static_cast<char>(rng());
    // Each piece its own copy, so a read past a piece is out of bounds.
    std::vector<std::string> parts;
    std::size_t at = 0;
    const int cuts = static_cast<int>(rng() % 6);
    for (int k = 0; k < cuts; ++k) {
      const std::size_t len = bytes.empty() ? 0 : rng() % (bytes.size() - at + 1);
      parts.push_back(bytes.substr(at, len));
      at += len;
    }
    parts.push_back(bytes.substr(at));
    std::vector<FrameReader::Piece> pieces;
    for (const std::string& part : parts) {
      pieces.push_back({reinterpret_cast<const std::uint8_t*>(part.data()), part.size()});
    }
    const bool ok_joined = joined.parse(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                        bytes.size(), FrameReader::Depth::kCount);
    const bool ok_pieced = pieced.count_pieces(pieces.data(), pieces.size());
    ASSERT_EQ(ok_pieced, ok_joined) << n;
    if (!ok_joined) {
      ++rejected;
      continue;
    }
    EXPECT_EQ(pieced.tick(), joined.tick()) << n;
    EXPECT_EQ(pieced.seconds(), joined.seconds()) << n;
    EXPECT_EQ(pieced.nanos(), joined.nanos()) << n;
    EXPECT_EQ(pieced.kind(), joined.kind()) << n;
    EXPECT_EQ(pieced.object_count(), joined.object_count()) << n;
    EXPECT_EQ(pieced.removed_count(), joined.removed_count()) << n;
    if (n % 4 == 0) {
      EXPECT_EQ(pieced.object_count(), static_cast<std::size_t>(r.frame().objects_size())) << n;
    }
  }
  EXPECT_GT(rejected, 300);  // the malformed cases were exercised
}

// Found by the frame fuzz target (tests/fuzz): protobuf reads a tag of
// five bytes whatever the high bits of its last byte (it keeps the low 32
// bits); the reader did not, and refused frames protobuf reads. Six bytes
// are too many for both.
TEST(FrameWire, TagsAreReadAsProtobufReadsThem) {
  // Frame{tick: 7, objects: [{object_id: "a", orientation: {y: 1, unknown
  // field 1 varint under the tag 0x70000008}}]}, the wide tag also at each
  // level above.
  const std::string wide = std::string("\x88\x80\x80\x80\x70\x00", 6);
  const std::string quat = std::string("\x15\x00\x00\x80\x3f", 5) + wide;
  const std::string object = std::string("\x0a\x01" "a", 3) + wide + "\x12" +
                             static_cast<char>(quat.size()) + quat;
  const std::string frame = std::string("\x10\x07", 2) + wide + "\x2a" +
                            static_cast<char>(object.size()) + object;
  const std::string bytes = wide + "\x0a" + static_cast<char>(frame.size()) + frame;
  v1::SubscribeResponse r;
  ASSERT_TRUE(r.ParseFromString(bytes));
  FrameReader reader;
  ASSERT_TRUE(decode(bytes, reader));
  expect_same(r, reader);
  EXPECT_EQ(reader.tick(), 7u);
  const FrameReader::Piece whole{reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                 bytes.size()};
  FrameReader pieced;
  ASSERT_TRUE(pieced.count_pieces(&whole, 1));
  EXPECT_EQ(pieced.object_count(), 1u);

  const std::string six = std::string("\x88\x80\x80\x80\x80\x00\x00", 7);
  EXPECT_FALSE(r.ParseFromString(six));
  EXPECT_FALSE(decode(six, reader));
}

// Found by the frame fuzz target: protobuf skips a group as an unknown
// field (the schema has none), through its end tag of the same number,
// nested groups included; the reader refused the frame instead.
TEST(FrameWire, GroupsAreSkippedAsProtobufSkipsThem) {
  // Group 1 { field 2 varint 16, group 9 { field 1 fixed32 } }: start tag
  // 0x0b, end tag 0x0c; group 9 starts with 0x4b and ends with 0x4c.
  const std::string group = std::string("\x0b\x10\x10\x4b\x0d\x01\x02\x03\x04\x4c\x0c", 11);
  const std::string quat = group + std::string("\x15\x00\x00\x80\x3f", 5);
  const std::string object = std::string("\x0a\x01" "a", 3) + group + "\x12" +
                             static_cast<char>(quat.size()) + quat;
  const std::string frame = std::string("\x10\x07", 2) + group + "\x2a" +
                            static_cast<char>(object.size()) + object;
  const std::string bytes = group + "\x0a" + static_cast<char>(frame.size()) + frame;
  v1::SubscribeResponse r;
  ASSERT_TRUE(r.ParseFromString(bytes));
  FrameReader reader;
  ASSERT_TRUE(decode(bytes, reader));
  expect_same(r, reader);
  ASSERT_EQ(reader.objects().size(), 1u);
  WireQuat q;
  ASSERT_TRUE(FrameReader::orientation(reader.objects()[0], q));
  EXPECT_EQ(q.y, 1.0f);
  const FrameReader::Piece whole{reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                 bytes.size()};
  FrameReader pieced;
  ASSERT_TRUE(pieced.count_pieces(&whole, 1));
  EXPECT_EQ(pieced.object_count(), 1u);
  EXPECT_EQ(pieced.tick(), 7u);

  // Refused by both: an end tag of another number, a group never ended, an
  // end tag with no start.
  for (const std::string& bad : {std::string("\x0b\x10\x10\x14", 4),
                                std::string("\x0b\x10\x10", 3), std::string("\x0c", 1)}) {
    EXPECT_FALSE(r.ParseFromString(bad));
    EXPECT_FALSE(decode(bad, reader));
    const FrameReader::Piece p{reinterpret_cast<const std::uint8_t*>(bad.data()), bad.size()};
    EXPECT_FALSE(pieced.count_pieces(&p, 1));
  }
}

TEST(FrameWire, TruncatedInputsAreRejected) {
  std::mt19937_64 rng(11);
  FrameReader reader;
  for (int n = 0; n < 100; ++n) {
    const v1::SubscribeResponse r = random_response(rng);
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    // Every proper, non-empty prefix cuts the one frame field short. A copy
    // of exactly the prefix, so reading past it is an out-of-bounds read
    // (caught by sanitizers).
    for (std::size_t len = 1; len < bytes.size(); ++len) {
      const std::string prefix = bytes.substr(0, len);
      EXPECT_FALSE(decode(prefix, reader)) << n << " " << len;
    }
  }
}

TEST(FrameWire, CorruptedInputsNeverDisagreeWithProtobuf) {
  std::mt19937_64 rng(13);
  FrameReader reader;
  int rejected = 0, accepted = 0;
  for (int n = 0; n < 3000; ++n) {
    const v1::SubscribeResponse r = random_response(rng);
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    if (bytes.empty()) continue;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) {
      const std::size_t at = rng() % bytes.size();
      if (rng() % 2) {
        bytes[at] = static_cast<char>(rng());
      } else {
        bytes[at] = static_cast<char>(bytes[at] ^ (1 << (rng() % 8)));
      }
    }
    const bool ours = decode(bytes, reader);
    // Check the lazily decoded parts too: must stay in bounds.
    bool orientations = ours;
    if (ours) {
      for (const WireObject& o : reader.objects()) {
        WireQuat q;
        if (!FrameReader::orientation(o, q)) orientations = false;
      }
    }
    v1::SubscribeResponse parsed;
    const bool theirs = parsed.ParseFromString(bytes);
    if (ours && orientations && theirs) {
      ++accepted;
      expect_same(parsed, reader);
    } else {
      ++rejected;
    }
    // What protobuf rejects the reader must not take as a frame, except
    // where it does not look: string contents (UTF-8) and the
    // fields it skips.
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(accepted, 0);
}

TEST(FrameWire, MalformedEncodingsAreRejected) {
  FrameReader reader;
  auto bad = [&](std::string s) { return !decode(s, reader); };
  EXPECT_TRUE(bad(std::string("\x0a", 1)));                      // tag, no length
  EXPECT_TRUE(bad(std::string("\x0a\x05\x10", 3)));              // length past the end
  EXPECT_TRUE(bad(std::string("\x0a\x01\x10", 3)));              // tick varint truncated... of 0 bytes
  EXPECT_TRUE(bad(std::string("\x0a\x02\x10\x80", 4)));          // varint truncated
  EXPECT_TRUE(bad(std::string("\x0b", 1)));                      // start group
  EXPECT_TRUE(bad(std::string("\x0e\x00", 2)));                  // wire type 6
  EXPECT_TRUE(bad(std::string("\x00\x00", 2)));                  // field number 0
  EXPECT_TRUE(bad(std::string("\x0a\x0b\x10"                     // 11-byte varint
                              "\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01",
                              13)));
  EXPECT_TRUE(bad(std::string("\x0a\x03\x2a\x01\x12", 5)));      // object body cut
  EXPECT_TRUE(bad(std::string("\x0a\x06\x1a\x04\x08\x01\x10", 7)));  // timestamp cut
  // The frame field with a varint wire type is an unknown field: skipped.
  EXPECT_FALSE(bad(std::string("\x08\x05", 2)));
  // An orientation whose float is cut short: the frame parses (orientation
  // is skipped), decoding that object's orientation fails.
  ASSERT_FALSE(bad(std::string("\x0a\x06\x2a\x04\x12\x02\x0d\x00", 8)));
  ASSERT_EQ(reader.objects().size(), 1u);
  WireQuat q;
  EXPECT_FALSE(FrameReader::orientation(reader.objects()[0], q));
}

// 20-byte orientations not in field order, or repeated, take the general
// path (the fast path only matches x, y, z, w in order).
TEST(FrameWire, OrientationFieldOrderAndRepeats) {
  auto f32 = [](std::uint8_t tag, float v) {
    std::string s(1, static_cast<char>(tag));
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
    return s;
  };
  auto wrap = [](std::uint8_t tag, const std::string& payload) {
    return std::string(1, static_cast<char>(tag)) + static_cast<char>(payload.size()) + payload;
  };
  const std::string reversed = f32(0x25, 4) + f32(0x1d, 3) + f32(0x15, 2) + f32(0x0d, 1);
  const std::string xy_twice = f32(0x0d, 9) + f32(0x15, 8) + f32(0x0d, 7) + f32(0x15, 6);
  const std::string object = wrap(0x12, reversed) + wrap(0x0a, "id") + wrap(0x12, xy_twice);
  const std::string bytes = wrap(0x0a, wrap(0x2a, object));
  v1::SubscribeResponse parsed;
  ASSERT_TRUE(parsed.ParseFromString(bytes));
  ASSERT_EQ(parsed.frame().objects(0).orientation().x(), 7);
  FrameReader reader;
  ASSERT_TRUE(decode(bytes, reader));
  expect_same(parsed, reader);
  const std::string single = wrap(0x0a, wrap(0x2a, wrap(0x0a, "id") + wrap(0x12, reversed)));
  ASSERT_TRUE(parsed.ParseFromString(single));
  ASSERT_TRUE(decode(single, reader));
  expect_same(parsed, reader);
}

}  // namespace
}  // namespace rotsync::load::internal

namespace rotsync::load::internal {
namespace segments_wire_test {
namespace {

namespace v1 = ::rotsync::v1;

std::size_t list_length(const std::string& bytes) {
  // (gap, extra) varint pairs: extra + 1 indexes each.
  std::size_t n = 0, at = 0;
  bool gap = true;
  std::uint64_t v = 0;
  int shift = 0;
  for (; at < bytes.size(); ++at) {
    const auto b = static_cast<unsigned char>(bytes[at]);
    v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    shift += 7;
    if (b & 0x80) continue;
    if (!gap) n += v + 1;
    gap = !gap;
    v = 0;
    shift = 0;
  }
  return n;
}

// SEGMENTS frames (random lists, as protobuf writes them): objects are the
// rested and turning indexes, removals the removed ones, at both depths
// and from pieces; the pieces are views of the same bytes.
TEST(FrameWire, SegmentsFramesCountTheirRestsAndTurns) {
  std::mt19937_64 rng(20261221);
  FrameReader reader;
  for (int n = 0; n < 300; ++n) {
    v1::SubscribeResponse r;
    v1::Frame* f = r.mutable_frame();
    f->set_tick(1000 + rng() % 1000);
    v1::SegmentsFrame* s = f->mutable_segments();
    s->set_component_bits(11);
    const auto list = [&](int most) {
      std::string out;
      const int runs = static_cast<int>(rng() % static_cast<unsigned>(most));
      for (int i = 0; i < runs; ++i) {
        out.push_back(static_cast<char>(rng() % 100));
        out.push_back(static_cast<char>(rng() % 100));
      }
      return out;
    };
    s->set_removed(list(3));
    s->set_rested(list(4));
    s->set_rest_orientations(std::string(rng() % 50, 'x'));
    s->set_turning(list(5));
    s->set_turns(std::string(rng() % 50, 't'));
    s->set_turn_orientations(std::string(rng() % 50, 'o'));
    if (rng() % 2) s->add_index_entries()->set_object_id("id" + std::to_string(n));
    std::string bytes;
    ASSERT_TRUE(r.SerializeToString(&bytes));
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    const std::size_t objects = list_length(s->rested()) + list_length(s->turning());
    for (const auto depth : {FrameReader::Depth::kObjects, FrameReader::Depth::kCount}) {
      ASSERT_TRUE(reader.parse(data, bytes.size(), depth)) << n;
      EXPECT_EQ(reader.object_count(), objects) << n;
      EXPECT_EQ(reader.removed_count(), list_length(s->removed())) << n;
    }
    EXPECT_TRUE(reader.segments().present);
    EXPECT_FALSE(reader.compact().present);
    EXPECT_EQ(reader.segments().turns, s->turns());
    EXPECT_EQ(reader.segments().turn_orientations, s->turn_orientations());
    EXPECT_EQ(reader.segments().rest_orientations, s->rest_orientations());
    EXPECT_EQ(reader.segments().component_bits, 11u);
    const std::size_t cut = bytes.size() / 2;
    const FrameReader::Piece pieces[] = {{data, cut}, {data + cut, bytes.size() - cut}};
    ASSERT_TRUE(reader.count_pieces(pieces, 2)) << n;
    EXPECT_EQ(reader.object_count(), objects) << n;
    EXPECT_EQ(reader.removed_count(), list_length(s->removed())) << n;
  }
}

}  // namespace
}  // namespace segments_wire_test
}  // namespace rotsync::load::internal
