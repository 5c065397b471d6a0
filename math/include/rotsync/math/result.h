// Result<T>: a value or the reason there is none.
//
// Functions whose input can come from outside the process (a client, a file,
// the command line) return Result instead of a NaN or a garbage quaternion.
// Every error of the math library is an invalid argument; the adapter maps it
// to INVALID_ARGUMENT. `field` names the offending input as the caller called
// it ("axis", "target.quaternion"), `message` says what is wrong with which
// value, ready to show to a person.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace rotsync::math {

struct Error {
  std::string field;
  std::string message;

  // "field: message", or just the message when there is no field.
  std::string to_string() const {
    return field.empty() ? message : field + ": " + message;
  }
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}   // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}  // NOLINT

  bool ok() const noexcept { return state_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  const T& value() const& {
    assert(ok());
    return std::get<0>(state_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(state_));
  }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const& {
    assert(!ok());
    return std::get<1>(state_);
  }

  // Re-labels the error's field, for callers that validate a nested input:
  // check_unit_quat(q, "quaternion").with_field("target.quaternion").
  Result with_field(std::string field) && {
    if (!ok()) std::get<1>(state_).field = std::move(field);
    return std::move(*this);
  }

 private:
  std::variant<T, Error> state_;
};

}  // namespace rotsync::math
