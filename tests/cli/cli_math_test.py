#!/usr/bin/python3
"""Tests of `rotsync math ...` (build/bin/rotsync), run as a subprocess.

Usage: cli_math_test.py PATH_TO_ROTSYNC [unittest options]

Numbers are checked against independent computations (scipy's Rotation,
numpy, closed forms such as 90 degrees about X = (sin 45, 0, 0, cos 45)),
never against text copied from the program's own output. Every run also
checks that no NaN or infinity is printed, and every error run that the exit
status is 2, stdout is empty and stderr is one line naming the field.
"""

import json
import math
import re
import subprocess
import sys
import unittest

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

if len(sys.argv) < 2:
    sys.exit("usage: cli_math_test.py PATH_TO_ROTSYNC [unittest options]")
ROTSYNC = sys.argv.pop(1)

S = math.sqrt(0.5)  # sin 45 = cos 45
QX90 = np.array([S, 0, 0, S])  # 90 degrees about +X
QY90 = np.array([0, S, 0, S])
IDENTITY = np.array([0.0, 0, 0, 1])

# Human output prints 12 significant digits; JSON prints full doubles.
HUMAN_TOL = 1e-9
JSON_TOL = 1e-12

NON_FINITE = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


def words(*values):
    """Command-line words for numbers, with full double precision."""
    return [v if isinstance(v, str) else repr(float(v)) for v in values]


def run(*args):
    p = subprocess.run([ROTSYNC, *args], capture_output=True, text=True,
                       timeout=30)
    return p.returncode, p.stdout, p.stderr


def random_rotations(n, seed):
    return Rotation.random(n, random_state=seed)


def quat_distance(a, b):
    """Distance between two quaternions as orientations (q ~ -q)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return min(np.abs(a - b).max(), np.abs(a + b).max())


def wrapped(a):
    """Angle difference(s) into (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a, float)))


def after_colon(line):
    return [float(v) for v in line.split(": ", 1)[1].split()]


