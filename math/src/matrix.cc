#include "rotsync/math/matrix.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::math {

Mat3 to_mat3(const Quat& q) noexcept {
  const double x = q.x, y = q.y, z = q.z, w = q.w;
  Mat3 m;  // m[column][row]
  m[0][0] = 1 - 2 * (y * y + z * z);
  m[0][1] = 2 * (x * y + z * w);
  m[0][2] = 2 * (x * z - y * w);
  m[1][0] = 2 * (x * y - z * w);
  m[1][1] = 1 - 2 * (x * x + z * z);
  m[1][2] = 2 * (y * z + x * w);
  m[2][0] = 2 * (x * z + y * w);
  m[2][1] = 2 * (y * z - x * w);
  m[2][2] = 1 - 2 * (x * x + y * y);
  return m;
}

Mat4 to_mat4(const Quat& q) noexcept { return Mat4(to_mat3(q)); }

Mat4 model_matrix(const Vec3& translation, const Quat& rotation,
                  const Vec3& scale) noexcept {
  const Mat3 r = to_mat3(rotation);
  Mat4 m(1.0);
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row) m[c][row] = r[c][row] * scale[c];
  }
  m[3] = glm::dvec4(translation, 1.0);
  return m;
}

Result<Quat> from_mat3(const Mat3& m) {
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      if (!std::isfinite(m[c][r])) {
        return Error{"matrix", "element [" + std::to_string(r) + "][" +
                                   std::to_string(c) + "] (row, column) is " +
                                   format_number(m[c][r]) +
                                   "; every element must be finite"};
      }
    }
  }
  double worst = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double d = glm::dot(m[i], m[j]) - (i == j ? 1.0 : 0.0);
      worst = std::max(worst, std::abs(d));
    }
  }
  const double det = glm::determinant(m);
  if (det < 0) {
    return Error{"matrix", "is a reflection, not a rotation (determinant " +
                               format_number(det) + ")"};
  }
  if (worst > kRotationMatrixTolerance ||
      std::abs(det - 1) > kRotationMatrixTolerance) {
    return Error{"matrix",
                 "is not a rotation: columns must be orthonormal within " +
                     format_number(kRotationMatrixTolerance) +
                     " (largest |M^T M - I| element " + format_number(worst) +
                     ", determinant " + format_number(det) + ")"};
  }
  // R(row, col) == m[col][row]. Shepperd: divide by the largest of the four
  // candidate square roots, never by a small one.
  auto R = [&](int row, int col) { return m[col][row]; };
  const double trace = R(0, 0) + R(1, 1) + R(2, 2);
  Quat q;
  if (trace >= R(0, 0) && trace >= R(1, 1) && trace >= R(2, 2)) {
    const double w = 0.5 * std::sqrt(1 + trace);
    const double f = 0.25 / w;
    q = quat_xyzw((R(2, 1) - R(1, 2)) * f, (R(0, 2) - R(2, 0)) * f,
                  (R(1, 0) - R(0, 1)) * f, w);
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double x = 0.5 * std::sqrt(1 + R(0, 0) - R(1, 1) - R(2, 2));
    const double f = 0.25 / x;
    q = quat_xyzw(x, (R(0, 1) + R(1, 0)) * f, (R(0, 2) + R(2, 0)) * f,
                  (R(2, 1) - R(1, 2)) * f);
  } else if (R(1, 1) >= R(2, 2)) {
    const double y = 0.5 * std::sqrt(1 - R(0, 0) + R(1, 1) - R(2, 2));
    const double f = 0.25 / y;
    q = quat_xyzw((R(0, 1) + R(1, 0)) * f, y, (R(1, 2) + R(2, 1)) * f,
                  (R(0, 2) - R(2, 0)) * f);
  } else {
    const double z = 0.5 * std::sqrt(1 - R(0, 0) - R(1, 1) + R(2, 2));
    const double f = 0.25 / z;
    q = quat_xyzw((R(0, 2) + R(2, 0)) * f, (R(1, 2) + R(2, 1)) * f, z,
                  (R(1, 0) - R(0, 1)) * f);
  }
  return canonical(normalized(q));
}

}  // namespace rotsync::math
