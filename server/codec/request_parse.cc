#include "server/codec/request_parse.h"

#include <cstdint>
#include <optional>
#include <string>

#include <absl/container/flat_hash_map.h>

#include "server/codec/field_path.h"
#include "server/codec/ids.h"

namespace rotsync::codec {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

// The reader is written out here rather than borrowed from protobuf's
// CodedInputStream so that every way the bytes can be wrong maps to one
// sentence, with the offset it happened at.
class Walker {
 public:
  explicit Walker(std::string_view all) : all_(all) {}

  // Walks the message of `type` in all_[begin, end); a fault sets fault_.
  void message(const Descriptor* type, std::size_t begin, std::size_t end,
               const FieldPath& path, int depth) {
    if (depth > kMaxMessageDepth) {
      fail(path, "messages are nested more than " + std::to_string(kMaxMessageDepth) +
                     " deep");
      return;
    }
    absl::flat_hash_map<int, std::size_t> seen;  // entries of each repeated field so far
    std::size_t pos = begin;
    while (pos < end && !fault_) {
      const std::size_t tag_at = pos;
      const std::optional<std::uint64_t> tag = varint(pos, end);
      if (!tag) {
        fail(path, "a field tag is cut off at byte " + std::to_string(tag_at));
        return;
      }
      // Protobuf reads a tag as a varint of at most five bytes and keeps
      // its low 32 bits: the high bits of a fifth byte are dropped, not
      // refused.
      if (pos - tag_at > 5) {
        fail(path, "the field tag at byte " + std::to_string(tag_at) + " is longer than five bytes");
        return;
      }
      const std::uint64_t tag32 = *tag & 0xFFFFFFFFu;
      const std::uint64_t number = tag32 >> 3;
      const int wire = static_cast<int>(tag32 & 7);
      if (number == 0 || number > 0x1FFFFFFF) {
        fail(path, "byte " + std::to_string(tag_at) + " starts a field with number " +
                       std::to_string(number) + " (field numbers are 1 to 536870911)");
        return;
      }
      const int n = static_cast<int>(number);
      const FieldDescriptor* field = type ? type->FindFieldByNumber(n) : nullptr;
      const std::string name = field ? field->name() : std::string();
      const std::string label = "field " + std::to_string(n) + (field ? " (" + name + ")" : "");
      switch (wire) {
        case 0:
          if (!varint(pos, end)) {
            fail(path, label + ": its varint is cut off at byte " + std::to_string(pos));
            return;
          }
          break;
        case 1:
        case 5: {
          const std::size_t size = wire == 1 ? 8 : 4;
          if (end - pos < size) {
            fail(path, label + ": needs " + std::to_string(size) + " bytes at byte " +
                           std::to_string(pos) + " but " + std::to_string(end - pos) +
                           " remain");
            return;
          }
          pos += size;
          break;
        }
        case 2: {
          const std::size_t length_at = pos;
          const std::optional<std::uint64_t> length = varint(pos, end);
          if (!length) {
            fail(path, label + ": its length is cut off at byte " + std::to_string(length_at));
            return;
          }
          // A length is a 32-bit varint of at most five bytes, below 2^31.
          if (pos - length_at > 5 || *length > 0x7FFFFFFFu) {
            fail(path, label + ": its length at byte " + std::to_string(length_at) +
                           " is not a 31-bit number");
            return;
          }
          if (*length > end - pos) {
            fail(path, label + " declares " + std::to_string(*length) + " bytes at byte " +
                           std::to_string(length_at) + " but " + std::to_string(end - pos) +
                           " remain");
            return;
          }
          const std::size_t body = pos;
          pos += static_cast<std::size_t>(*length);
          if (field) length_delimited(*field, body, pos, path, seen, depth);
          break;
        }
        case 3:
          // A group: protobuf skips one it does not know, to its end tag.
          if (!group(n, pos, end, path, depth + 1)) return;
          break;
        case 4:
          fail(path, "byte " + std::to_string(tag_at) + " ends group " + std::to_string(n) +
                         ", which was never started");
          return;
        default:
          fail(path, "byte " + std::to_string(tag_at) + " has wire type " +
                         std::to_string(wire) + ", which does not exist (0 to 5)");
          return;
      }
    }
  }

  const std::optional<std::string>& fault() const { return fault_; }

 private:
  std::optional<std::uint64_t> varint(std::size_t& pos, std::size_t end) const {
    std::uint64_t value = 0;
    for (int shift = 0; shift < 70 && pos < end; shift += 7) {
      const auto b = static_cast<unsigned char>(all_[pos++]);
      if (shift < 64) value |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if ((b & 0x80) == 0) return value;
    }
    return std::nullopt;  // cut off, or longer than ten bytes
  }

