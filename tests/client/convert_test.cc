// The client's conversions to and from rotsync.v1 messages (no server).
#include "convert.h"

#include <gtest/gtest.h>

#include "rotsync/client/target.h"

namespace rotsync::client {
namespace {

using math::AngleUnit;
using math::Vec3;

TEST(StatusMapping, EveryGrpcCodeKeepsItsName) {
  for (int c = 0; c <= 16; ++c) {
    const auto code = static_cast<grpc::StatusCode>(c);
    const absl::Status s = internal::to_absl(grpc::Status(code, "why"));
    EXPECT_EQ(static_cast<int>(s.code()), c);
    if (c != 0) {
      EXPECT_EQ(s.message(), "why");
    }
  }
  EXPECT_EQ(internal::to_absl(grpc::Status(grpc::StatusCode::NOT_FOUND, "x"))
                .code(),
            absl::StatusCode::kNotFound);
}

TEST(TargetToProto, EveryForm) {
  v1::Target t;
  internal::to_proto(Target::quaternion(math::quat_xyzw(0, 0, 0.6, 0.8)), &t);
  ASSERT_TRUE(t.has_quaternion());
  EXPECT_FLOAT_EQ(t.quaternion().z(), 0.6f);
  EXPECT_FLOAT_EQ(t.quaternion().w(), 0.8f);
  EXPECT_FALSE(t.snap());

  t.Clear();
  internal::to_proto(
      Target::euler("YXZ", Vec3(90, 10, -5), AngleUnit::kDegrees).snap(), &t);
  ASSERT_TRUE(t.has_euler());
  EXPECT_EQ(t.euler().sequence(), "YXZ");
  EXPECT_EQ(t.euler().first(), 90);
  EXPECT_EQ(t.euler().second(), 10);
  EXPECT_EQ(t.euler().third(), -5);
  EXPECT_EQ(t.euler().unit(), v1::ANGLE_UNIT_DEGREES);
  EXPECT_TRUE(t.snap());

  t.Clear();
  internal::to_proto(Target::axis_angle(Vec3(0, 2, 0), 1.5, AngleUnit::kRadians),
                     &t);
  ASSERT_TRUE(t.has_axis_angle());
  EXPECT_EQ(t.axis_angle().axis().y(), 2);
  EXPECT_EQ(t.axis_angle().angle(), 1.5);
  EXPECT_EQ(t.axis_angle().unit(), v1::ANGLE_UNIT_RADIANS);

  t.Clear();
  internal::to_proto(
      Target::relative(Rotation::axis_angle(Vec3(1, 0, 0), 30, AngleUnit::kDegrees),
                       RelativeFrame::kLocal),
      &t);
  ASSERT_TRUE(t.has_relative());
  EXPECT_TRUE(t.relative().has_axis_angle());
  EXPECT_EQ(t.relative().frame(), v1::RELATIVE_FRAME_LOCAL);

  t.Clear();
  internal::to_proto(Target::relative(math::identity(), RelativeFrame::kWorld), &t);
  EXPECT_TRUE(t.relative().has_quaternion());
  EXPECT_EQ(t.relative().frame(), v1::RELATIVE_FRAME_WORLD);

  t.Clear();
  internal::to_proto(Target::look_at_direction(Vec3(1, 0, 0)), &t);
  ASSERT_TRUE(t.has_look_at_direction());
  EXPECT_EQ(t.look_at_direction().direction().x(), 1);
  EXPECT_EQ(t.look_at_direction().up().y(), 1);
  EXPECT_EQ(t.look_at_direction().forward(), v1::FORWARD_AXIS_PLUS_Z);

  t.Clear();
  internal::to_proto(Target::look_at_point(Vec3(3, 0, 4), Vec3(0, 0, 1),
                                           math::Forward::kMinusZ),
                     &t);
  ASSERT_TRUE(t.has_look_at_point());
  EXPECT_EQ(t.look_at_point().point().z(), 4);
  EXPECT_EQ(t.look_at_point().up().z(), 1);
  EXPECT_EQ(t.look_at_point().forward(), v1::FORWARD_AXIS_MINUS_Z);
}

TEST(TargetValue, SnapReturnsACopy) {
  const Target t = Target::quaternion(math::identity());
  EXPECT_FALSE(t.snapped());
  EXPECT_TRUE(t.snap().snapped());
  EXPECT_FALSE(t.snap().snap(false).snapped());
  EXPECT_EQ(t, t.snap(false));
  EXPECT_NE(t, t.snap());
}

TEST(FrameFromProto, ReadsEveryField) {
  v1::Frame f;
  f.set_room_id("r");
  f.set_tick(42);
  f.mutable_server_time()->set_seconds(1'700'000'000);
  f.mutable_server_time()->set_nanos(500'000'000);
  f.set_kind(v1::FRAME_KIND_COALESCED);
  v1::ObjectState* s = f.add_objects();
  s->set_object_id("a");
  s->mutable_orientation()->set_w(1);
  v1::ObjectState* e = f.add_objects();
  e->set_object_id("b");
  e->mutable_orientation()->set_y(1);
  e->mutable_euler()->set_sequence("YXZ");
  e->mutable_euler()->set_first(180);
  e->mutable_euler()->set_unit(v1::ANGLE_UNIT_DEGREES);
  f.add_removed_object_ids("gone");

  const Frame frame = internal::from_proto(f);
  EXPECT_EQ(frame.room_id, "r");
  EXPECT_EQ(frame.tick, 42u);
  EXPECT_EQ(frame.kind, FrameKind::kCoalesced);
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::milliseconds>(
                frame.server_time.time_since_epoch())
                .count(),
            1'700'000'000'500);
  ASSERT_EQ(frame.objects.size(), 2u);
  EXPECT_EQ(frame.objects[0].orientation, math::identity());
  EXPECT_FALSE(frame.objects[0].euler.has_value());
  ASSERT_TRUE(frame.objects[1].euler.has_value());
  EXPECT_EQ(frame.objects[1].euler->sequence, "YXZ");
  EXPECT_EQ(frame.objects[1].euler->angles_deg.x, 180);
  EXPECT_EQ(frame.removed_object_ids, std::vector<std::string>{"gone"});
}

TEST(ObjectFromProto, PositionOnlyWhenSet) {
  v1::Object o;
  o.set_object_id("x");
  EXPECT_FALSE(internal::from_proto(o).position.has_value());
  o.mutable_position()->set_x(0);
  EXPECT_TRUE(internal::from_proto(o).position.has_value());
}

TEST(FrameKindName, AllKinds) {
  EXPECT_STREQ(frame_kind_name(FrameKind::kSnapshot), "snapshot");
  EXPECT_STREQ(frame_kind_name(FrameKind::kDelta), "delta");
  EXPECT_STREQ(frame_kind_name(FrameKind::kCoalesced), "coalesced");
  EXPECT_STREQ(frame_kind_name(FrameKind::kUnspecified), "unspecified");
}

}  // namespace
}  // namespace rotsync::client