class CliTestCase(unittest.TestCase):

    def ok(self, *args):
        """Runs a command that must succeed; returns stdout."""
        rc, out, err = run(*args)
        self.assertEqual(rc, 0, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(err, "", args)
        self.assertNotRegex(out, NON_FINITE, args)
        return out

    def ok_json(self, *args):
        out = self.ok(*args, "--json")
        self.assertEqual(out.count("\n"), 1, "one JSON document on one line")
        doc = json.loads(out)
        self.assertIsInstance(doc, dict)
        return doc

    def fails(self, field, *args):
        """Runs a command that must be refused as bad input (exit 2) with a
        one-line message on stderr naming `field`; returns the message."""
        rc, out, err = run(*args)
        self.assertEqual(rc, 2, f"{args}: rc {rc}, stdout {out!r}")
        self.assertEqual(out, "", args)
        self.assertTrue(err.endswith("\n") and err.count("\n") == 1,
                        f"{args}: not one line: {err!r}")
        self.assertIn(field, err, args)
        self.assertNotIn("internal error", err)
        return err

    def assertQuat(self, got, expected, tol):
        """got is {"x","y","z","w"} or [x, y, z, w]; same orientation as
        expected and canonical (w >= 0)."""
        if isinstance(got, dict):
            got = [got[k] for k in "xyzw"]
        got = np.asarray(got, float)
        self.assertAlmostEqual(np.linalg.norm(got), 1.0, delta=tol)
        self.assertLess(quat_distance(got, expected), tol,
                        f"{got} != {np.asarray(expected)}")
        self.assertGreaterEqual(got[3], -tol, f"{got} not canonical")

    def assertVec(self, got, expected, tol):
        np.testing.assert_allclose(np.asarray(got, float),
                                   np.asarray(expected, float), rtol=0,
                                   atol=tol)

    def human_quat(self, out):
        lines = [l for l in out.splitlines() if l.startswith("quaternion")]
        self.assertEqual(len(lines), 1, out)
        self.assertTrue(lines[0].startswith("quaternion (x y z w): "))
        return after_colon(lines[0])


class HelpTest(CliTestCase):
    SUBCOMMANDS = ["convert", "explain", "angle", "slerp", "between",
                   "look-at", "towards", "rotate", "compose"]

    def test_root_help_lists_math(self):
        out = self.ok("--help")
        self.assertRegex(out, r"\n  math +\S")

    def test_math_help_lists_every_subcommand_with_a_description(self):
        out = self.ok("math", "--help")
        for name in self.SUBCOMMANDS:
            self.assertRegex(out, rf"\n  {name} +\S.*\n", name)
        self.assertIn("x y z w", out)  # the conventions

    def test_each_subcommand_has_help(self):
        for name in self.SUBCOMMANDS:
            with self.subTest(name):
                out = self.ok("math", name, "--help")
                self.assertIn(f"rotsync math {name}", out)
                self.assertIn("--json", out)

    def test_short_help_flag(self):
        self.assertIn("Usage", self.ok("math", "-h"))

    def test_help_wins_over_missing_required_options(self):
        self.assertIn("--max-angle", self.ok("math", "towards", "--help"))

    def test_missing_subcommand_is_a_usage_error(self):
        self.assertIn("math", self.fails("subcommand"))
        err = self.fails("subcommand", "math")
        for name in self.SUBCOMMANDS:
            self.assertIn(name, err)

    def test_unknown_subcommand_and_option(self):
        self.fails("subcommand", "math", "frobnicate")
        self.fails("--bogus", "math", "angle", "--bogus", *words(0, 0, 0, 1) * 2)
        self.fails("--bogus", "--bogus")
        self.fails("frobnicate", "frobnicate")


class ConvertTest(CliTestCase):

    def test_axis_angle_degrees_to_quat(self):
        args = ["math", "convert", "--axis-angle", "1", "0", "0", "90",
                "--degrees", "--to", "quat"]
        self.assertQuat(self.human_quat(self.ok(*args)), QX90, HUMAN_TOL)
        doc = self.ok_json(*args)
        self.assertEqual(list(doc), ["quaternion"])
        self.assertEqual(list(doc["quaternion"]), ["x", "y", "z", "w"])
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)

    def test_axis_angle_radians_any_axis_length(self):
        axis = np.array([1.0, -2.0, 0.5])
        angle = 2.5
        ref = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis))
        doc = self.ok_json("math", "convert", "--axis-angle",
                           *words(*axis, angle), "--radians", "--to", "quat")
        self.assertQuat(doc["quaternion"], ref.as_quat(), JSON_TOL)

    def test_euler_to_quat_against_scipy_all_24_sequences(self):
        angles = [0.3, -0.7, 1.1]
        for seq in ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
                    "xyx", "xzx", "yxy", "yzy", "zxz", "zyz"]:
            for name in (seq, seq.upper()):
                with self.subTest(name):
                    ref = Rotation.from_euler(name, angles).as_quat()
                    doc = self.ok_json("math", "convert", "--euler", name,
                                       *words(*angles), "--radians", "--to",
                                       "quat")
                    self.assertQuat(doc["quaternion"], ref, JSON_TOL)

    def test_tutorial_euler_in_degrees(self):
        # The tutorial's EulerAngles(90, 45, 0), read in Unity's YXZ order.
        ref = Rotation.from_euler("YXZ", [90, 45, 0], degrees=True).as_quat()
        out = self.ok("math", "convert", "--euler", "YXZ", "90", "45", "0",
                      "--degrees", "--to", "quat")
        self.assertQuat(self.human_quat(out), ref, HUMAN_TOL)

    def test_intrinsic_equals_reversed_extrinsic(self):
        a = self.ok_json("math", "convert", "--euler", "YXZ", "10", "20",
                         "30", "--degrees", "--to", "quat")
        b = self.ok_json("math", "convert", "--euler", "zxy", "30", "20",
                         "10", "--degrees", "--to", "quat")
        self.assertQuat(a["quaternion"], [b["quaternion"][k] for k in "xyzw"],
                        JSON_TOL)

    def test_quat_to_euler_against_scipy(self):
        rots = random_rotations(2, seed=7)
        for seq in ["YXZ", "xyz", "ZYX", "zxz", "XYX", "yzy"]:
            for r in rots:
                with self.subTest(seq=seq, q=r.as_quat()):
                    doc = self.ok_json("math", "convert", "--quat",
                                       *words(*r.as_quat()),
                                       "--to", "euler:" + seq)
                    e = doc["euler"]
                    self.assertEqual(e["sequence"], seq)
                    self.assertEqual(e["unit"], "radians")
                    self.assertFalse(e["gimbal_lock"])
                    ref = r.as_euler(seq)
                    self.assertLess(np.abs(wrapped(np.array(e["angles"]) -
                                                   ref)).max(), 1e-9)
                    back = Rotation.from_euler(seq, e["angles"])
                    self.assertLess((back.inv() * r).magnitude(), 1e-12)

    def test_quat_to_euler_human_degrees(self):
        q = Rotation.from_euler("YXZ", [30, -20, 70], degrees=True).as_quat()
        out = self.ok("math", "convert", "--quat", *words(*q), "--to",
                      "euler:YXZ", "--degrees")
        self.assertTrue(out.startswith("euler YXZ (intrinsic, degrees): "),
                        out)
        self.assertVec(after_colon(out.splitlines()[0]), [30, -20, 70],
                       HUMAN_TOL)
        self.assertNotIn("gimbal", out)

    def test_gimbal_lock_is_reported_and_gives_back_the_rotation(self):
        # YXZ with the middle (X) angle at +90 degrees: Y and Z coincide.
        ref = Rotation.from_euler("YXZ", [20, 90, 30], degrees=True)
        args = ["math", "convert", "--quat", *words(*ref.as_quat()), "--to",
                "euler:YXZ", "--degrees"]
        out = self.ok(*args)
        self.assertIn("gimbal lock", out)
        e = self.ok_json(*args)["euler"]
        self.assertTrue(e["gimbal_lock"])
        self.assertAlmostEqual(e["angles"][1], 90, delta=1e-6)
        self.assertEqual(e["angles"][2], 0)
        back = Rotation.from_euler("YXZ", e["angles"], degrees=True)
        self.assertLess((back.inv() * ref).magnitude(), 1e-9)

    def test_quat_to_axis_angle(self):
        r = Rotation.from_rotvec([0.2, -1.0, 0.4])
        ref_angle = np.linalg.norm(r.as_rotvec())
        ref_axis = r.as_rotvec() / ref_angle
        doc = self.ok_json("math", "convert", "--quat", *words(*r.as_quat()),
                           "--to", "axis-angle")
        self.assertAlmostEqual(doc["axis_angle"]["angle"], ref_angle,
                               delta=JSON_TOL)
        self.assertEqual(doc["axis_angle"]["unit"], "radians")
        self.assertVec(doc["axis_angle"]["axis"], ref_axis, JSON_TOL)
        out = self.ok("math", "convert", "--quat", *words(*QX90), "--to",
                      "axis-angle", "--degrees")
        self.assertTrue(out.startswith("axis-angle (ax ay az angle, degrees)"))
        self.assertVec(after_colon(out), [1, 0, 0, 90], HUMAN_TOL)

    def test_quat_to_matrix_row_major(self):
        r = random_rotations(1, seed=3)[0]
        ref = r.as_matrix()  # rows
        doc = self.ok_json("math", "convert", "--quat", *words(*r.as_quat()),
                           "--to", "matrix")
        self.assertVec(doc["matrix"], ref, JSON_TOL)
        out = self.ok("math", "convert", "--quat", *words(*QX90), "--to",
                      "matrix")
        rows = [[float(v) for v in l.split()] for l in out.splitlines()[1:]]
        # 90 degrees about X: y -> z, z -> -y.
        self.assertVec(rows, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], HUMAN_TOL)

    def test_quat_to_mat4(self):
        r = random_rotations(1, seed=4)[0]
        doc = self.ok_json("math", "convert", "--quat", *words(*r.as_quat()),
                           "--to", "mat4")
        m = np.array(doc["matrix"])
        self.assertEqual(m.shape, (4, 4))
        self.assertVec(m[:3, :3], r.as_matrix(), JSON_TOL)
        self.assertVec(m[3], [0, 0, 0, 1], 0)
        self.assertVec(m[:3, 3], [0, 0, 0], 0)
        out = self.ok("math", "convert", "--quat", *words(*QY90), "--to",
                      "mat4")
        self.assertEqual(len(out.splitlines()), 5)

    def test_matrix_input_row_major(self):
        r = random_rotations(1, seed=5)[0]
        doc = self.ok_json("math", "convert", "--matrix",
                           *words(*r.as_matrix().ravel()), "--to", "quat")
        self.assertQuat(doc["quaternion"], r.as_quat(), 1e-12)
        # A matrix printed with 4 decimals is still accepted.
        m4 = np.round(r.as_matrix(), 4)
        doc = self.ok_json("math", "convert", "--matrix",
                           *words(*m4.ravel()), "--to", "quat")
        self.assertQuat(doc["quaternion"], r.as_quat(), 1e-3)
        # Known: the rows of 90 degrees about X.
        doc = self.ok_json("math", "convert", "--matrix", "1", "0", "0", "0",
                           "0", "-1", "0", "1", "0", "--to", "quat")
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)

    def test_round_trip_through_every_form(self):
        q = random_rotations(1, seed=11)[0].as_quat()
        aa = self.ok_json("math", "convert", "--quat", *words(*q), "--to",
                          "axis-angle", "--degrees")["axis_angle"]
        back = self.ok_json("math", "convert", "--axis-angle",
                            *words(*aa["axis"], aa["angle"]), "--degrees",
                            "--to", "quat")
        self.assertQuat(back["quaternion"], q, 1e-12)

    def test_non_canonical_and_rounded_quaternions(self):
        # -q is the same orientation, printed with w >= 0; the tutorial's
        # [0.7, 0, 0, 0.7] (norm 0.99) is within tolerance and normalised.
        doc = self.ok_json("math", "convert", "--quat", *words(*-QX90), "--to",
                           "quat")
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)
        doc = self.ok_json("math", "convert", "--quat", "0.7", "0", "0", "0.7",
                           "--to", "quat")
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)

    def test_argument_orders(self):
        for args in (["--to", "quat", "--quat", "0", "0", "0", "1"],
                     ["--json", "--quat", "0", "0", "0", "1", "--to", "quat"],
                     ["--quat", "0", "0", "0", "1", "--to=quat"],
                     ["--degrees", "--axis-angle", "0", "0", "-1", "-90",
                      "--to", "quat"]):
            with self.subTest(args):
                rc, out, err = run("math", "convert", *args)
                self.assertEqual(rc, 0, err)

    def test_negative_numbers_without_leading_zero(self):
        # -.5 reads as -0.5 (CLI11 alone would take it for an option).
        a = self.ok_json("math", "convert", "--axis-angle", "1", "-.5", "0",
                         "-.25", "--radians", "--to", "quat")
        ref = Rotation.from_rotvec(-0.25 * np.array([1, -0.5, 0]) /
                                   math.sqrt(1.25)).as_quat()
        self.assertQuat(a["quaternion"], ref, JSON_TOL)

    def test_errors(self):
        q = ["0", "0", "0", "1"]
        rad = ["--radians", "--to", "quat"]
        cases = [
            ("--quat", ["--quat", "1", "2", "3", "4", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "1", "1", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "zero", "1", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "nan", "1", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "inf", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "0", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "1e999", "--to", "quat"]),
            ("--quat", ["--quat", "0", "0", "0", "1.5x", "--to", "quat"]),
            ("--quat", ["--quat", *q, "--quat", *q, "--to", "quat"]),
            ("--to", ["--quat", *q]),
            ("--to", ["--quat", *q, "--to", "euler:XXY"]),
            ("--to", ["--quat", *q, "--to", "euler:ABC"]),
            ("--to", ["--quat", *q, "--to", "euler"]),
            ("--to", ["--quat", *q, "--to", "rotvec"]),
            ("--euler", ["--euler", "XYX", "1", "2", *rad]),
            ("--euler", ["--euler", "XXY", "1", "2", "3", *rad]),
            ("--euler", ["--euler", "XyZ", "1", "2", "3", *rad]),
            ("--euler", ["--euler", "XYZW", "1", "2", "3", *rad]),
            ("--euler", ["--euler", "XYZ", "1", "inf", "3", *rad]),
            ("--euler", ["--euler", "XYZ", "1", "two", "3", *rad]),
            ("--axis-angle", ["--axis-angle", "0", "0", "0", "1", *rad]),
            ("--axis-angle", ["--axis-angle", "1", "0", "0", "nan", *rad]),
            ("--axis-angle", ["--axis-angle", "1", "0", "0", *rad]),
            ("--matrix", ["--matrix", "1", "0", "0", "0", "1", "0", "0", "0",
                          "-1", "--to", "quat"]),
            ("--matrix", ["--matrix", "1", "0", "0", "0", "2", "0", "0", "0",
                          "1", "--to", "quat"]),
            ("--matrix", ["--matrix", "1", "0", "0", "0", "1", "0", "0", "0",
                          "--to", "quat"]),
            ("--matrix", ["--matrix", "1", "0", "0", "0", "1", "0", "0", "0",
                          "nan", "--to", "quat"]),
            ("exactly one input", ["--to", "quat"]),
            ("exactly one input", ["--quat", *q, "--euler", "XYZ", "0", "0",
                                   "0", "--to", "quat"]),
        ]
        for field, args in cases:
            with self.subTest(args):
                err = self.fails(field, "math", "convert", *args)
                self.assertTrue(err.startswith("rotsync math convert: "), err)

    def test_error_messages_name_the_value(self):
        err = self.fails("--quat", "math", "convert", "--quat", "1", "2", "3",
                         "4", "--to", "quat")
        self.assertIn("unit length", err)
        self.assertIn("x=1, y=2, z=3, w=4", err)
        err = self.fails("--quat", "math", "convert", "--quat", "0", "0",
                         "zero", "1", "--to", "quat")
        self.assertIn("'zero'", err)
        err = self.fails("--euler", "math", "convert", "--euler", "XXY", "1",
                         "2", "3", "--radians", "--to", "quat")
        self.assertIn("XXY", err)
        err = self.fails("--matrix", "math", "convert", "--matrix", "1", "0",
                         "0", "0", "1", "0", "0", "0", "-1", "--to", "quat")
        self.assertIn("reflection", err)


