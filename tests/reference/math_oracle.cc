// math_oracle: rotsync::math behind a line protocol, for the scipy reference
// test (scipy_reference_test.py). Not a user-facing program.
//
// One request per line on stdin, one answer line per request on stdout:
//
//   from_euler SEQ a b c          -> ok x y z w        (radians; SEQ as in
//                                                        euler.h: "XYZ"
//                                                        intrinsic, "xyz"
//                                                        extrinsic)
//   to_euler SEQ x y z w          -> ok a b c lock     (lock: 1 or 0)
//   from_axis_angle ax ay az ang  -> ok x y z w
//   to_axis_angle x y z w         -> ok ax ay az angle
//   to_mat3 x y z w               -> ok m00 m01 m02 m10 ... m22  (row-major)
//   from_mat3 m00 m01 ... m22     -> ok x y z w        (row-major input)
//   slerp x1 y1 z1 w1 x2 y2 z2 w2 t           -> ok x y z w
//   angle_between x1 y1 z1 w1 x2 y2 z2 w2     -> ok angle
//   rotation_between fx fy fz tx ty tz        -> ok x y z w
//   rotate x y z w px py pz                   -> ok px' py' pz'
//   compose x1 y1 z1 w1 x2 y2 z2 w2           -> ok x y z w  (q2 * q1:
//                                                 apply q1 first)
//   look_at dx dy dz ux uy uz                 -> ok x y z w  (+Z forward)
//   look_at_minus_z dx dy dz ux uy uz         -> ok x y z w  (-Z forward)
//
// Quaternions are x y z w on the wire. Numbers are read with strtod (so
// "nan" and "inf" are accepted) and printed with "%.17g". A function that
// returns an error gives "error <field>: <message>"; a request the oracle
// cannot parse gives "bad <reason>", so that the test can tell a harness
// mistake from a library answer.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "rotsync/math/euler.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/matrix.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace {

namespace rm = rotsync::math;

struct Request {
  std::string op;
  std::string sequence;  // only for the Euler operations
  std::vector<double> args;
};

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string ok(const std::vector<double>& values) {
  std::string s = "ok";
  for (double v : values) {
    s += ' ';
    s += number(v);
  }
  return s;
}

std::string ok_quat(const rm::Quat& q) { return ok({q.x, q.y, q.z, q.w}); }

std::string error(const rm::Error& e) {
  return "error " + e.field + ": " + e.message;
}

std::string answer(const rm::Result<rm::Quat>& r) {
  return r.ok() ? ok_quat(r.value()) : error(r.error());
}

rm::Quat quat(const std::vector<double>& a, std::size_t at) {
  return rm::quat_xyzw(a[at], a[at + 1], a[at + 2], a[at + 3]);
}

rm::Vec3 vec(const std::vector<double>& a, std::size_t at) {
  return rm::Vec3(a[at], a[at + 1], a[at + 2]);
}

// Number of numeric arguments of each operation; -1 for an unknown one.
int arity(const std::string& op) {
  if (op == "from_euler") return 3;
  if (op == "to_euler") return 4;
  if (op == "from_axis_angle") return 4;
  if (op == "to_axis_angle") return 4;
  if (op == "to_mat3") return 4;
  if (op == "from_mat3") return 9;
  if (op == "slerp") return 9;
  if (op == "angle_between") return 8;
  if (op == "rotation_between") return 6;
  if (op == "rotate") return 7;
  if (op == "compose") return 8;
  if (op == "look_at" || op == "look_at_minus_z") return 6;
  return -1;
}

bool parse(const std::string& line, Request& req, std::string& why) {
  std::istringstream in(line);
  if (!(in >> req.op)) {
    why = "empty request";
    return false;
  }
  const int n = arity(req.op);
  if (n < 0) {
    why = "unknown operation '" + req.op + "'";
    return false;
  }
  if (req.op == "from_euler" || req.op == "to_euler") {
    if (!(in >> req.sequence)) {
      why = req.op + " needs a sequence";
      return false;
    }
  }
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      why = "not a number: '" + token + "'";
      return false;
    }
    req.args.push_back(v);
  }
  if (req.args.size() != static_cast<std::size_t>(n)) {
    why = req.op + " takes " + std::to_string(n) + " numbers, got " +
          std::to_string(req.args.size());
    return false;
  }
  return true;
}

std::string run(const Request& r) {
  const auto& a = r.args;
  if (r.op == "from_euler" || r.op == "to_euler") {
    auto seq = rm::EulerSequence::parse(r.sequence);
    if (!seq) return error(seq.error());
    if (r.op == "from_euler") {
      return answer(rm::from_euler(*seq, vec(a, 0), rm::AngleUnit::kRadians));
    }
    const rm::EulerAngles e =
        rm::to_euler(quat(a, 0), *seq, rm::AngleUnit::kRadians);
    return ok(
        {e.angles[0], e.angles[1], e.angles[2], e.gimbal_lock ? 1.0 : 0.0});
  }
  if (r.op == "from_axis_angle") {
    return answer(rm::from_axis_angle(vec(a, 0), a[3]));
  }
  if (r.op == "to_axis_angle") {
    const rm::AxisAngle aa = rm::to_axis_angle(quat(a, 0));
    return ok({aa.axis.x, aa.axis.y, aa.axis.z, aa.angle_rad});
  }
  if (r.op == "to_mat3") {
    const rm::Mat3 m = rm::to_mat3(quat(a, 0));
    std::vector<double> rows;
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) rows.push_back(m[col][row]);
    }
    return ok(rows);
  }
  if (r.op == "from_mat3") {
    rm::Mat3 m;
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) {
        m[col][row] = a[static_cast<std::size_t>(3 * row + col)];
      }
    }
    return answer(rm::from_mat3(m));
  }
  if (r.op == "slerp") {
    return ok_quat(rm::slerp(quat(a, 0), quat(a, 4), a[8]));
  }
  if (r.op == "angle_between") {
    return ok({rm::angle_between(quat(a, 0), quat(a, 4))});
  }
  if (r.op == "rotation_between") {
    return answer(rm::rotation_between(vec(a, 0), vec(a, 3)));
  }
  if (r.op == "rotate") {
    const rm::Vec3 p = rm::rotate(quat(a, 0), vec(a, 4));
    return ok({p.x, p.y, p.z});
  }
  if (r.op == "compose") {
    return ok_quat(rm::compose(quat(a, 0), quat(a, 4)));
  }
  // look_at, look_at_minus_z
  const rm::Forward forward =
      r.op == "look_at" ? rm::Forward::kPlusZ : rm::Forward::kMinusZ;
  return answer(rm::look_at(vec(a, 0), vec(a, 3), forward));
}

}  // namespace

int main() {
  std::ios::sync_with_stdio(false);
  std::cin.tie(nullptr);
  std::string line;
  while (std::getline(std::cin, line)) {
    Request req;
    std::string why;
    std::cout << (parse(line, req, why) ? run(req) : "bad " + why) << '\n';
    // Answer a batch at once, but never leave the client waiting for input
    // it has already sent.
    if (std::cin.rdbuf()->in_avail() <= 0) std::cout.flush();
  }
  std::cout.flush();
  return 0;
}
