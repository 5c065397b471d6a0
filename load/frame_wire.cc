#include "load/frame_wire.h"

#include "rotsync/v1/rotsync.pb.h"

#include <cstring>
#include <string>

namespace rotsync::load::internal {
namespace {

enum WireType : std::uint32_t {
  kVarint = 0,
  kFixed64 = 1,
  kLen = 2,
  kStartGroup = 3,
  kEndGroup = 4,
  kFixed32 = 5
};

// Field numbers, from the generated code (proto/rotsync/v1/rotsync.proto).
using Frame = v1::Frame;
using Compact = v1::CompactFrame;
using Segments = v1::SegmentsFrame;
using Entry = v1::CompactIndexEntry;
using Object = v1::ObjectState;
using Quaternion = v1::Quaternion;
using Timestamp = google::protobuf::Timestamp;
constexpr std::uint32_t kResponseFrame = v1::SubscribeResponse::kFrameFieldNumber;
static_assert(v1::SyncResponse::kFrameFieldNumber == kResponseFrame,
              "SubscribeResponse and SyncResponse are both `Frame frame = 1`");
static_assert(Quaternion::kXFieldNumber == 1 && Quaternion::kYFieldNumber == 2 &&
                  Quaternion::kZFieldNumber == 3 && Quaternion::kWFieldNumber == 4,
              "parse_quaternion and the orientation fast path read x, y, z, w as 1..4");
constexpr int number(int field) { return field; }
static_assert(number(Compact::kIndexEntriesFieldNumber) ==
                      number(Segments::kIndexEntriesFieldNumber) &&
                  number(Compact::kRemovedFieldNumber) == number(Segments::kRemovedFieldNumber) &&
                  number(Compact::kComponentBitsFieldNumber) ==
                      number(Segments::kComponentBitsFieldNumber) &&
                  number(Compact::kMaxErrorDegFieldNumber) ==
                      number(Segments::kMaxErrorDegFieldNumber),
              "parse_compact reads both messages' common fields alike");
// A fixed32 field's tag byte (fields below 16).
constexpr std::uint8_t fixed32_tag(int field) {
  return static_cast<std::uint8_t>((field << 3) | 5);
}

// Groups nest at most this deep, protobuf's default recursion limit (which
// also counts the messages around them: the readers accept a few levels
// more than protobuf, never fewer).
constexpr int kMaxGroupDepth = 100;

// Reads a varint at p (< end); advances p. False: truncated or over 10 bytes.
inline bool read_varint(const std::uint8_t*& p, const std::uint8_t* end, std::uint64_t& v) {
  if (p != end && *p < 0x80) {  // the common one-byte case (tags, short lengths)
    v = *p++;
    return true;
  }
  std::uint64_t result = 0;
  for (int shift = 0; shift < 70; shift += 7) {
    if (p == end) return false;
    const std::uint8_t b = *p++;
    result |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    if ((b & 0x80) == 0) {
      v = result;
      return true;
    }
  }
  return false;
}

// A field's tag; false at a malformed tag (field number 0 included). As
// protobuf reads it: at most five bytes, of which the low 32 bits count
// (the high bits of a fifth byte are dropped, not refused).
inline bool read_tag(const std::uint8_t*& p, const std::uint8_t* end, std::uint32_t& field,
                     std::uint32_t& type) {
  const std::uint8_t* const start = p;
  std::uint64_t tag = 0;
  if (!read_varint(p, end, tag) || p - start > 5) return false;
  const auto low = static_cast<std::uint32_t>(tag);
  field = low >> 3;
  type = low & 7;
  return field != 0;
}

// A length-delimited field's payload [out, out_end).
inline bool read_len(const std::uint8_t*& p, const std::uint8_t* end, const std::uint8_t*& out,
                     const std::uint8_t*& out_end) {
  std::uint64_t n = 0;
  if (!read_varint(p, end, n)) return false;
  if (n > static_cast<std::uint64_t>(end - p)) return false;
  out = p;
  out_end = p + n;
  p = out_end;
  return true;
}

// The number of indexes an index list holds (rotsync.v1.CompactFrame),
// added to n; false when malformed or beyond 2^32 indexes.
inline bool count_index_list(const std::uint8_t* p, const std::uint8_t* end, std::size_t& n) {
  std::uint64_t total = 0;
  while (p < end) {
    std::uint64_t gap = 0, extra = 0;
    if (!read_varint(p, end, gap) || !read_varint(p, end, extra)) return false;
    constexpr std::uint64_t kLimit = std::uint64_t{1} << 32;
    if (gap >= kLimit || extra >= kLimit) return false;
    total += extra + 1;
    if (total > kLimit) return false;
  }
  n += static_cast<std::size_t>(total);
  return true;
}

// Skips the value of field `field`, of wire type `type`. No message of the
// schema has groups, but protobuf skips one as an unknown field (its fields
// up to the end tag of the same number), and so does the reader.
inline bool skip(const std::uint8_t*& p, const std::uint8_t* end, std::uint32_t field,
                 std::uint32_t type, int depth = 0) {
  switch (type) {
    case kVarint: {
      std::uint64_t v = 0;
      return read_varint(p, end, v);
    }
    case kFixed64:
      if (end - p < 8) return false;
      p += 8;
      return true;
    case kLen: {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      return read_len(p, end, b, e);
    }
    case kFixed32:
      if (end - p < 4) return false;
      p += 4;
      return true;
    case kStartGroup:
      if (depth >= kMaxGroupDepth) return false;
      for (;;) {
        std::uint32_t f = 0, t = 0;
        if (p == end || !read_tag(p, end, f, t)) return false;
        if (t == kEndGroup) return f == field;
        if (!skip(p, end, f, t, depth + 1)) return false;
      }
    default:  // an end tag without its start; 6 and 7 are invalid
      return false;
  }
}

inline float read_float(const std::uint8_t* p) {
  std::uint32_t bits = static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                       static_cast<std::uint32_t>(p[2]) << 16 |
                       static_cast<std::uint32_t>(p[3]) << 24;
  float f = 0;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

bool parse_quaternion(const std::uint8_t* p, const std::uint8_t* end, WireQuat& q) {
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (type == kFixed32 && field >= 1 && field <= 4) {
      if (end - p < 4) return false;
      const float f = read_float(p);
      p += 4;
      switch (field) {
        case 1: q.x = f; break;
        case 2: q.y = f; break;
        case 3: q.z = f; break;
        default: q.w = f; break;
      }
    } else if (!skip(p, end, field, type)) {
      return false;
    }
  }
  return true;
}

// Reads across pieces, never past an absolute limit (the end of the message
// being read), the way the contiguous reader never reads past `end`.
class PieceCursor {
 public:
  PieceCursor(const FrameReader::Piece* pieces, std::size_t n) : piece_(pieces), left_(n) {
    for (std::size_t i = 0; i < n; ++i) total_ += pieces[i].size;
    limit_ = total_;
    enter();
  }
  std::uint64_t pos() const { return pos_; }
  std::uint64_t total() const { return total_; }
  std::uint64_t limit() const { return limit_; }
  void set_limit(std::uint64_t limit) { limit_ = limit; }