class ExplainTest(CliTestCase):

    def test_tutorial_example_reads_as_90_degrees_about_x(self):
        out = self.ok("math", "explain", "0.7", "0", "0", "0.7")
        self.assertIn("not 1", out)  # says it is not unit
        self.assertRegex(out, r"Rotation of 90 degrees")
        self.assertIn("+X axis", out)
        doc = self.ok_json("math", "explain", "0.7", "0", "0", "0.7",
                           "--degrees")
        self.assertAlmostEqual(doc["norm"], math.hypot(0.7, 0.7),
                               delta=JSON_TOL)
        self.assertFalse(doc["unit_length"])
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)
        self.assertAlmostEqual(doc["axis_angle"]["angle"], 90, delta=1e-9)
        self.assertEqual(doc["axis_angle"]["unit"], "degrees")
        self.assertVec(doc["axis_angle"]["axis"], [1, 0, 0], JSON_TOL)
        self.assertEqual(doc["nearest_axis"], "+X")
        self.assertAlmostEqual(doc["off_axis_angle"], 0, delta=1e-9)
        self.assertIn("90 degrees", doc["text"])

    def test_any_nonzero_quaternion(self):
        # (0, 0, 3, 4): norm 5, 2 atan2(3, 4) about +Z.
        doc = self.ok_json("math", "explain", "0", "0", "3", "4")
        self.assertAlmostEqual(doc["norm"], 5, delta=JSON_TOL)
        self.assertAlmostEqual(doc["axis_angle"]["angle"],
                               2 * math.atan2(3, 4), delta=JSON_TOL)
        self.assertEqual(doc["nearest_axis"], "+Z")
        # w < 0 is read as its negation.
        doc = self.ok_json("math", "explain", *words(0, -S, 0, -S))
        self.assertTrue(doc["unit_length"])
        self.assertQuat(doc["quaternion"], QY90, JSON_TOL)
        self.assertEqual(doc["nearest_axis"], "+Y")
        self.assertIn("w < 0", doc["text"])

    def test_off_axis_rotation(self):
        r = Rotation.from_rotvec(np.array([1, 0.1, 0]) * 0.5)
        doc = self.ok_json("math", "explain", *words(*r.as_quat()))
        self.assertEqual(doc["nearest_axis"], "+X")
        self.assertAlmostEqual(doc["off_axis_angle"], math.atan2(0.1, 1),
                               delta=1e-12)
        self.assertAlmostEqual(doc["axis_angle"]["angle"],
                               r.magnitude(), delta=JSON_TOL)
        self.assertIn("mostly about +X", self.ok("math", "explain",
                                                 *words(*r.as_quat())))

    def test_identity(self):
        self.assertIn("identity", self.ok("math", "explain", "0", "0", "0",
                                          "1"))

    def test_errors(self):
        for values in (["0", "0", "0", "0"], ["1", "0", "0"],
                       ["1", "0", "0", "0", "0"], ["1", "nan", "0", "0"],
                       ["1", "0", "0", "inf"], ["1", "x", "0", "0"],
                       ["1e-170", "0", "0", "1e-170"],
                       ["1e200", "0", "0", "1e200"]):
            with self.subTest(values):
                self.fails("quaternion", "math", "explain", *values)


