#include "server/codec/target_codec.h"

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "rotsync/math/euler.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/quaternion.h"
#include "test_util.h"

namespace rotsync::codec {
namespace {

using testing::message;
using testing::kInf;
using testing::kNaN;
using testing::quat_near;

const double kH = std::sqrt(0.5);  // sin 45 = cos 45
const float kHf = static_cast<float>(kH);

void set(v1::Vector3* v, double x, double y, double z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

void set(v1::Quaternion* q, float x, float y, float z, float w) {
  q->set_x(x);
  q->set_y(y);
  q->set_z(z);
  q->set_w(w);
}

void set(v1::EulerAngles* e, const std::string& sequence, double a, double b,
         double c, v1::AngleUnit unit) {
  e->set_sequence(sequence);
  e->set_first(a);
  e->set_second(b);
  e->set_third(c);
  e->set_unit(unit);
}

void set(v1::AxisAngle* aa, double x, double y, double z, double angle,
         v1::AngleUnit unit) {
  set(aa->mutable_axis(), x, y, z);
  aa->set_angle(angle);
  aa->set_unit(unit);
}

v1::Target euler_target(const std::string& sequence, double a, double b, double c,
                        v1::AngleUnit unit = v1::ANGLE_UNIT_DEGREES) {
  v1::Target t;
  set(t.mutable_euler(), sequence, a, b, c, unit);
  return t;
}

v1::Target axis_angle_target(double x, double y, double z, double angle,
                             v1::AngleUnit unit = v1::ANGLE_UNIT_DEGREES) {
  v1::Target t;
  set(t.mutable_axis_angle(), x, y, z, angle, unit);
  return t;
}

// The absolute target a ready ParsedTarget carries (fails the test if it is
// anything else).
math::Quat absolute_of(const ParsedTarget& p) {
  const auto* kind = std::get_if<core::CommandKind>(&p.kind);
  if (kind == nullptr) {
    ADD_FAILURE() << "target still needs a position";
    return {};
  }
  const auto* a = std::get_if<core::AbsoluteTarget>(kind);
  if (a == nullptr) {
    ADD_FAILURE() << "not an AbsoluteTarget (index " << kind->index() << ")";
    return {};
  }
  return a->orientation;
}

math::Quat snap_of(const ParsedTarget& p) {
  const auto* kind = std::get_if<core::CommandKind>(&p.kind);
  if (kind == nullptr || !std::holds_alternative<core::Snap>(*kind)) {
    ADD_FAILURE() << "not a Snap";
    return {};
  }
  return std::get<core::Snap>(*kind).orientation;
}

// parse_target of an absolute form: checks the kind and that `resolved`
// reports the same quaternion, and returns it.
math::Quat parse_absolute(const v1::Target& t) {
  auto p = parse_target(t, "target");
  if (!p.ok()) {
    ADD_FAILURE() << p.status();
    return {};
  }
  const math::Quat q = absolute_of(*p);
  EXPECT_TRUE(p->resolved.has_value());
  if (p->resolved) {
    EXPECT_EQ(*p->resolved, q);
  }
  EXPECT_GE(q.w, 0.0);
  return q;
}

// --- The oneof -------------------------------------------------------------

TEST(ParseTarget, UnsetFormIsAnError) {
  v1::Target t;
  t.set_snap(true);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target: must set one of quaternion, euler, axis_angle, "
                 "relative, look_at_direction, look_at_point");
  EXPECT_INVALID(parse_target(t, FieldPath("targets").index(3).child("target")),
                 "targets[3].target: must set one of quaternion, euler, "
                 "axis_angle, relative, look_at_direction, look_at_point");
}

// --- Quaternion ------------------------------------------------------------

TEST(ParseTarget, QuaternionIsNormalisedAndCanonical) {
  v1::Target t;
  set(t.mutable_quaternion(), 0, -0.7f, 0, -0.7f);  // -(0, 0.7, 0, 0.7)
  EXPECT_TRUE(quat_near(parse_absolute(t), math::quat_xyzw(0, kH, 0, kH), 1e-7));
}

TEST(ParseTarget, QuaternionErrorsNameTheField) {
  v1::Target t;
  set(t.mutable_quaternion(), 1, 2, 3, 4);
  EXPECT_INVALID(parse_target(t, FieldPath("targets").index(0).child("target")),
                 "targets[0].target.quaternion: quaternion must be unit length "
                 "(norm within 1 +- 0.05), got norm 5.477225575051661 for (x=1, "
                 "y=2, z=3, w=4)");
  t.mutable_quaternion()->Clear();  // set, but all zero
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.quaternion: quaternion must not be zero, got (x=0, "
                 "y=0, z=0, w=0)");
}

TEST(ParseTarget, SnapGivesSnapForEveryAbsoluteForm) {
  std::vector<v1::Target> forms(3);
  set(forms[0].mutable_quaternion(), 0, kHf, 0, kHf);
  set(forms[1].mutable_euler(), "YXZ", 90, 0, 0, v1::ANGLE_UNIT_DEGREES);
  set(forms[2].mutable_axis_angle(), 0, 1, 0, 90, v1::ANGLE_UNIT_DEGREES);
  for (v1::Target& t : forms) {
    t.set_snap(true);
    auto p = parse_target(t, "target");
    ASSERT_TRUE(p.ok()) << p.status();
    const math::Quat q = snap_of(*p);
    EXPECT_TRUE(quat_near(q, math::quat_xyzw(0, kH, 0, kH), 1e-7));
    ASSERT_TRUE(p->resolved.has_value());
    EXPECT_EQ(*p->resolved, q);
  }
}

// --- Euler angles ----------------------------------------------------------

TEST(ParseTarget, EulerAgainstHandComputedValues) {
  // 90 degrees about Y: (0, sin 45, 0, cos 45), whichever sequence says so.
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("YXZ", 90, 0, 0)),
                        math::quat_xyzw(0, kH, 0, kH)));
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("xyz", 0, 90, 0)),
                        math::quat_xyzw(0, kH, 0, kH)));
  // In radians.
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("ZYX", math::kPi / 2, 0, 0,
                                                    v1::ANGLE_UNIT_RADIANS)),
                        math::quat_xyzw(0, 0, kH, kH)));
  // Intrinsic XYZ(90, 90, 0) = Rx(90) * Ry(90) = (1/2, 1/2, 1/2, 1/2), and
  // the same as extrinsic zyx(0, 90, 90).
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("XYZ", 90, 90, 0)),
                        math::quat_xyzw(0.5, 0.5, 0.5, 0.5)));
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("zyx", 0, 90, 90)),
                        math::quat_xyzw(0.5, 0.5, 0.5, 0.5)));
  // Extrinsic xyz(90, 90, 0) = Ry(90) * Rx(90) = (1/2, 1/2, -1/2, 1/2): the
  // case of the letters matters.
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("xyz", 90, 90, 0)),
                        math::quat_xyzw(0.5, 0.5, -0.5, 0.5)));
  // 270 degrees about Z is -90: canonical, w >= 0.
  EXPECT_TRUE(quat_near(parse_absolute(euler_target("ZXZ", 270, 0, 0)),
                        math::quat_xyzw(0, 0, -kH, kH)));
}