  bool byte(std::uint8_t& b) {
    if (pos_ >= limit_) return false;
    while (p_ == end_) next_piece();
    b = *p_++;
    ++pos_;
    return true;
  }
  bool varint(std::uint64_t& v) {
    std::uint64_t result = 0;
    for (int shift = 0; shift < 70; shift += 7) {
      std::uint8_t b = 0;
      if (!byte(b)) return false;
      result |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if ((b & 0x80) == 0) {
        v = result;
        return true;
      }
    }
    return false;
  }
  bool tag(std::uint32_t& field, std::uint32_t& type) {  // as read_tag
    const std::uint64_t start = pos_;
    std::uint64_t t = 0;
    if (!varint(t) || pos_ - start > 5) return false;
    const auto low = static_cast<std::uint32_t>(t);
    field = low >> 3;
    type = low & 7;
    return field != 0;
  }
  // A length-delimited field's length, checked against the limit.
  bool len(std::uint64_t& n) { return varint(n) && n <= limit_ - pos_; }
  bool skip(std::uint64_t n) {
    if (n > limit_ - pos_) return false;
    pos_ += n;
    while (n > static_cast<std::uint64_t>(end_ - p_)) {
      n -= static_cast<std::uint64_t>(end_ - p_);
      next_piece();
    }
    p_ += n;
    return true;
  }
  bool copy(std::uint64_t n, std::string& out) {
    out.clear();
    for (std::uint64_t i = 0; i < n; ++i) {
      std::uint8_t b = 0;
      if (!byte(b)) return false;
      out.push_back(static_cast<char>(b));
    }
    return true;
  }
  // As the contiguous skip(), groups included.
  bool skip_value(std::uint32_t field, std::uint32_t type, int depth = 0) {
    std::uint64_t v = 0;
    switch (type) {
      case kVarint:
        return varint(v);
      case kFixed64:
        return skip(8);
      case kLen:
        return len(v) && skip(v);
      case kFixed32:
        return skip(4);
      case kStartGroup:
        if (depth >= kMaxGroupDepth) return false;
        for (;;) {
          std::uint32_t f = 0, t = 0;
          if (pos_ == limit_ || !tag(f, t)) return false;
          if (t == kEndGroup) return f == field;
          if (!skip_value(f, t, depth + 1)) return false;
        }
      default:
        return false;
    }
  }

