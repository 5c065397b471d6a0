// Target: an object's target orientation in any form the server understands,
// as a C++ value built with named constructors:
//
//   Target::quaternion(math::quat_xyzw(0, 0.7071, 0, 0.7071))
//   Target::euler("YXZ", {90, 0, 0}, math::AngleUnit::kDegrees)
//   Target::axis_angle({0, 1, 0}, math::kPi / 2, math::AngleUnit::kRadians)
//   Target::relative(Rotation::axis_angle({0, 1, 0}, 15, kDegrees),
//                    RelativeFrame::kLocal)
//   Target::look_at_direction({1, 0, 0})             // +Y up, +Z forward
//   Target::look_at_point({3, 0, 4}, {0, 1, 0}, math::Forward::kMinusZ)
//   Target::euler(...).snap()                        // set at once
//
// Conventions (rotsync/math/types.h): quaternions x y z w; frames right-handed,
// world = q * local; Euler sequences upper case intrinsic ("YXZ": body Y,
// then new X, then new Z), lower case extrinsic ("xyz"); angles in the unit
// passed with them. Look-at turns the object's forward axis (+Z, or -Z with
// Forward::kMinusZ) toward the direction and +Y toward `up`.
//
// Nothing is checked here: the server validates every target and rejects a
// bad one with INVALID_ARGUMENT naming the field (a zero axis, an unknown
// sequence, a quaternion far from unit length). That keeps one authority for
// what is valid; check with rotsync/math/validate.h first to fail earlier.
//
// A value type: copyable, comparable, no shared state.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "rotsync/math/look_at.h"
#include "rotsync/math/types.h"

namespace rotsync::client {

// The axes a relative rotation is about.
enum class RelativeFrame {
  kWorld,  // world axes: new target = rotation * current target
  kLocal,  // the object's own axes: new target = current target * rotation
};

// A rotation given as a quaternion, Euler angles or an axis and an angle:
// the absolute forms of Target, and the rotation of a relative one.
class Rotation {
 public:
  struct Euler {
    std::string sequence;
    math::Vec3 angles{0, 0, 0};  // first, second, third, in `unit`
    math::AngleUnit unit = math::AngleUnit::kRadians;
    friend bool operator==(const Euler&, const Euler&) = default;
  };
  struct AxisAngle {
    math::Vec3 axis{1, 0, 0};  // any non-zero length
    double angle = 0;          // right-handed about axis, in `unit`
    math::AngleUnit unit = math::AngleUnit::kRadians;
    friend bool operator==(const AxisAngle&, const AxisAngle&) = default;
  };
  using Form = std::variant<math::Quat, Euler, AxisAngle>;

  static Rotation quaternion(const math::Quat& q) { return Rotation(q); }
  static Rotation euler(std::string_view sequence, const math::Vec3& angles,
                        math::AngleUnit unit) {
    return Rotation(Euler{std::string(sequence), angles, unit});
  }
  static Rotation axis_angle(const math::Vec3& axis, double angle,
                             math::AngleUnit unit) {
    return Rotation(AxisAngle{axis, angle, unit});
  }

  const Form& form() const noexcept { return form_; }

  friend bool operator==(const Rotation&, const Rotation&) = default;

 private:
  explicit Rotation(Form f) : form_(std::move(f)) {}
  Form form_;
};

class Target {
 public:
  // A rotation relative to the object's current target, as the room finds it
  // when it applies this one (after the targets received before it).
  struct Relative {
    Rotation rotation;
    RelativeFrame frame = RelativeFrame::kWorld;
    friend bool operator==(const Relative&, const Relative&) = default;
  };
  // Look along `direction` (world; any non-zero length).
  struct LookAtDirection {
    math::Vec3 direction{0, 0, 1};
    math::Vec3 up{0, 1, 0};  // world; parallel to direction: shortest turn
    math::Forward forward = math::Forward::kPlusZ;
    friend bool operator==(const LookAtDirection&,
                           const LookAtDirection&) = default;
  };
  // Look at `point` (world) from the object's position, which the object
  // must have been created with.
  struct LookAtPoint {
    math::Vec3 point{0, 0, 0};
    math::Vec3 up{0, 1, 0};
    math::Forward forward = math::Forward::kPlusZ;
    friend bool operator==(const LookAtPoint&, const LookAtPoint&) = default;
  };
  using Form = std::variant<Rotation, Relative, LookAtDirection, LookAtPoint>;

  // The absolute forms.
  static Target quaternion(const math::Quat& q) {
    return Target(Rotation::quaternion(q));
  }
  static Target euler(std::string_view sequence, const math::Vec3& angles,
                      math::AngleUnit unit) {
    return Target(Rotation::euler(sequence, angles, unit));
  }
  static Target axis_angle(const math::Vec3& axis, double angle,
                           math::AngleUnit unit) {
    return Target(Rotation::axis_angle(axis, angle, unit));
  }
  static Target rotation(Rotation r) { return Target(std::move(r)); }

  // A rotation applied to the current target.
  static Target relative(Rotation r, RelativeFrame frame) {
    return Target(Relative{std::move(r), frame});
  }
  static Target relative(const math::Quat& q, RelativeFrame frame) {
    return relative(Rotation::quaternion(q), frame);
  }

  static Target look_at_direction(
      const math::Vec3& direction, const math::Vec3& up = math::Vec3(0, 1, 0),
      math::Forward forward = math::Forward::kPlusZ) {
    return Target(LookAtDirection{direction, up, forward});
  }
  static Target look_at_point(const math::Vec3& point,
                              const math::Vec3& up = math::Vec3(0, 1, 0),
                              math::Forward forward = math::Forward::kPlusZ) {
    return Target(LookAtPoint{point, up, forward});
  }

  // The same target, set at once instead of turned toward at the object's
  // maximum speed (or, with false, turned toward again).
  Target snap(bool on = true) const {
    Target t = *this;
    t.snap_ = on;
    return t;
  }
  bool snapped() const noexcept { return snap_; }

  const Form& form() const noexcept { return form_; }

  friend bool operator==(const Target&, const Target&) = default;

 private:
  explicit Target(Form f) : form_(std::move(f)) {}
  Form form_;
  bool snap_ = false;
};

// Targets of a batch or a push: (object id, target), applied in order (for
// one object the last wins).
using TargetList = std::vector<std::pair<std::string, Target>>;

}  // namespace rotsync::client
