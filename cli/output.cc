#include "cli/output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <ostream>
#include <stdexcept>
#include <vector>

#include "rotsync/math/validate.h"

namespace rotsync::cli {
namespace {

// Below this fraction of a group's scale a number is rounding noise (double
// rounding of values near 1 is 1e-16; the math keeps errors near 1e-15).
constexpr double kNoise = 1e-12;

void require_finite(double value) {
  if (!std::isfinite(value)) {
    throw std::logic_error("non-finite result " + math::format_number(value) +
                           " (not printed)");
  }
}

double largest(std::initializer_list<double> values) {
  double m = 0;
  for (double v : values) m = std::max(m, std::abs(v));
  return m;
}

// rows[r][c] of a GLM column-major matrix (m[column][row]).
template <typename M>
std::vector<std::vector<double>> rows_of(const M& m) {
  const int n = M::length();
  std::vector<std::vector<double>> rows(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      rows[static_cast<std::size_t>(r)].push_back(m[c][r]);
    }
  }
  return rows;
}

std::string human_rows(const std::vector<std::vector<double>>& rows) {
  std::vector<std::vector<std::string>> cells;
  std::vector<std::size_t> width;
  for (const auto& row : rows) {
    cells.emplace_back();
    for (std::size_t c = 0; c < row.size(); ++c) {
      cells.back().push_back(human_number(row[c]));
      if (width.size() <= c) width.push_back(0);
      width[c] = std::max(width[c], cells.back().back().size());
    }
  }
  std::string text;
  for (const auto& row : cells) {
    text += " ";
    for (std::size_t c = 0; c < row.size(); ++c) {
      text += ' ';
      text += std::string(width[c] - row[c].size(), ' ') + row[c];
    }
    text += '\n';
  }
  return text;
}

Json json_rows(const std::vector<std::vector<double>>& rows) {
  Json a = Json::array();
  for (const auto& row : rows) {
    Json r = Json::array();
    for (double v : row) r.push_back(json_number(v));
    a.push_back(std::move(r));
  }
  return a;
}

}  // namespace

std::string_view unit_name(math::AngleUnit unit) noexcept {
  return unit == math::AngleUnit::kDegrees ? "degrees" : "radians";
}

std::string human_number(double value, double scale) {
  require_finite(value);
  if (std::abs(value) < kNoise * std::max(1.0, std::abs(scale))) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", value);
  return buf;
}

std::string human_vec3(const math::Vec3& v) {
  const double s = largest({v.x, v.y, v.z});
  return human_number(v.x, s) + " " + human_number(v.y, s) + " " +
         human_number(v.z, s);
}

std::string human_quat(const math::Quat& q) {
  return human_number(q.x) + " " + human_number(q.y) + " " + human_number(q.z) +
         " " + human_number(q.w);
}

std::string human_angle(double angle, math::AngleUnit unit) {
  return human_number(angle) + " " + std::string(unit_name(unit));
}

std::string human_matrix(const math::Mat3& m) { return human_rows(rows_of(m)); }
std::string human_matrix(const math::Mat4& m) { return human_rows(rows_of(m)); }

Json json_number(double value) {
  require_finite(value);
  return value == 0 ? 0.0 : value;  // no "-0.0"
}

Json json_vec3(const math::Vec3& v) {
  return Json::array({json_number(v.x), json_number(v.y), json_number(v.z)});
}

Json json_quat(const math::Quat& q) {
  return {{"x", json_number(q.x)},
          {"y", json_number(q.y)},
          {"z", json_number(q.z)},
          {"w", json_number(q.w)}};
}

Json json_matrix(const math::Mat3& m) { return json_rows(rows_of(m)); }
Json json_matrix(const math::Mat4& m) { return json_rows(rows_of(m)); }

Json json_euler(const math::EulerAngles& e, math::AngleUnit unit) {
  return {{"sequence", e.sequence.name()},
          {"angles", json_vec3(e.angles)},
          {"gimbal_lock", e.gimbal_lock},
          {"unit", unit_name(unit)}};
}

Json json_axis_angle(const math::AxisAngle& a, math::AngleUnit unit) {
  return {{"axis", json_vec3(a.axis)},
          {"angle", json_number(math::from_radians(a.angle_rad, unit))},
          {"unit", unit_name(unit)}};
}

void print_json(std::ostream& out, const Json& doc) {
  out << doc.dump() << '\n';
}

}  // namespace rotsync::cli