 private:
  void enter() {
    if (left_ > 0) {
      p_ = piece_->data;
      end_ = piece_->data + piece_->size;
    }
  }
  // Only called while bytes remain (pos_ < total_), so a next piece exists.
  void next_piece() {
    ++piece_;
    --left_;
    enter();
  }

  const FrameReader::Piece* piece_;
  std::size_t left_;
  const std::uint8_t* p_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  std::uint64_t pos_ = 0;
  std::uint64_t total_ = 0;
  std::uint64_t limit_ = 0;
};

}  // namespace

void FrameReader::reset(Depth depth) {
  depth_ = depth;
  compact_.clear();
  segments_.clear();
  object_count_ = 0;
  tick_ = 0;
  seconds_ = 0;
  nanos_ = 0;
  kind_ = 0;
  removed_ = 0;
  objects_.clear();
}

bool FrameReader::count_pieces(const Piece* pieces, std::size_t n) {
  reset(Depth::kCount);
  PieceCursor c(pieces, n);
  std::string scratch;
  while (c.pos() < c.total()) {
    std::uint32_t field = 0, type = 0;
    if (!c.tag(field, type)) return false;
    if (field != kResponseFrame || type != kLen) {
      if (!c.skip_value(field, type)) return false;
      continue;
    }
    std::uint64_t frame_len = 0;
    if (!c.len(frame_len)) return false;
    const std::uint64_t frame_end = c.pos() + frame_len;
    c.set_limit(frame_end);
    while (c.pos() < frame_end) {
      if (!c.tag(field, type)) return false;
      std::uint64_t v = 0;
      if (field == Frame::kTickFieldNumber && type == kVarint) {
        if (!c.varint(tick_)) return false;
      } else if (field == Frame::kKindFieldNumber && type == kVarint) {
        if (!c.varint(v)) return false;
        kind_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
      } else if ((field == Frame::kServerTimeFieldNumber || field == Frame::kObjectsFieldNumber ||
                  field == Frame::kRemovedObjectIdsFieldNumber) &&
                 type == kLen) {
        if (!c.len(v)) return false;
        if (field == Frame::kServerTimeFieldNumber) {
          if (!c.copy(v, scratch)) return false;
          const auto* b = reinterpret_cast<const std::uint8_t*>(scratch.data());
          if (!parse_timestamp(b, b + scratch.size())) return false;
        } else {
          ++(field == Frame::kObjectsFieldNumber ? object_count_ : removed_);
          if (!c.skip(v)) return false;
        }
      } else if ((field == Frame::kCompactFieldNumber || field == Frame::kSegmentsFieldNumber) &&
                 type == kLen) {
        // COMPACT and SEGMENTS: the lengths of their index lists. The
        // message is small (a few bytes an object), so it is read whole.
        if (!c.len(v) || !c.copy(v, scratch)) return false;
        const auto* b = reinterpret_cast<const std::uint8_t*>(scratch.data());
        if (!parse_compact(b, b + scratch.size(), field == Frame::kSegmentsFieldNumber)) {
          return false;
        }
      } else if (!c.skip_value(field, type)) {
        return false;
      }
    }
    c.set_limit(c.total());
  }
  object_count_ += indexed_object_count();
  removed_ += compact_.removed_count + segments_.removed_count;
  return true;
}

bool FrameReader::parse(const std::uint8_t* data, std::size_t size, Depth depth) {
  reset(depth);
  const std::uint8_t* p = data;
  const std::uint8_t* const end = data + size;
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == kResponseFrame && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e) || !parse_frame(b, e)) return false;
    } else if (!skip(p, end, field, type)) {
      return false;
    }
  }
  object_count_ += indexed_object_count();
  removed_ += compact_.removed_count + segments_.removed_count;
  return true;
}