TEST(ParseTarget, EulerAgreesWithTheMathLibraryForEverySequence) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> angle(-400, 400);
  for (std::string_view order : math::euler_axis_orders()) {
    for (bool upper : {false, true}) {
      std::string name(order);
      if (upper) {
        for (char& c : name) c = static_cast<char>(c - 'a' + 'A');
      }
      const auto sequence = math::EulerSequence::parse(name);
      ASSERT_TRUE(sequence.ok()) << name;
      for (int i = 0; i < 20; ++i) {
        const math::Vec3 a(angle(rng), angle(rng), angle(rng));
        const auto expected =
            math::from_euler(*sequence, a, math::AngleUnit::kDegrees);
        ASSERT_TRUE(expected.ok());
        EXPECT_TRUE(quat_near(parse_absolute(euler_target(name, a.x, a.y, a.z)),
                              *expected))
            << name << " " << a.x << " " << a.y << " " << a.z;
      }
    }
  }
}

TEST(ParseTarget, EulerSequenceErrors) {
  EXPECT_INVALID(parse_target(euler_target("XXY", 0, 0, 0), "target"),
                 "target.euler.sequence: 'XXY' repeats an axis in adjacent "
                 "positions; expected three letters of x, y, z with no two "
                 "adjacent the same, upper case for intrinsic (e.g. YXZ), lower "
                 "case for extrinsic (e.g. xyz)");
  EXPECT_INVALID(parse_target(euler_target("", 0, 0, 0), "target"),
                 "target.euler.sequence: '' is not three letters; expected "
                 "three letters of x, y, z with no two adjacent the same, upper "
                 "case for intrinsic (e.g. YXZ), lower case for extrinsic (e.g. "
                 "xyz)");
  const absl::Status mixed =
      parse_target(euler_target("Xyz", 0, 0, 0), "target").status();
  EXPECT_EQ(mixed.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(message(mixed).starts_with(
      "target.euler.sequence: 'Xyz' mixes upper and lower case;"))
      << mixed;
}

TEST(ParseTarget, EulerSequenceIsQuotedSafely) {
  // Control characters are escaped, not copied into the status message.
  const absl::Status ctl =
      parse_target(euler_target("x\ny", 0, 0, 0), "target").status();
  EXPECT_TRUE(message(ctl).starts_with(
      "target.euler.sequence: 'x\\ny' has a letter other than x, y, z;"))
      << ctl;
  // A huge value is cut short: status messages travel as headers.
  const std::string huge(100000, 'q');
  const absl::Status big =
      parse_target(euler_target(huge, 0, 0, 0), "target").status();
  EXPECT_EQ(big.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_LT(message(big).size(), 400u);
  EXPECT_TRUE(message(big).starts_with("target.euler.sequence: '" +
                                       std::string(32, 'q') +
                                       "'... (100000 bytes) is not three letters;"))
      << message(big).substr(0, 200);
}

TEST(ParseTarget, EulerUnitAndAngleErrors) {
  EXPECT_INVALID(parse_target(euler_target("YXZ", 1, 2, 3, v1::ANGLE_UNIT_UNSPECIFIED),
                              "target"),
                 "target.euler.unit: must be ANGLE_UNIT_RADIANS or "
                 "ANGLE_UNIT_DEGREES (there is no default unit), got "
                 "ANGLE_UNIT_UNSPECIFIED (0)");
  EXPECT_INVALID(parse_target(euler_target("YXZ", 1, 2, 3, static_cast<v1::AngleUnit>(9)),
                              "target"),
                 "target.euler.unit: must be ANGLE_UNIT_RADIANS or "
                 "ANGLE_UNIT_DEGREES (there is no default unit), got 9");
  EXPECT_INVALID(parse_target(euler_target("YXZ", kNaN, 0, 0), "target"),
                 "target.euler.first: must be a finite number, got NaN");
  EXPECT_INVALID(parse_target(euler_target("YXZ", 0, kInf, 0), "target"),
                 "target.euler.second: must be a finite number, got inf");
  EXPECT_INVALID(parse_target(euler_target("YXZ", 0, 0, -kInf), "target"),
                 "target.euler.third: must be a finite number, got -inf");
}

TEST(ParseEuler, IsCallableOnItsOwn) {
  v1::EulerAngles e;
  set(&e, "zyx", 0, 0, 90, v1::ANGLE_UNIT_DEGREES);
  auto q = parse_euler(e, "rotation");
  ASSERT_TRUE(q.ok());
  // Extrinsic zyx: the third angle turns about the world's x.
  EXPECT_TRUE(quat_near(*q, math::quat_xyzw(kH, 0, 0, kH)));
  e.set_sequence("abc");
  EXPECT_TRUE(message(parse_euler(e, "rotation").status())
                  .starts_with("rotation.sequence: 'abc' has a letter"));
}

// --- Axis-angle ------------------------------------------------------------

TEST(ParseTarget, AxisAngleAgainstHandComputedValues) {
  EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(0, 1, 0, 90)),
                        math::quat_xyzw(0, kH, 0, kH)));
  // The axis is normalised; a half turn has w = 0.
  EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(0, 0, 5, math::kPi,
                                                         v1::ANGLE_UNIT_RADIANS)),
                        math::quat_xyzw(0, 0, 1, 0)));
  // 120 degrees about (1, 1, 1): (1/2, 1/2, 1/2, 1/2).
  EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(2, 2, 2, 120)),
                        math::quat_xyzw(0.5, 0.5, 0.5, 0.5)));
  // Negative and beyond a half turn: canonical w >= 0.
  EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(0, 1, 0, -90)),
                        math::quat_xyzw(0, -kH, 0, kH)));
  EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(0, 1, 0, 270)),
                        math::quat_xyzw(0, -kH, 0, kH)));
}

