// FieldPath: the name of a request field as error messages show it,
// "targets[3].target.euler.sequence".
//
// A path is a chain of views on the stack, built for every field checked
// but turned into a string only when a check fails, so that validating
// 100,000 batch entries formats nothing. A child refers to its parent: it
// must not outlive it (pass children as temporaries, or keep them in the
// same scope as their parents).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <absl/status/status.h>

namespace rotsync::codec {

class FieldPath {
 public:
  // A root: a field name ("target"), a prefix given by the caller
  // ("targets[3].target"), or empty for the request itself.
  FieldPath(std::string_view root = {}) noexcept : name_(root) {}  // NOLINT
  FieldPath(const char* root) noexcept : name_(root) {}            // NOLINT

  // The field `name` of this message: "target" -> "target.euler".
  FieldPath child(std::string_view name) const noexcept {
    return FieldPath(this, name, kNoIndex);
  }
  // Entry `i` of this repeated field: "targets" -> "targets[3]".
  FieldPath index(std::size_t i) const noexcept {
    return FieldPath(this, {}, i);
  }

  std::string str() const;
  bool empty() const noexcept;

 private:
  static constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);
  FieldPath(const FieldPath* parent, std::string_view name,
            std::size_t index) noexcept
      : parent_(parent), name_(name), index_(index) {}
  void append_to(std::string& out) const;

  const FieldPath* parent_ = nullptr;
  std::string_view name_;
  std::size_t index_ = kNoIndex;
};

// "field: message" (or just the message for an empty path), with `code`.
absl::Status field_error(absl::StatusCode code, const FieldPath& field,
                         std::string_view message);

// INVALID_ARGUMENT naming the field: every bad value a client sends.
inline absl::Status invalid_argument(const FieldPath& field,
                                     std::string_view message) {
  return field_error(absl::StatusCode::kInvalidArgument, field, message);
}

// The same code, the message prefixed with the field ("targets[3]: ...").
absl::Status with_field(const absl::Status& status, const FieldPath& field);

}  // namespace rotsync::codec