bool FrameReader::parse_frame(const std::uint8_t* p, const std::uint8_t* end) {
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == Frame::kTickFieldNumber && type == kVarint) {
      if (!read_varint(p, end, tick_)) return false;
    } else if (field == Frame::kKindFieldNumber && type == kVarint) {
      std::uint64_t v = 0;
      if (!read_varint(p, end, v)) return false;
      kind_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
    } else if ((field == Frame::kServerTimeFieldNumber || field == Frame::kObjectsFieldNumber ||
                field == Frame::kRemovedObjectIdsFieldNumber) &&
               type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      if (field == Frame::kServerTimeFieldNumber) {
        if (!parse_timestamp(b, e)) return false;
      } else if (field == Frame::kObjectsFieldNumber) {
        ++object_count_;
        if (depth_ == Depth::kObjects && !parse_object(b, e)) return false;
      } else {
        ++removed_;
      }
    } else if ((field == Frame::kCompactFieldNumber || field == Frame::kSegmentsFieldNumber) &&
               type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e) ||
          !parse_compact(b, e, field == Frame::kSegmentsFieldNumber)) {
        return false;
      }
    } else if (!skip(p, end, field, type)) {  // room_id and unknown fields
      return false;
    }
  }
  return true;
}

bool FrameReader::parse_compact(const std::uint8_t* p, const std::uint8_t* end, bool segments) {
  WireCompact& c = segments ? segments_ : compact_;
  c.present = true;
  c.segments = segments;
  const auto view = [](const std::uint8_t* b, const std::uint8_t* e) {
    return std::string_view(reinterpret_cast<const char*>(b), static_cast<std::size_t>(e - b));
  };
  // A bytes field: the last occurrence wins, as in protobuf's merge.
  const auto list = [&](const std::uint8_t* b, const std::uint8_t* e, std::string_view& bytes,
                        std::size_t& count) {
    std::size_t n = 0;
    if (!count_index_list(b, e, n)) return false;
    bytes = view(b, e);
    count = n;
    return true;
  };
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == Compact::kComponentBitsFieldNumber && type == kVarint) {
      std::uint64_t v = 0;
      if (!read_varint(p, end, v)) return false;
      c.component_bits = static_cast<std::uint32_t>(v);
    } else if (field == Compact::kMaxErrorDegFieldNumber && type == kFixed64) {
      if (end - p < 8) return false;
      std::uint64_t bits = 0;
      for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(p[i]) << (8 * i);
      p += 8;
      std::memcpy(&c.max_error_deg, &bits, sizeof bits);
    } else if (field == Compact::kIndexEntriesFieldNumber && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      if (depth_ != Depth::kObjects) continue;
      std::uint64_t index = 0;
      std::string_view id;
      while (b < e) {
        std::uint32_t f = 0, t = 0;
        if (!read_tag(b, e, f, t)) return false;
        if (f == Entry::kIndexFieldNumber && t == kVarint) {
          if (!read_varint(b, e, index)) return false;
        } else if (f == Entry::kObjectIdFieldNumber && t == kLen) {
          const std::uint8_t* ib = nullptr;
          const std::uint8_t* ie = nullptr;
          if (!read_len(b, e, ib, ie)) return false;
          id = view(ib, ie);
        } else if (!skip(b, e, f, t)) {
          return false;
        }
      }
      c.entries.emplace_back(static_cast<std::uint32_t>(index), id);
    } else if (segments && field >= Segments::kRemovedFieldNumber &&
               field <= Segments::kTurnOrientationsFieldNumber && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      bool ok = true;
      switch (field) {
        case Segments::kRemovedFieldNumber:
          ok = list(b, e, c.removed, c.removed_count);
          break;
        case Segments::kRestedFieldNumber:
          ok = list(b, e, c.rested, c.rested_count);
          break;
        case Segments::kTurningFieldNumber:
          ok = list(b, e, c.turning, c.turning_count);
          break;
        case Segments::kRestOrientationsFieldNumber:
          c.rest_orientations = view(b, e);
          break;
        case Segments::kTurnsFieldNumber:
          c.turns = view(b, e);
          break;
        default:
          c.turn_orientations = view(b, e);
          break;
      }
      if (!ok) return false;
    } else if (!segments && field >= Compact::kRemovedFieldNumber &&
               field <= Compact::kOrientationsFieldNumber && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      if (field == Compact::kRemovedFieldNumber) {
        if (!list(b, e, c.removed, c.removed_count)) return false;
      } else if (field == Compact::kChangedFieldNumber) {
        if (!list(b, e, c.changed, c.changed_count)) return false;
      } else {
        c.orientations = view(b, e);
      }
    } else if (!skip(p, end, field, type)) {  // unknown fields
      return false;
    }
  }
  return true;
}