class AngleTest(CliTestCase):

    def test_known_angle(self):
        out = self.ok("math", "angle", *words(*IDENTITY, *QX90), "--degrees")
        self.assertEqual(out.split()[0], "angle:")
        self.assertAlmostEqual(float(out.split()[1]), 90, delta=HUMAN_TOL)
        self.assertTrue(out.strip().endswith("degrees"))
        doc = self.ok_json("math", "angle", *words(*IDENTITY, *QX90))
        self.assertAlmostEqual(doc["angle"], math.pi / 2, delta=JSON_TOL)
        self.assertEqual(doc["unit"], "radians")

    def test_against_scipy(self):
        a, b = random_rotations(2, seed=21), random_rotations(2, seed=22)
        for ra, rb in zip(a, b):
            doc = self.ok_json("math", "angle", *words(*ra.as_quat(),
                                                       *rb.as_quat()))
            self.assertAlmostEqual(doc["angle"], (ra.inv() * rb).magnitude(),
                                   delta=1e-12)

    def test_sign_invariant_and_exact_for_tiny_angles(self):
        q = random_rotations(1, seed=23)[0]
        doc = self.ok_json("math", "angle", *words(*q.as_quat(),
                                                   *-q.as_quat()))
        self.assertAlmostEqual(doc["angle"], 0, delta=1e-15)
        tiny = 1e-8  # 2 acos(|dot|) would give 0 here
        qb = Rotation.from_rotvec([0, 0, tiny])
        doc = self.ok_json("math", "angle", *words(*IDENTITY, *qb.as_quat()))
        self.assertAlmostEqual(doc["angle"] / tiny, 1, delta=1e-9)

    def test_argument_orders(self):
        v = words(*IDENTITY, *QX90)
        for args in ([*v, "--json"], ["--json", *v], [*v[:4], "--json", *v[4:]],
                     ["--degrees", *v, "--json"], ["--", *v]):
            with self.subTest(args):
                rc, out, err = run("math", "angle", *args)
                self.assertEqual(rc, 0, err)

    def test_errors(self):
        self.fails("quaternions", "math", "angle", *words(*IDENTITY, 0, 0, 1))
        self.fails("quaternions", "math", "angle",
                   *words(*IDENTITY, *IDENTITY, 1))
        self.fails("a", "math", "angle", *words(0, 0, 0, 2, *IDENTITY))
        err = self.fails("b", "math", "angle", *words(*IDENTITY, 0, 0, 0, 0))
        self.assertIn("b: ", err)
        self.fails("b", "math", "angle", *words(*IDENTITY, 0, 0, "y", 1))