TEST(ParseTarget, AxisAngleAgreesWithTheMathLibrary) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int i = 0; i < 200; ++i) {
    const math::Vec3 axis(u(rng), u(rng), u(rng));
    const double angle = u(rng);
    const auto expected = math::from_axis_angle(axis, angle);
    ASSERT_TRUE(expected.ok());
    EXPECT_TRUE(quat_near(parse_absolute(axis_angle_target(axis.x, axis.y, axis.z, angle,
                                                           v1::ANGLE_UNIT_RADIANS)),
                          *expected, 1e-14));
  }
}

TEST(ParseTarget, AxisAngleErrors) {
  v1::Target no_axis;
  no_axis.mutable_axis_angle()->set_angle(1);
  no_axis.mutable_axis_angle()->set_unit(v1::ANGLE_UNIT_RADIANS);
  EXPECT_INVALID(parse_target(no_axis, "target"),
                 "target.axis_angle.axis: must not be a zero vector, got (0, 0, "
                 "0) (every |component| below 1e-12)");
  EXPECT_INVALID(parse_target(axis_angle_target(kNaN, 0, 1, 1), "target"),
                 "target.axis_angle.axis: must have finite components, got "
                 "(NaN, 0, 1)");
  EXPECT_INVALID(parse_target(axis_angle_target(0, 0, 1, kInf), "target"),
                 "target.axis_angle.angle: must be a finite number, got inf");
  EXPECT_INVALID(parse_target(axis_angle_target(0, 0, 1, 1, v1::ANGLE_UNIT_UNSPECIFIED),
                              "target"),
                 "target.axis_angle.unit: must be ANGLE_UNIT_RADIANS or "
                 "ANGLE_UNIT_DEGREES (there is no default unit), got "
                 "ANGLE_UNIT_UNSPECIFIED (0)");
}

