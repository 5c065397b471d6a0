#include "load/frame_wire.h"

#include <cstring>

namespace rotsync::load::internal {
namespace {

enum WireType : std::uint32_t { kVarint = 0, kFixed64 = 1, kLen = 2, kFixed32 = 5 };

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

// A field's tag; false at a malformed tag (field number 0 included).
inline bool read_tag(const std::uint8_t*& p, const std::uint8_t* end, std::uint32_t& field,
                     std::uint32_t& type) {
  std::uint64_t tag = 0;
  if (!read_varint(p, end, tag) || tag > 0xffffffffu) return false;
  field = static_cast<std::uint32_t>(tag >> 3);
  type = static_cast<std::uint32_t>(tag & 7);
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

// Skips a field's value of wire type `type`.
inline bool skip(const std::uint8_t*& p, const std::uint8_t* end, std::uint32_t type) {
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
    default:  // groups (3, 4) are not in this schema; 6, 7 are invalid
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
    } else if (!skip(p, end, type)) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool FrameReader::parse(const std::uint8_t* data, std::size_t size, Depth depth) {
  depth_ = depth;
  object_count_ = 0;
  tick_ = 0;
  seconds_ = 0;
  nanos_ = 0;
  kind_ = 0;
  removed_ = 0;
  objects_.clear();
  const std::uint8_t* p = data;
  const std::uint8_t* const end = data + size;
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == 1 && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e) || !parse_frame(b, e)) return false;
    } else if (!skip(p, end, type)) {
      return false;
    }
  }
  return true;
}

bool FrameReader::parse_frame(const std::uint8_t* p, const std::uint8_t* end) {
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if (field == 2 && type == kVarint) {
      if (!read_varint(p, end, tick_)) return false;
    } else if (field == 4 && type == kVarint) {
      std::uint64_t v = 0;
      if (!read_varint(p, end, v)) return false;
      kind_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
    } else if ((field == 3 || field == 5 || field == 6) && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      if (field == 3) {
        if (!parse_timestamp(b, e)) return false;
      } else if (field == 5) {
        ++object_count_;
        if (depth_ == Depth::kObjects && !parse_object(b, e)) return false;
      } else {
        ++removed_;
      }
    } else if (!skip(p, end, type)) {  // room_id (1) and unknown fields
      return false;
    }
  }
  return true;
}

bool FrameReader::parse_timestamp(const std::uint8_t* p, const std::uint8_t* end) {
  while (p < end) {
    std::uint32_t field = 0, type = 0;
    if (!read_tag(p, end, field, type)) return false;
    if ((field == 1 || field == 2) && type == kVarint) {
      std::uint64_t v = 0;
      if (!read_varint(p, end, v)) return false;
      if (field == 1) {
        seconds_ = static_cast<std::int64_t>(v);
      } else {
        nanos_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
      }
    } else if (!skip(p, end, type)) {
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
    if (field == 1 && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      o.id = std::string_view(reinterpret_cast<const char*>(b), static_cast<std::size_t>(e - b));
    } else if (field == 2 && type == kLen) {  // orientation: skipped, remembered
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e)) return false;
      ++orientations;
      o.orientation = e - b == 20 ? b : nullptr;
    } else if (!skip(p, end, type)) {  // euler (3) and unknown fields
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
    if (q[0] == 0x0d && q[5] == 0x15 && q[10] == 0x1d && q[15] == 0x25) {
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
    if (field == 2 && type == kLen) {
      const std::uint8_t* b = nullptr;
      const std::uint8_t* e = nullptr;
      if (!read_len(p, end, b, e) || !parse_quaternion(b, e, out)) return false;
    } else if (!skip(p, end, type)) {
      return false;
    }
  }
  return true;
}

}  // namespace rotsync::load::internal
