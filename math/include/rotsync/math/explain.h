// A human reading of a quaternion, as the tutorial teaches it: [0.7, 0, 0,
// 0.7] is "about 90 degrees around X".
#pragma once

#include <string>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

struct Explanation {
  double norm;          // of the quaternion as given
  Quat unit;            // normalised and canonical (w >= 0)
  AxisAngle axis_angle;  // of unit; angle in [0, pi]
  // The world axis closest to the rotation axis ('X', 'Y' or 'Z'), its sign,
  // and the angle between the two (radians).
  char nearest_axis;
  int nearest_axis_sign;  // +1 or -1
  double off_axis_rad;
  std::string text;  // a few sentences in English
};

// Precondition: q finite and not zero (check it first: validate.h). A
// quaternion off unit length is explained as its normalised self and the
// text says so.
Explanation explain(const Quat& q);

}  // namespace rotsync::math