class SlerpTest(CliTestCase):

    def test_halfway_known(self):
        out = self.ok("math", "slerp", *words(*IDENTITY, *QX90, 0.5))
        ref = [math.sin(math.pi / 8), 0, 0, math.cos(math.pi / 8)]
        self.assertQuat(self.human_quat(out), ref, HUMAN_TOL)

    def test_against_scipy(self):
        rots = random_rotations(2, seed=31)
        ra, rb = rots[0], rots[1]
        slerp = Slerp([0, 1], rots)
        for t in (0.0, 0.3, 1.0):
            with self.subTest(t=t):
                doc = self.ok_json("math", "slerp", *words(*ra.as_quat(),
                                                           *rb.as_quat(), t))
                self.assertQuat(doc["quaternion"], slerp([t]).as_quat()[0],
                                1e-12)
                self.assertEqual(doc["t"], t)

    def test_shorter_arc_and_extrapolation(self):
        # b given as -b: the same path.
        doc = self.ok_json("math", "slerp", *words(*IDENTITY, *-QX90, 0.5))
        self.assertQuat(doc["quaternion"],
                        Rotation.from_rotvec([math.pi / 4, 0, 0]).as_quat(),
                        JSON_TOL)
        # t = 2 continues along the great circle: 180 degrees about X.
        doc = self.ok_json("math", "slerp", *words(*IDENTITY, *QX90, 2))
        self.assertQuat(doc["quaternion"], [1, 0, 0, 0], JSON_TOL)
        # b == -a: never a zero quaternion.
        doc = self.ok_json("math", "slerp", *words(*QX90, *-QX90, 0.5))
        self.assertQuat(doc["quaternion"], QX90, JSON_TOL)

    def test_errors(self):
        self.fails("t", "math", "slerp", *words(*IDENTITY, *QX90, "inf"))
        self.fails("t", "math", "slerp", *words(*IDENTITY, *QX90, "half"))
        self.fails("arguments", "math", "slerp", *words(*IDENTITY, *QX90))
        self.fails("a", "math", "slerp", *words(1, 1, 0, 0, *QX90, 0.5))


class BetweenTest(CliTestCase):

    def test_x_to_y_is_90_about_z(self):
        out = self.ok("math", "between", "--from", "1", "0", "0", "--to", "0",
                      "1", "0", "--degrees")
        self.assertQuat(self.human_quat(out), [0, 0, S, S], HUMAN_TOL)
        aa = [l for l in out.splitlines() if l.startswith("axis-angle")][0]
        self.assertVec(after_colon(aa), [0, 0, 1, 90], HUMAN_TOL)
        doc = self.ok_json("math", "between", "--from", "1", "0", "0", "--to",
                           "0", "1", "0")
        self.assertQuat(doc["quaternion"], [0, 0, S, S], JSON_TOL)
        self.assertAlmostEqual(doc["axis_angle"]["angle"], math.pi / 2,
                               delta=JSON_TOL)

    def check_between(self, u, v, tol=1e-12):
        doc = self.ok_json("math", "between", "--from", *words(*u), "--to",
                           *words(*v))
        q = Rotation.from_quat([doc["quaternion"][k] for k in "xyzw"])
        un, vn = np.array(u) / np.linalg.norm(u), np.array(v) / np.linalg.norm(v)
        self.assertVec(q.apply(un), vn, tol)
        # Shortest arc: the rotation angle is the angle between the vectors.
        angle = math.atan2(np.linalg.norm(np.cross(un, vn)), np.dot(un, vn))
        self.assertAlmostEqual(q.magnitude(), angle, delta=tol)

    def test_random_vectors(self):
        rng = np.random.default_rng(41)
        for _ in range(3):
            self.check_between(rng.normal(size=3) * 5, rng.normal(size=3))

    def test_nearly_and_exactly_opposite(self):
        for deg in (177.5, 179.0, 179.9, 179.9999):
            a = math.radians(deg)
            with self.subTest(deg=deg):
                self.check_between([1, 0, 0], [math.cos(a), math.sin(a), 0])
        doc = self.ok_json("math", "between", "--from", "0", "0", "1", "--to",
                           "0", "0", "-1")
        self.assertAlmostEqual(doc["axis_angle"]["angle"], math.pi,
                               delta=JSON_TOL)
        self.assertAlmostEqual(doc["axis_angle"]["axis"][2], 0,
                               delta=JSON_TOL)
        self.check_between([0, 0, 1], [0, 0, -1])

    def test_same_direction_is_identity(self):
        doc = self.ok_json("math", "between", "--from", "1", "2", "3", "--to",
                           "2", "4", "6")
        self.assertQuat(doc["quaternion"], IDENTITY, JSON_TOL)

    def test_errors(self):
        self.fails("--from", "math", "between", "--from", "0", "0", "0",
                   "--to", "1", "0", "0")
        self.fails("--to", "math", "between", "--from", "1", "0", "0",
                   "--to", "0", "nan", "0")
        self.fails("--to", "math", "between", "--from", "1", "0", "0",
                   "--to", "1", "0")
        self.fails("--to", "math", "between", "--from", "1", "0", "0")