// --- Relative --------------------------------------------------------------

const core::RelativeTarget& relative_of(const ParsedTarget& p) {
  static const core::RelativeTarget kNone{};
  const auto* kind = std::get_if<core::CommandKind>(&p.kind);
  if (kind == nullptr || !std::holds_alternative<core::RelativeTarget>(*kind)) {
    ADD_FAILURE() << "not a RelativeTarget";
    return kNone;
  }
  return std::get<core::RelativeTarget>(*kind);
}

TEST(ParseTarget, RelativeInEachRotationFormAndFrame) {
  const math::Quat expected = math::quat_xyzw(0, kH, 0, kH);
  for (int form = 0; form < 3; ++form) {
    for (auto [wire, frame] :
         {std::pair{v1::RELATIVE_FRAME_WORLD, core::RelativeFrame::kWorld},
          std::pair{v1::RELATIVE_FRAME_LOCAL, core::RelativeFrame::kLocal}}) {
      for (bool snap : {false, true}) {
        v1::Target t;
        v1::RelativeRotation* r = t.mutable_relative();
        if (form == 0) set(r->mutable_quaternion(), 0, -0.7f, 0, -0.7f);
        if (form == 1) set(r->mutable_euler(), "yxz", 90, 0, 0, v1::ANGLE_UNIT_DEGREES);
        if (form == 2) set(r->mutable_axis_angle(), 0, 3, 0, math::kPi / 2, v1::ANGLE_UNIT_RADIANS);
        r->set_frame(wire);
        t.set_snap(snap);
        auto p = parse_target(t, "target");
        ASSERT_TRUE(p.ok()) << p.status();
        const core::RelativeTarget& rel = relative_of(*p);
        EXPECT_TRUE(quat_near(rel.rotation, expected, 1e-7)) << form;
        EXPECT_EQ(rel.frame, frame);
        // A relative snap stays relative: the room composes it first.
        EXPECT_EQ(rel.snap, snap);
        ASSERT_TRUE(p->resolved.has_value());
        EXPECT_EQ(*p->resolved, rel.rotation);
        EXPECT_FALSE(p->needs_position());
      }
    }
  }
}

