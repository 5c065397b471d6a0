// Printing math values: human text and JSON.
//
// Human text: numbers with up to 12 significant digits, rounding noise below
// 1e-12 of the group's scale shown as 0, so that 90 degrees about X reads
// "0.707106781187 0 0 0.707106781187". Groups print in the order the CLI
// reads them back (quaternions x y z w), so output can be pasted as input.
//
// JSON: full double precision (the shortest text that reads back to the same
// double). Quaternions {"x","y","z","w"}; vectors [x, y, z]; matrices
// row-major, an array of rows; Euler angles {"sequence","angles",
// "gimbal_lock","unit"}; axis-angle {"axis","angle","unit"}.
//
// Every function refuses a non-finite number (std::logic_error): the math
// never hands one out for validated input, and the CLI never prints NaN.
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "rotsync/math/euler.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"

namespace rotsync::cli {

// JSON objects keep their keys in the order written.
using Json = nlohmann::ordered_json;

// "degrees" or "radians".
std::string_view unit_name(math::AngleUnit unit) noexcept;

// --- human text ------------------------------------------------------------

// One number; |value| below 1e-12 * max(1, scale) prints as "0".
std::string human_number(double value, double scale = 1.0);
// "x y z" / "x y z w", with the group's largest magnitude as scale.
std::string human_vec3(const math::Vec3& v);
std::string human_quat(const math::Quat& q);
// "90 degrees" / "1.57079632679 radians".
std::string human_angle(double angle, math::AngleUnit unit);
// Rows of a rows x 3 or rows x 4 matrix, columns right-aligned, each line
// indented by two spaces and ended by '\n'.
std::string human_matrix(const math::Mat3& m);
std::string human_matrix(const math::Mat4& m);

// --- JSON --------------------------------------------------------------------

Json json_number(double value);
Json json_vec3(const math::Vec3& v);
Json json_quat(const math::Quat& q);
Json json_matrix(const math::Mat3& m);
Json json_matrix(const math::Mat4& m);
// Angles already in `unit` (as to_euler returns them).
Json json_euler(const math::EulerAngles& e, math::AngleUnit unit);
// The angle in radians, printed in `unit`.
Json json_axis_angle(const math::AxisAngle& a, math::AngleUnit unit);

// The document on one line (compact, for pipes and jq), and a newline.
void print_json(std::ostream& out, const Json& doc);

}  // namespace rotsync::cli