class LookAtTest(CliTestCase):

    def look(self, *args):
        doc = self.ok_json("math", "look-at", *args)
        q = Rotation.from_quat([doc["quaternion"][k] for k in "xyzw"])
        return doc, q

    def check_frame(self, q, direction, up=(0, 1, 0), forward=(0, 0, 1)):
        d = np.array(direction, float) / np.linalg.norm(direction)
        self.assertVec(q.apply(forward), d, 1e-12)
        # +Y is up projected onto the plane perpendicular to the direction.
        u = np.array(up, float)
        u_proj = u - np.dot(u, d) * d
        self.assertVec(q.apply([0, 1, 0]), u_proj / np.linalg.norm(u_proj),
                       1e-12)

    def test_dir_along_x(self):
        out = self.ok("math", "look-at", "--dir", "1", "0", "0")
        self.assertQuat(self.human_quat(out), QY90, HUMAN_TOL)
        fwd = [l for l in out.splitlines() if "forward" in l][0]
        self.assertVec(after_colon(fwd), [1, 0, 0], HUMAN_TOL)
        doc, q = self.look("--dir", "1", "0", "0")
        self.assertEqual(doc["forward"], "+z")
        self.assertVec(doc["forward_world"], [1, 0, 0], JSON_TOL)
        self.assertVec(doc["up_world"], [0, 1, 0], JSON_TOL)
        self.assertFalse(doc["up_ignored"])

    def test_random_directions_and_behind_above_below(self):
        rng = np.random.default_rng(51)
        dirs = [rng.normal(size=3) for _ in range(3)]
        # The tutorial's failure band: behind (z < 0) and above or below.
        dirs += [[0, 1, -1], [0, -1, -1], [1e-9, 0.3, -1], [0, 0, -1]]
        for d in dirs:
            with self.subTest(d=d):
                _, q = self.look("--dir", *words(*d))
                self.check_frame(q, d)

    def test_custom_up(self):
        d, up = [1, 2, 3], [0, 0, 1]
        _, q = self.look("--dir", *words(*d), "--up", *words(*up))
        self.check_frame(q, d, up)

    def test_forward_minus_z(self):
        d = [1, -2, 0.5]
        for args in (["--forward", "-z"], ["--forward=-z"]):
            with self.subTest(args):
                doc, q = self.look("--dir", *words(*d), *args)
                self.assertEqual(doc["forward"], "-z")
                self.check_frame(q, d, forward=(0, 0, -1))

    def test_from_to_points(self):
        p, t = [1, 2, 3], [4, 0, -3]
        _, q = self.look("--from", *words(*p), "--to", *words(*t))
        self.check_frame(q, np.subtract(t, p))

    def test_parallel_up_falls_back_to_shortest_turn(self):
        doc, q = self.look("--dir", "0", "2", "0")
        self.assertTrue(doc["up_ignored"])
        self.assertVec(q.apply([0, 0, 1]), [0, 1, 0], 1e-12)
        # The shortest turn from +z to +y: 90 degrees about -X.
        self.assertQuat(doc["quaternion"], [-S, 0, 0, S], JSON_TOL)
        self.assertIn("note:", self.ok("math", "look-at", "--dir", "0", "2",
                                       "0"))

    def test_errors(self):
        cases = [
            ("--dir", ["--dir", "0", "0", "0"]),
            ("--dir", ["--dir", "1", "0"]),
            ("--up", ["--dir", "1", "0", "0", "--up", "0", "0", "0"]),
            ("--up", ["--dir", "1", "0", "0", "--up", "inf", "0", "0"]),
            ("--dir", ["--dir", "1", "0", "0", "--from", "0", "0", "0",
                       "--to", "1", "1", "1"]),
            ("--dir", []),
            ("--to", ["--from", "0", "0", "0"]),
            ("--from", ["--to", "0", "0", "0"]),
            ("--to", ["--from", "1", "1", "1", "--to", "1", "1", "1"]),
            ("--forward", ["--dir", "1", "0", "0", "--forward", "y"]),
        ]
        for field, args in cases:
            with self.subTest(args):
                self.fails(field, "math", "look-at", *args)