TEST(ParseTarget, RelativeErrors) {
  v1::Target t;
  t.mutable_relative()->set_frame(v1::RELATIVE_FRAME_WORLD);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.relative: must set one of quaternion, euler, axis_angle");

  set(t.mutable_relative()->mutable_quaternion(), 0, 0, 0, 1);
  t.mutable_relative()->set_frame(v1::RELATIVE_FRAME_UNSPECIFIED);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.relative.frame: must be RELATIVE_FRAME_WORLD or "
                 "RELATIVE_FRAME_LOCAL (there is no default frame), got "
                 "RELATIVE_FRAME_UNSPECIFIED (0)");
  t.mutable_relative()->set_frame(static_cast<v1::RelativeFrame>(42));
  EXPECT_INVALID(parse_target(t, FieldPath("targets").index(2).child("target")),
                 "targets[2].target.relative.frame: must be RELATIVE_FRAME_WORLD "
                 "or RELATIVE_FRAME_LOCAL (there is no default frame), got 42");

  t.mutable_relative()->set_frame(v1::RELATIVE_FRAME_LOCAL);
  set(t.mutable_relative()->mutable_quaternion(), 0, 0, 0, 2);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.relative.quaternion: quaternion must be unit length "
                 "(norm within 1 +- 0.05), got norm 2 for (x=0, y=0, z=0, w=2)");
  set(t.mutable_relative()->mutable_euler(), "YXZ", 0, kNaN, 0, v1::ANGLE_UNIT_DEGREES);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.relative.euler.second: must be a finite number, got NaN");
  set(t.mutable_relative()->mutable_axis_angle(), 0, 0, 0, 1, v1::ANGLE_UNIT_DEGREES);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.relative.axis_angle.axis: must not be a zero vector, "
                 "got (0, 0, 0) (every |component| below 1e-12)");
}

// --- Look at a direction ---------------------------------------------------

v1::Target look_at_direction(double x, double y, double z) {
  v1::Target t;
  set(t.mutable_look_at_direction()->mutable_direction(), x, y, z);
  return t;
}

TEST(ParseTarget, LookAtDirectionDefaultsToPlusYUpAndPlusZForward) {
  // Looking along +X: a quarter turn about +Y, +Y stays up.
  const math::Quat q = parse_absolute(look_at_direction(5, 0, 0));
  EXPECT_TRUE(quat_near(q, math::quat_xyzw(0, kH, 0, kH)));
  EXPECT_TRUE(quat_near(q, *math::look_at(math::Vec3(1, 0, 0))));
  const math::Vec3 forward = math::rotate(q, math::Vec3(0, 0, 1));
  const math::Vec3 up = math::rotate(q, math::Vec3(0, 1, 0));
  EXPECT_NEAR(forward.x, 1, 1e-12);
  EXPECT_NEAR(up.y, 1, 1e-12);
}

