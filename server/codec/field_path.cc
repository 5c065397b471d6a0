#include "server/codec/field_path.h"

#include <string>

namespace rotsync::codec {

void FieldPath::append_to(std::string& out) const {
  if (parent_ != nullptr) parent_->append_to(out);
  if (index_ != kNoIndex) {
    out += '[';
    out += std::to_string(index_);
    out += ']';
  } else if (!name_.empty()) {
    if (!out.empty()) out += '.';
    out += name_;
  }
}

std::string FieldPath::str() const {
  std::string out;
  append_to(out);
  return out;
}

bool FieldPath::empty() const noexcept {
  for (const FieldPath* p = this; p != nullptr; p = p->parent_) {
    if (p->index_ != kNoIndex || !p->name_.empty()) return false;
  }
  return true;
}

absl::Status field_error(absl::StatusCode code, const FieldPath& field,
                         std::string_view message) {
  std::string text = field.str();
  if (!text.empty()) text += ": ";
  text += message;
  return absl::Status(code, text);
}

absl::Status with_field(const absl::Status& status, const FieldPath& field) {
  if (status.ok()) return status;
  const absl::string_view m = status.message();
  return field_error(status.code(), field, std::string_view(m.data(), m.size()));
}

}  // namespace rotsync::codec