class TowardsTest(CliTestCase):

    def test_90_degrees_at_10_per_step(self):
        args = ["math", "towards", "--from", *words(*IDENTITY), "--to",
                *words(*QX90), "--max-angle", "10", "--degrees"]
        out = self.ok(*args)
        lines = out.splitlines()
        self.assertEqual(len(lines), 11)  # steps 0..9, then the summary
        for k, line in enumerate(lines[:10]):
            m = re.fullmatch(r"step (\d+): (\S+) (\S+) (\S+) (\S+)  "
                             r"remaining (\S+) degrees", line)
            self.assertIsNotNone(m, line)
            self.assertEqual(int(m.group(1)), k)
            ref = Rotation.from_rotvec([math.radians(10 * k), 0, 0]).as_quat()
            self.assertQuat([float(m.group(i)) for i in range(2, 6)], ref,
                            HUMAN_TOL)
            self.assertAlmostEqual(float(m.group(6)), 90 - 10 * k,
                                   delta=HUMAN_TOL)
        self.assertEqual(lines[10], "arrived at step 9")

        doc = self.ok_json(*args)
        self.assertEqual(doc["unit"], "degrees")
        self.assertEqual(doc["max_angle"], 10)
        self.assertAlmostEqual(doc["angle"], 90, delta=1e-12)
        self.assertEqual(doc["steps_to_arrive"], 9)
        self.assertTrue(doc["arrived"])
        traj = doc["trajectory"]
        self.assertEqual([s["step"] for s in traj], list(range(10)))
        # Arrival is exact: the target itself, and remaining 0.
        self.assertEqual([traj[-1]["quaternion"][k] for k in "xyzw"],
                         list(QX90))
        self.assertEqual(traj[-1]["remaining"], 0)

    def test_each_step_respects_the_limit_and_gets_closer(self):
        ra, rb = random_rotations(2, seed=61)
        max_angle = 0.07
        doc = self.ok_json("math", "towards", "--from", *words(*ra.as_quat()),
                           "--to", *words(*rb.as_quat()), "--max-angle",
                           repr(max_angle), "--radians")
        total = (ra.inv() * rb).magnitude()
        traj = doc["trajectory"]
        self.assertEqual(len(traj) - 1, math.ceil(total / max_angle))
        qs = Rotation.from_quat([[s["quaternion"][k] for k in "xyzw"]
                                 for s in traj])
        self.assertLess(quat_distance(qs[0].as_quat(), ra.as_quat()), 1e-12)
        steps = (qs[:-1].inv() * qs[1:]).magnitude()
        self.assertLessEqual(steps.max(), max_angle * (1 + 1e-12))
        remaining = (qs.inv() * rb).magnitude()
        np.testing.assert_allclose([s["remaining"] for s in traj], remaining,
                                   atol=1e-12)
        self.assertTrue(np.all(np.diff(remaining) < 0))
        # Closed form: after k steps, k * max_angle along the great arc.
        for k in (1, 5):
            ref = Slerp([0, 1], Rotation.concatenate([ra, rb]))(
                [k * max_angle / total])
            self.assertLess(quat_distance(qs[k].as_quat(),
                                          ref.as_quat()[0]), 1e-12)

    def test_minus_target_is_the_same(self):
        ra, rb = random_rotations(2, seed=62)
        a = self.ok("math", "towards", "--from", *words(*ra.as_quat()), "--to",
                    *words(*rb.as_quat()), "--max-angle", "0.3", "--radians",
                    "--json")
        b = self.ok("math", "towards", "--from", *words(*ra.as_quat()), "--to",
                    *words(*-rb.as_quat()), "--max-angle", "0.3", "--radians",
                    "--json")
        self.assertEqual(a, b)

    def test_steps_limit(self):
        args = ["math", "towards", "--from", *words(*IDENTITY), "--to",
                *words(*QX90), "--max-angle", "0.1", "--degrees", "--steps",
                "3"]
        out = self.ok(*args)
        self.assertEqual(len(out.splitlines()), 5)
        self.assertIn("not arrived after 3 steps", out)
        doc = self.ok_json(*args)
        self.assertFalse(doc["arrived"])
        self.assertEqual(len(doc["trajectory"]), 4)
        self.assertEqual(doc["steps_to_arrive"], 900)
        self.assertAlmostEqual(doc["trajectory"][3]["remaining"], 89.7,
                               delta=1e-9)
        # More steps than needed: stops at arrival.
        doc = self.ok_json("math", "towards", "--from", *words(*IDENTITY),
                           "--to", *words(*QX90), "--max-angle", "1",
                           "--radians", "--steps", "50")
        self.assertTrue(doc["arrived"])
        self.assertEqual(len(doc["trajectory"]), 3)  # 0, 1 rad, arrived

    def test_long_trajectories_need_steps(self):
        args = ["math", "towards", "--from", *words(*IDENTITY), "--to",
                *words(*QX90), "--degrees"]
        err = self.fails("--max-angle", *args, "--max-angle", "0.001")
        self.assertIn("90000", err)
        self.assertIn("--steps", err)
        self.fails("--max-angle", *args, "--max-angle", "0")
        doc = self.ok_json(*args, "--max-angle", "0", "--steps", "2")
        self.assertFalse(doc["arrived"])
        self.assertIsNone(doc["steps_to_arrive"])
        for s in doc["trajectory"]:
            self.assertEqual(s["quaternion"], {"x": 0, "y": 0, "z": 0, "w": 1})
        # 9000 steps are printed without --steps.
        doc = self.ok_json(*args, "--max-angle", "0.01")
        self.assertEqual(len(doc["trajectory"]), 9001)

    def test_already_there(self):
        doc = self.ok_json("math", "towards", "--from", *words(*QX90), "--to",
                           *words(*-QX90), "--max-angle", "0", "--radians")
        self.assertTrue(doc["arrived"])
        self.assertEqual(len(doc["trajectory"]), 1)

    def test_errors(self):
        base = ["math", "towards", "--from", *words(*IDENTITY), "--to",
                *words(*QX90), "--radians"]
        self.fails("--max-angle", *base, "--max-angle", "-1")
        self.fails("--max-angle", *base, "--max-angle", "-.5")
        self.fails("--max-angle", *base, "--max-angle", "nan")
        self.fails("--max-angle", *base, "--max-angle", "fast")
        self.fails("--max-angle", *base)
        self.fails("--steps", *base, "--max-angle", "0.1", "--steps", "-1")
        self.fails("--steps", *base, "--max-angle", "0.1", "--steps", "2.5")
        self.fails("--steps", *base, "--max-angle", "0.1", "--steps",
                   "100000000")
        self.fails("--from", "math", "towards", "--from", "0", "0", "0", "3",
                   "--to", *words(*QX90), "--max-angle", "1")
        self.fails("--to", "math", "towards", "--from", *words(*IDENTITY),
                   "--to", "0", "0", "0", "--max-angle", "1")