TEST(ParseTarget, LookAtDirectionWithUpAndForward) {
  v1::Target t = look_at_direction(1, 0, 0);
  set(t.mutable_look_at_direction()->mutable_up(), 0, 0, 2);
  const math::Quat q = parse_absolute(t);
  EXPECT_TRUE(quat_near(q, *math::look_at(math::Vec3(1, 0, 0), math::Vec3(0, 0, 1))));
  const math::Vec3 up = math::rotate(q, math::Vec3(0, 1, 0));
  EXPECT_NEAR(up.z, 1, 1e-12);

  // -Z forward looking along -Z is the identity (GLM's camera convention).
  v1::Target camera = look_at_direction(0, 0, -3);
  camera.mutable_look_at_direction()->set_forward(v1::FORWARD_AXIS_MINUS_Z);
  EXPECT_TRUE(quat_near(parse_absolute(camera), math::identity()));
  camera.mutable_look_at_direction()->set_forward(v1::FORWARD_AXIS_PLUS_Z);
  EXPECT_TRUE(quat_near(parse_absolute(camera), math::quat_xyzw(0, 1, 0, 0)));

  // Along the default up: the documented fallback, the shortest turn from
  // +Z to +Y (a quarter turn about -X).
  const math::Quat straight_up = parse_absolute(look_at_direction(0, 1, 0));
  EXPECT_TRUE(quat_near(straight_up, math::quat_xyzw(-kH, 0, 0, kH)));

  v1::Target snap = look_at_direction(1, 0, 0);
  snap.set_snap(true);
  auto p = parse_target(snap, "target");
  ASSERT_TRUE(p.ok());
  EXPECT_TRUE(quat_near(snap_of(*p), math::quat_xyzw(0, kH, 0, kH)));
}

TEST(ParseTarget, LookAtDirectionErrors) {
  EXPECT_INVALID(parse_target(look_at_direction(0, 0, 0), "target"),
                 "target.look_at_direction.direction: must not be a zero vector, "
                 "got (0, 0, 0) (every |component| below 1e-12)");
  EXPECT_INVALID(parse_target(look_at_direction(0, kInf, 0), "target"),
                 "target.look_at_direction.direction: must have finite "
                 "components, got (0, inf, 0)");
  v1::Target t = look_at_direction(1, 0, 0);
  t.mutable_look_at_direction()->mutable_up();  // set, and zero
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.look_at_direction.up: must not be a zero vector, got "
                 "(0, 0, 0) (every |component| below 1e-12)");
  t = look_at_direction(1, 0, 0);
  t.mutable_look_at_direction()->set_forward(static_cast<v1::ForwardAxis>(5));
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.look_at_direction.forward: must be "
                 "FORWARD_AXIS_UNSPECIFIED, FORWARD_AXIS_PLUS_Z or "
                 "FORWARD_AXIS_MINUS_Z, got 5");
}

// --- Look at a point -------------------------------------------------------

v1::Target look_at_point(double x, double y, double z) {
  v1::Target t;
  set(t.mutable_look_at_point()->mutable_point(), x, y, z);
  return t;
}

TEST(ParseTarget, LookAtPointWaitsForThePosition) {
  v1::Target t = look_at_point(1, 2, 3);
  set(t.mutable_look_at_point()->mutable_up(), 0, 0, 4);
  t.mutable_look_at_point()->set_forward(v1::FORWARD_AXIS_MINUS_Z);
  t.set_snap(true);
  auto p = parse_target(t, "target");
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_TRUE(p->needs_position());
  EXPECT_FALSE(p->resolved.has_value());
  const auto& r = std::get<LookAtPointRequest>(p->kind);
  EXPECT_EQ(r.point, math::Vec3(1, 2, 3));
  EXPECT_EQ(r.up, math::Vec3(0, 0, 1));
  EXPECT_EQ(r.forward, math::Forward::kMinusZ);
  EXPECT_TRUE(r.snap);

  auto defaults = parse_target(look_at_point(1, 2, 3), "target");
  ASSERT_TRUE(defaults.ok());
  const auto& d = std::get<LookAtPointRequest>(defaults->kind);
  EXPECT_EQ(d.up, math::Vec3(0, 1, 0));
  EXPECT_EQ(d.forward, math::Forward::kPlusZ);
  EXPECT_FALSE(d.snap);
}