  void length_delimited(const FieldDescriptor& field, std::size_t begin, std::size_t end,
                        const FieldPath& path,
                        absl::flat_hash_map<int, std::size_t>& seen, int depth) {
    const bool repeated = field.is_repeated();
    const std::size_t index = repeated ? seen[field.number()]++ : 0;
    const FieldPath named = path.child(field.name());
    const FieldPath entry = repeated ? named.index(index) : named;
    // Protobuf 3.21 refuses proto3 string fields that are not UTF-8
    // (proto2 ones it only logs).
    if (field.type() == FieldDescriptor::TYPE_STRING &&
        field.file()->syntax() == google::protobuf::FileDescriptor::SYNTAX_PROTO3) {
      const absl::Status s = check_utf8(all_.substr(begin, end - begin), entry);
      if (!s.ok()) fault_ = std::string(s.message());
      return;
    }
    if (field.type() == FieldDescriptor::TYPE_MESSAGE) {
      message(field.message_type(), begin, end, entry, depth + 1);
    }
    // Bytes, packed scalars: any content parses (protobuf keeps what does
    // not fit as unknown fields).
  }

  // Skips a group of field number `n` from pos (after its start tag) to
  // after its end tag.
  bool group(int n, std::size_t& pos, std::size_t end, const FieldPath& path, int depth) {
    if (depth > kMaxMessageDepth) {
      fail(path, "groups are nested more than " + std::to_string(kMaxMessageDepth) + " deep");
      return false;
    }
    while (pos < end) {
      const std::size_t tag_at = pos;
      const std::optional<std::uint64_t> tag = varint(pos, end);
      if (!tag) break;
      // As in message(): at most five bytes, the low 32 bits kept.
      if (pos - tag_at > 5) {
        fail(path, "group " + std::to_string(n) + " is malformed at byte " +
                       std::to_string(tag_at));
        return false;
      }
      const int wire = static_cast<int>(*tag & 7);
      const std::uint64_t number = (*tag & 0xFFFFFFFFu) >> 3;
      if (number == 0) {
        fail(path, "byte " + std::to_string(tag_at) + " starts a field with number 0");
        return false;
      }
      if (wire == 4) {
        if (number == static_cast<std::uint64_t>(n)) return true;
        fail(path, "byte " + std::to_string(tag_at) + " ends group " + std::to_string(number) +
                       " inside group " + std::to_string(n));
        return false;
      }
      bool ok = true;
      switch (wire) {
        case 0: ok = varint(pos, end).has_value(); break;
        case 1: ok = end - pos >= 8; pos += ok ? 8 : 0; break;
        case 5: ok = end - pos >= 4; pos += ok ? 4 : 0; break;
        case 2: {
          const std::size_t length_at = pos;
          const std::optional<std::uint64_t> length = varint(pos, end);
          // As in message(): at most five bytes, below 2^31.
          ok = length && pos - length_at <= 5 && *length <= 0x7FFFFFFFu &&
               *length <= end - pos;
          if (ok) pos += static_cast<std::size_t>(*length);
          break;
        }
        case 3:
          if (!group(static_cast<int>(number), pos, end, path, depth + 1)) {
            return false;
          }
          break;
        default: ok = false;
      }
      if (!ok) {
        fail(path, "group " + std::to_string(n) + " is malformed at byte " +
                       std::to_string(tag_at));
        return false;
      }
    }
    fail(path, "group " + std::to_string(n) + " has no end");
    return false;
  }

  void fail(const FieldPath& path, const std::string& what) {
    if (fault_) return;
    fault_ = path.empty() ? what : path.str() + ": " + what;
  }

  std::string_view all_;
  std::optional<std::string> fault_;
};

}  // namespace

std::string explain_parse_failure(const Descriptor& type, std::string_view bytes) {
  Walker walker(bytes);
  walker.message(&type, 0, bytes.size(), FieldPath(), 0);
  if (walker.fault()) return *walker.fault();
  return "protobuf refused it, and no malformed field was found";
}

absl::Status not_a_valid(const Descriptor& type, std::string_view bytes) {
  return absl::InvalidArgumentError("the request is not a valid " + type.full_name() + ": " +
                                    explain_parse_failure(type, bytes));
}

absl::Status parse_request(std::string_view bytes, google::protobuf::Message* out) {
  if (bytes.size() > static_cast<std::size_t>(INT32_MAX)) {
    return absl::InvalidArgumentError("the request is not a valid " +
                                      out->GetDescriptor()->full_name() + ": it is over 2 GiB");
  }
  if (out->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return absl::OkStatus();
  }
  return not_a_valid(*out->GetDescriptor(), bytes);
}

}  // namespace rotsync::codec
