#include "rotsync/math/explain.h"

#include <gtest/gtest.h>

#include "random.h"

namespace rotsync::math {
namespace {

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The tutorial: "[0.7, 0, 0, 0.7] ... mostly around X ... 90 degrees".
TEST(Explain, TutorialExample) {
  const Explanation e = explain(quat_xyzw(0.7, 0, 0, 0.7));
  EXPECT_NEAR(e.norm, 0.98995, 1e-5);
  EXPECT_NEAR(testing::degrees(e.axis_angle.angle_rad), 90, 1e-12);
  EXPECT_EQ(e.nearest_axis, 'X');
  EXPECT_EQ(e.nearest_axis_sign, 1);
  EXPECT_EQ(e.off_axis_rad, 0);
  EXPECT_TRUE(contains(e.text, "90 degrees")) << e.text;
  EXPECT_TRUE(contains(e.text, "+X axis")) << e.text;
  EXPECT_TRUE(contains(e.text, "not 1")) << e.text;
}

TEST(Explain, IdentityNegativeWAndOffAxis) {
  EXPECT_TRUE(contains(explain(identity()).text, "identity"));
  const Explanation neg = explain(quat_xyzw(0, -0.6, 0, -0.8));
  EXPECT_GE(neg.unit.w, 0);
  EXPECT_TRUE(contains(neg.text, "w < 0"));
  EXPECT_EQ(neg.nearest_axis, 'Y');
  EXPECT_EQ(neg.nearest_axis_sign, 1);
  const Quat tilted = *from_axis_angle(Vec3(1, 0.2, 0), testing::radians(30));
  const Explanation t = explain(tilted);
  EXPECT_EQ(t.nearest_axis, 'X');
  EXPECT_NEAR(t.off_axis_rad, std::atan2(0.2, 1.0), 1e-12);
  EXPECT_TRUE(contains(t.text, "mostly about +X")) << t.text;
  const Explanation down = explain(*from_axis_angle(Vec3(0, 0, -1), 1.0));
  EXPECT_EQ(down.nearest_axis_sign, -1);
  EXPECT_TRUE(contains(down.text, "-Z axis")) << down.text;
}

TEST(Explain, TinyAndHugeQuaternionsAreScaledNotOverflowed) {
  for (double s : {1e-170, 1e200}) {
    const Explanation e = explain(quat_xyzw(s, 0, 0, s));
    EXPECT_NEAR(e.norm / s, std::sqrt(2.0), 1e-15);
    EXPECT_NEAR(testing::degrees(e.axis_angle.angle_rad), 90, 1e-12) << s;
    EXPECT_EQ(e.nearest_axis, 'X');
    EXPECT_TRUE(contains(e.text, "90 degrees")) << e.text;
  }
}

}  // namespace
}  // namespace rotsync::math