TEST(ParseTarget, LookAtPointErrors) {
  EXPECT_INVALID(parse_target(look_at_point(kNaN, 0, 0), "target"),
                 "target.look_at_point.point: must have finite components, got "
                 "(NaN, 0, 0)");
  v1::Target t = look_at_point(1, 0, 0);
  set(t.mutable_look_at_point()->mutable_up(), 0, 0, 1e-13);
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.look_at_point.up: must not be a zero vector, got (0, 0, "
                 "1e-13) (every |component| below 1e-12)");
  t = look_at_point(1, 0, 0);
  t.mutable_look_at_point()->set_forward(static_cast<v1::ForwardAxis>(-1));
  EXPECT_INVALID(parse_target(t, "target"),
                 "target.look_at_point.forward: must be FORWARD_AXIS_UNSPECIFIED, "
                 "FORWARD_AXIS_PLUS_Z or FORWARD_AXIS_MINUS_Z, got -1");
}

TEST(ResolveTarget, LookAtPointFromThePosition) {
  auto p = parse_target(look_at_point(11, 2, 3), "target");
  ASSERT_TRUE(p.ok());
  const math::Vec3 position(1, 2, 3);
  auto kind = resolve_target(*p, position, "turret", "target");
  ASSERT_TRUE(kind.ok()) << kind.status();
  ASSERT_TRUE(std::holds_alternative<core::AbsoluteTarget>(*kind));
  const math::Quat q = std::get<core::AbsoluteTarget>(*kind).orientation;
  EXPECT_TRUE(quat_near(q, math::quat_xyzw(0, kH, 0, kH)));
  EXPECT_TRUE(quat_near(q, *math::look_at_point(position, math::Vec3(11, 2, 3))));
  ASSERT_TRUE(p->resolved.has_value());
  EXPECT_EQ(*p->resolved, q);
}

TEST(ResolveTarget, LookAtPointWithUpForwardAndSnap) {
  v1::Target t = look_at_point(5, 5, 5);
  set(t.mutable_look_at_point()->mutable_up(), 1, 0, 0);
  t.mutable_look_at_point()->set_forward(v1::FORWARD_AXIS_MINUS_Z);
  t.set_snap(true);
  auto p = parse_target(t, "target");
  ASSERT_TRUE(p.ok());
  const math::Vec3 position(-1, 0, 2);
  auto kind = resolve_target(*p, position, "cam", "target");
  ASSERT_TRUE(kind.ok()) << kind.status();
  ASSERT_TRUE(std::holds_alternative<core::Snap>(*kind));
  const math::Quat q = std::get<core::Snap>(*kind).orientation;
  EXPECT_TRUE(quat_near(q, *math::look_at_point(position, math::Vec3(5, 5, 5),
                                                math::Vec3(1, 0, 0),
                                                math::Forward::kMinusZ)));
  // -Z points at the point.
  const math::Vec3 forward = math::rotate(q, math::Vec3(0, 0, -1));
  const math::Vec3 want = glm::normalize(math::Vec3(6, 5, 3));
  EXPECT_NEAR(glm::length(forward - want), 0, 1e-12);
}