bool FrameReader::parse_timestamp(const std::uint8_t* p, const std::uint8_t* end) {
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if ((field == Timestamp::kSecondsFieldNumber || field == Timestamp::kNanosFieldNumber) &&
        type == kVarint) {
      std::uint64_t v = 0;
      if (!read_varint(p, end, v)) return false;
      if (field == Timestamp::kSecondsFieldNumber) {
        seconds_ = static_cast<std::int64_t>(v);
      } else {
        nanos_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
      }
    } else if (!skip(p, end, field, type)) {
      return false;
    }
  }
  return true;
}

bool FrameReader::parse_object(const std::uint8_t* p, const std::uint8_t* end) {
  WireObject o;
  o.body = p;
  o.size = static_cast<std::size_t>(end - p);
  int orientations = 0;
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == Object::kObjectIdFieldNumber && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      o.id = std::string_view(reinterpret_cast<const char*>(b), static_cast<std::size_t>(e - b));
    } else if (field == Object::kOrientationFieldNumber && type == kLen) {  // skipped, remembered
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      ++orientations;
      o.orientation = e - b == 20 ? b : nullptr;
    } else if (!skip(p, end, field, type)) {  // euler and unknown fields
      return false;
    }
  }
  if (orientations != 1) o.orientation = nullptr;  // merge: the general path
  objects_.push_back(o);
  return true;
}

bool FrameReader::orientation(const WireObject& object, WireQuat& out) {
  // Fast path: one orientation field with all four floats in field order
  // (what rotsyncd writes), found by parse_object.
  if (object.orientation != nullptr) {
    const std::uint8_t* q = object.orientation;
    if (q[0] == fixed32_tag(1) && q[5] == fixed32_tag(2) && q[10] == fixed32_tag(3) &&
        q[15] == fixed32_tag(4)) {
      out.x = read_float(q + 1);
      out.y = read_float(q + 6);
      out.z = read_float(q + 11);
      out.w = read_float(q + 16);
      return true;
    }
  }
  out = WireQuat{};
  const std::uint8_t* p = object.body;
  const std::uint8_t* const end = object.body + object.size;
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == Object::kOrientationFieldNumber && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e) || !parse_quaternion(b, e, out)) return false;
    } else if (!skip(p, end, field, type)) {
      return false;
    }
  }
  return true;
}

}  // namespace rotsync::load::internal