class UnitsTest(CliTestCase):
    """An angle read from the command line needs its unit (--degrees or
    --radians, not both); angles only printed are radians by default."""

    def refused(self, command, *args, message):
        rc, out, err = run("math", command, *args)
        self.assertEqual(rc, 2, f"{args}: rc {rc}, stdout {out!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err, f"rotsync math {command}: {message}\n")

    def test_angles_read_without_a_unit_are_refused(self):
        need = "needs a unit: add --degrees or --radians"
        for value in ("90", "0", "1.5"):
            with self.subTest(value):
                self.refused("convert", "--euler", "YXZ", value, "0", "0",
                             "--to", "quat", message=f"--euler {need}")
                self.refused("convert", "--axis-angle", "1", "0", "0", value,
                             "--to", "quat", message=f"--axis-angle {need}")
                self.refused("convert", "--axis-angle", "1", "0", "0", value,
                             "--to", "axis-angle",
                             message=f"--axis-angle {need}")
                self.refused("towards", "--from", *words(*IDENTITY), "--to",
                             *words(*QX90), "--max-angle", value,
                             message=f"--max-angle {need}")

    def test_both_units_are_refused(self):
        both = "give --degrees or --radians, not both"
        q = words(*QX90)
        self.refused("convert", "--euler", "YXZ", "90", "0", "0", "--degrees",
                     "--radians", "--to", "quat", message=both)
        self.refused("convert", "--quat", *q, "--to", "axis-angle",
                     "--degrees", "--radians", message=both)
        self.refused("towards", "--from", *words(*IDENTITY), "--to", *q,
                     "--max-angle", "1", "--radians", "--degrees",
                     message=both)
        self.refused("angle", *words(*IDENTITY), *q, "--degrees", "--radians",
                     message=both)
        self.refused("between", "--from", "1", "0", "0", "--to", "0", "1",
                     "0", "--degrees", "--radians", message=both)
        self.refused("explain", *q, "--degrees", "--radians", message=both)
        self.refused("explain", *q, "--degrees", "--radians", "--json",
                     message=both)

    def test_each_unit_reads_as_said(self):
        for unit, flag in (("degrees", "--degrees"), ("radians", "--radians")):
            with self.subTest(unit):
                deg = unit == "degrees"
                ref = Rotation.from_euler("YXZ", [90, 0, 0], degrees=deg)
                doc = self.ok_json("math", "convert", "--euler", "YXZ", "90",
                                   "0", "0", flag, "--to", "quat")
                self.assertQuat(doc["quaternion"], ref.as_quat(), JSON_TOL)
                ref = Rotation.from_rotvec(
                    [math.radians(90) if deg else 90.0, 0, 0])
                doc = self.ok_json("math", "convert", "--axis-angle", "1",
                                   "0", "0", "90", flag, "--to", "quat")
                self.assertQuat(doc["quaternion"], ref.as_quat(), JSON_TOL)
                doc = self.ok_json("math", "towards", "--from",
                                   *words(*IDENTITY), "--to", *words(*QX90),
                                   "--max-angle", "45" if deg else "0.8",
                                   flag)
                self.assertEqual(doc["unit"], unit)
                self.assertEqual(doc["steps_to_arrive"], 2)

    def test_printed_angles_default_to_radians(self):
        q = words(*QX90)
        for command, args in (
                ("convert", ["--quat", *q, "--to", "euler:YXZ"]),
                ("convert", ["--quat", *q, "--to", "axis-angle"]),
                ("convert", ["--matrix", "1", "0", "0", "0", "0", "-1", "0",
                             "1", "0", "--to", "axis-angle"]),
                ("angle", [*words(*IDENTITY), *q]),
                ("between", ["--from", "0", "1", "0", "--to", "0", "0", "1"]),
                ("explain", [*q])):
            with self.subTest(command=command, args=args):
                default = self.ok_json("math", command, *args)
                self.assertEqual(default,
                                 self.ok_json("math", command, *args,
                                              "--radians"))
                self.assertNotEqual(default,
                                    self.ok_json("math", command, *args,
                                                 "--degrees"))

    def test_help_says_so(self):
        for command in ("convert", "towards", "angle", "between", "explain"):
            with self.subTest(command):
                out = self.ok("math", command, "--help")
                self.assertIn("--radians", out)
                self.assertIn("--degrees", out)
                self.assertIn("needs its unit", out)


class RotateTest(CliTestCase):

    def test_known(self):
        out = self.ok("math", "rotate", "--quat", *words(*QX90), "--point",
                      "0", "1", "0")
        self.assertTrue(out.startswith("point: "))
        self.assertVec(after_colon(out), [0, 0, 1], HUMAN_TOL)

    def test_against_scipy_with_and_without_pivot(self):
        r = random_rotations(1, seed=71)[0]
        p, c = np.array([1.5, -2, 7]), np.array([10, 0, -1])
        doc = self.ok_json("math", "rotate", "--quat", *words(*r.as_quat()),
                           "--point", *words(*p))
        self.assertVec(doc["point"], r.apply(p), 1e-12)
        doc = self.ok_json("math", "rotate", "--quat", *words(*r.as_quat()),
                           "--point", *words(*p), "--pivot", *words(*c))
        self.assertVec(doc["point"], c + r.apply(p - c), 1e-12)

    def test_errors(self):
        q = words(*QX90)
        self.fails("--quat", "math", "rotate", "--quat", "1", "1", "1", "1",
                   "--point", "1", "0", "0")
        self.fails("--point", "math", "rotate", "--quat", *q, "--point", "1",
                   "nan", "0")
        self.fails("--point", "math", "rotate", "--quat", *q)
        self.fails("--pivot", "math", "rotate", "--quat", *q, "--point", "1",
                   "0", "0", "--pivot", "1", "0")
        self.fails("--point", "math", "rotate", "--quat", *words(*IDENTITY),
                   "--point", "1e308", "0", "0", "--pivot", "-1e308", "0", "0")


class ComposeTest(CliTestCase):

    def test_first_is_applied_first(self):
        out = self.ok("math", "compose", *words(*QX90, *QY90))
        # 90 about X, then 90 about Y: qy * qx.
        ref = (Rotation.from_quat(QY90) * Rotation.from_quat(QX90)).as_quat()
        self.assertQuat(self.human_quat(out), ref, HUMAN_TOL)
        # Check the order on a point: X first takes +y to +z, then Y takes
        # +z to +x.
        doc = self.ok_json("math", "compose", *words(*QX90, *QY90))
        p = self.ok_json("math", "rotate", "--quat",
                         *words(*[doc["quaternion"][k] for k in "xyzw"]),
                         "--point", "0", "1", "0")
        self.assertVec(p["point"], [1, 0, 0], 1e-12)

    def test_against_scipy(self):
        ra, rb = random_rotations(2, seed=81)
        doc = self.ok_json("math", "compose", *words(*ra.as_quat(),
                                                     *rb.as_quat()))
        self.assertQuat(doc["quaternion"], (rb * ra).as_quat(), 1e-12)

    def test_errors(self):
        self.fails("quaternions", "math", "compose", *words(*QX90))
        self.fails("first", "math", "compose", *words(0, 0, 0, 0, *QX90))
        self.fails("second", "math", "compose", *words(*QX90, 1, 1, 1, 1))


if __name__ == "__main__":
    unittest.main()