TEST(ResolveTarget, LookAtPointErrors) {
  auto p = parse_target(look_at_point(1, 2, 3), "target");
  ASSERT_TRUE(p.ok());
  EXPECT_STATUS(resolve_target(*p, std::nullopt, "turret", "target"),
                absl::StatusCode::kFailedPrecondition,
                "target.look_at_point: object 'turret' has no position; give "
                "one at CreateObject");
  EXPECT_STATUS(resolve_target(*p, std::nullopt, "it's",
                               FieldPath("targets").index(4).child("target")),
                absl::StatusCode::kFailedPrecondition,
                "targets[4].target.look_at_point: object 'it\\'s' has no "
                "position; give one at CreateObject");
  EXPECT_INVALID(resolve_target(*p, math::Vec3(1, 2, 3), "turret", "target"),
                 "target.look_at_point.point: must differ from the position of "
                 "object 'turret', (1, 2, 3): there is no direction to look "
                 "along");
  auto close = parse_target(look_at_point(1, 2, 3 + 1e-13), "target");
  ASSERT_TRUE(close.ok());
  EXPECT_INVALID(resolve_target(*close, math::Vec3(1, 2, 3), "turret", "target"),
                 "target.look_at_point.point: is too close to the position of "
                 "object 'turret', (1, 2, 3), to give a direction (point - "
                 "position has every |component| below 1e-12)");
  EXPECT_FALSE(p->resolved.has_value());
}

TEST(ResolveTarget, ReadyTargetsPassThrough) {
  v1::Target t = axis_angle_target(0, 1, 0, 90);
  auto p = parse_target(t, "target");
  ASSERT_TRUE(p.ok());
  // No position needed, and none asked for.
  auto kind = resolve_target(*p, std::nullopt, "a", "target");
  ASSERT_TRUE(kind.ok());
  ASSERT_TRUE(std::holds_alternative<core::AbsoluteTarget>(*kind));
  EXPECT_EQ(std::get<core::AbsoluteTarget>(*kind).orientation, absolute_of(*p));

  v1::Target r;
  set(r.mutable_relative()->mutable_quaternion(), 0, 0, kHf, kHf);
  r.mutable_relative()->set_frame(v1::RELATIVE_FRAME_LOCAL);
  r.set_snap(true);
  auto rp = parse_target(r, "target");
  ASSERT_TRUE(rp.ok());
  auto rk = resolve_target(*rp, math::Vec3(0, 0, 0), "a", "target");
  ASSERT_TRUE(rk.ok());
  ASSERT_TRUE(std::holds_alternative<core::RelativeTarget>(*rk));
  const auto& rel = std::get<core::RelativeTarget>(*rk);
  EXPECT_EQ(rel.frame, core::RelativeFrame::kLocal);
  EXPECT_TRUE(rel.snap);
  EXPECT_TRUE(quat_near(rel.rotation, math::quat_xyzw(0, 0, kH, kH), 1e-7));
}

// --- Speed -----------------------------------------------------------------

TEST(ParseSpeed, FiniteAndNonNegative) {
  EXPECT_EQ(*parse_speed(0, "max_speed_rad_per_s"), 0);
  EXPECT_EQ(*parse_speed(3.5, "max_speed_rad_per_s"), 3.5);
  auto neg_zero = parse_speed(-0.0, "max_speed_rad_per_s");
  ASSERT_TRUE(neg_zero.ok());
  EXPECT_FALSE(std::signbit(*neg_zero));
  EXPECT_INVALID(parse_speed(-1, "max_speed_rad_per_s"),
                 "max_speed_rad_per_s: must be finite and >= 0, got -1");
  EXPECT_INVALID(parse_speed(kNaN, "max_speed_rad_per_s"),
                 "max_speed_rad_per_s: must be finite and >= 0, got NaN");
  EXPECT_INVALID(parse_speed(kInf, "max_speed_rad_per_s"),
                 "max_speed_rad_per_s: must be finite and >= 0, got inf");
  EXPECT_INVALID(parse_speed(-1e-300, "speed"),
                 "speed: must be finite and >= 0, got -1e-300");
}

// The server keeps speeds in single precision: a double beyond float's
// range would become infinite there (and turn like a snap).
TEST(ParseSpeed, FiniteInSinglePrecision) {
  const double largest = std::numeric_limits<float>::max();
  EXPECT_EQ(*parse_speed(largest, "max_speed_rad_per_s"), largest);
  EXPECT_INVALID(parse_speed(1e40, "max_speed_rad_per_s"),
                 "max_speed_rad_per_s: must be at most 3.4028234663852886e+38 (speeds are kept in "
                 "single precision), got 1e+40");
}

}  // namespace
}  // namespace rotsync::codec
