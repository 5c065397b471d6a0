// Quaternions and rotation matrices. Conventions: types.h.
//
// Matrices are GLM's: column-major storage, m[column][row], acting on column
// vectors (world = M * local). Text and JSON output print them row by row.
#pragma once

#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

// A matrix is accepted as a rotation when |M^T M - I| (largest element) and
// |det M - 1| are both at most this (a matrix printed with 4 decimals passes);
// the quaternion computed from it is normalised, which absorbs the rounding.
inline constexpr double kRotationMatrixTolerance = 1e-3;

// The rotation matrix of q.
Mat3 to_mat3(const Quat& q) noexcept;

// The rotation as a 4x4 homogeneous matrix (no translation).
Mat4 to_mat4(const Quat& q) noexcept;

// The model matrix T * R * S: scale, then rotate, then translate.
Mat4 model_matrix(const Vec3& translation, const Quat& rotation,
                  const Vec3& scale) noexcept;

// The unit quaternion (canonical, w >= 0) of a rotation matrix, by Shepperd's
// method (pick the largest of 1+trace and the diagonal, so no square root of
// a small number). Error: a non-finite element, a matrix that is not
// orthonormal within kRotationMatrixTolerance, or a reflection (det < 0).
Result<Quat> from_mat3(const Mat3& m);

}  // namespace rotsync::math
