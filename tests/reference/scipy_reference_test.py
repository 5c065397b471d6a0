#!/usr/bin/python3
"""rotsync::math against scipy.spatial.transform.Rotation.

An independent-reference test: every expected value is computed by scipy
(Debian's python3-scipy 1.10.1) at run time from the same inputs that are sent
to rotsync, through math_oracle (see the protocol in math_oracle.cc). The
only literal expectations are true known values (the identity, an angle of
pi, a third Euler angle of zero at gimbal lock as rotsync documents).

Orientations are compared by the 3D angle 2 atan2(|v|, |w|) of conj(a) * b,
which does not care about the sign of a quaternion; never by components.

Usage: scipy_reference_test.py --oracle PATH/TO/math_oracle [unittest args]
"""

import math
import subprocess
import sys
import threading
import unittest
import warnings

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

TOL = 1e-6  # radians: the largest error accepted against scipy
PI = math.pi

ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
          "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
SEQUENCES = ORDERS + tuple(o.upper() for o in ORDERS)  # extrinsic, intrinsic

ORACLE_PATH = None
ORACLE = None


# --------------------------------------------------------------------------
# The oracle process


class OracleError(AssertionError):
    """The oracle did not understand a request: a mistake of this harness."""


class Answer:
    def __init__(self, request, line):
        self.request = request
        self.line = line
        if line.startswith("bad "):
            raise OracleError(f"oracle rejected {request!r}: {line}")
        self.ok = line.startswith("ok")
        self.is_error = line.startswith("error ")
        if not (self.ok or self.is_error):
            raise OracleError(f"unexpected answer to {request!r}: {line!r}")
        self.values = (np.array([float(t) for t in line.split()[1:]])
                       if self.ok else None)
        # "error <field>: <message>"
        self.field = line[6:].split(":", 1)[0] if self.is_error else None


class Oracle:
    """One math_oracle process for the whole run; requests go in batches."""

    def __init__(self, path):
        self.proc = subprocess.Popen(
            [path], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            text=True, bufsize=1 << 16)
        self.requests = 0

    def ask(self, requests):
        data = "".join(r + "\n" for r in requests)

        def write():  # in a thread, so that a full pipe cannot deadlock us
            self.proc.stdin.write(data)
            self.proc.stdin.flush()

        writer = threading.Thread(target=write)
        writer.start()
        lines = []
        for r in requests:
            line = self.proc.stdout.readline()
            if not line:
                raise OracleError(f"oracle exited (code {self.proc.poll()}) "
                                  f"before answering {r!r}")
            lines.append(line.rstrip("\n"))
        writer.join()
        self.requests += len(requests)
        return [Answer(r, a) for r, a in zip(requests, lines)]

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=10)
        self.proc.stdout.close()


def setUpModule():
    global ORACLE
    ORACLE = Oracle(ORACLE_PATH)


def tearDownModule():
    ORACLE.close()
    print(f"\n{ORACLE.requests} requests answered by math_oracle",
          file=sys.stderr)


def fmt(x):
    return repr(float(x))  # shortest form that reads back exactly; nan, inf


def request(op, *args):
    """request("slerp", q1, q2, t): arrays are flattened onto the line."""
    parts = [op]
    for a in args:
        if isinstance(a, str):
            parts.append(a)
        else:
            parts.extend(fmt(x) for x in np.ravel(a))
    return " ".join(parts)


# --------------------------------------------------------------------------
# Quaternion helpers (x, y, z, w), numpy only


def qmul(a, b):
    """Hamilton product a * b of (..., 4) arrays in x, y, z, w order."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def qconj(q):
    q = np.array(q, float)
    q[..., :3] *= -1
    return q


def qangle(a, b):
    """3D rotation angle between orientations a and b (sign invariant)."""
    d = qmul(qconj(a), b)
    return 2 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1),
                          np.abs(d[..., 3]))


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_quats(rng, n):
    return unit(rng.normal(size=(n, 4)))  # uniform on S^3, both signs of w


def random_units(rng, n):
    return unit(rng.normal(size=(n, 3)))


def vec_angle(a, b):
    """Angle between the directions of a and b, accurate at 0 and pi."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1),
                      np.sum(np.asarray(a) * np.asarray(b), axis=-1))


def wrapped(d):
    """|d| taken modulo 2 pi, in [0, pi]."""
    return np.abs(np.arctan2(np.sin(d), np.cos(d)))


def perpendicular(rng, v):
    """Random unit vectors perpendicular to each unit row of v."""
    r = rng.normal(size=np.shape(v))
    r -= np.sum(r * v, axis=-1, keepdims=True) * v
    return unit(r)


def scipy_min_rotation(frm, to, normal):
    """scipy's shortest-arc rotation taking frm to to (rows), given a unit
    normal to both: align_vectors of two pairs (1.10's single-pair answer is
    not the minimal rotation). Returns quaternions (n, 4)."""
    out = []
    for f, t, n in zip(unit(frm), unit(to), normal):
        rot, _ = Rotation.align_vectors([t, n], [f, n])
        out.append(rot.as_quat())
    return np.array(out).reshape(-1, 4)


def scipy_look_at(direction, up, forward):
    """scipy's orientation taking `forward` to direction and +Y to up
    projected perpendicular to direction."""
    out = []
    for d, u in zip(unit(direction), up):
        u_perp = unit(u - np.dot(u, d) * d)
        rot, _ = Rotation.align_vectors([d, u_perp], [forward, [0, 1, 0]])
        out.append(rot.as_quat())
    return np.array(out).reshape(-1, 4)


AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0],
                 [0, 0, 1], [0, 0, -1]], float)


def edge_quats():
    """Identity, half turns, quarter turns and tiny turns about the world
    axes and some diagonals, each with both signs."""
    axes = np.vstack([AXES, unit([[1, 1, 0], [1, 0, 1], [0, 1, 1],
                                  [1, 1, 1], [-1, 2, 3]])])
    rotvecs = [np.zeros(3)]
    for ax in axes:
        for angle in (PI, PI / 2, -PI / 2, 1e-9, 2 * PI / 3, PI - 1e-9):
            rotvecs.append(ax * angle)
    q = Rotation.from_rotvec(rotvecs).as_quat()
    return np.vstack([q, -q])


# --------------------------------------------------------------------------


class ReferenceCase(unittest.TestCase):
    """Helpers shared by the tests."""

    def ask(self, requests):
        return ORACLE.ask(requests)

    def ask_values(self, requests, width):
        """Answers that must all be ok, as an (n, width) array."""
        answers = self.ask(requests)
        for a in answers:
            if not a.ok or len(a.values) != width:
                self.fail(f"expected {width} numbers for {a.request!r}, "
                          f"got {a.line!r}")
        return np.array([a.values for a in answers]).reshape(-1, width)

    def assert_within(self, err, tol, requests, got, expected, what):
        """Every err <= tol (NaN fails); reports the worst case."""
        err = np.asarray(err, float).reshape(-1)
        self.assertGreater(err.size, 0, f"{what}: no cases checked")
        bad = np.where(np.isnan(err), np.inf, err)
        i = int(np.argmax(bad))
        if bad[i] > tol:
            n_bad = int(np.sum(bad > tol))
            self.fail(f"{what}: {n_bad} of {err.size} cases off by more "
                      f"than {tol:g}; worst {err[i]!r} for\n"
                      f"  request:  {requests[i]}\n"
                      f"  rotsync:  {np.asarray(got)[i].tolist()}\n"
                      f"  scipy:    {np.asarray(expected)[i].tolist()}")

    def assert_unit(self, q, requests, what):
        err = np.abs(np.linalg.norm(q, axis=-1) - 1)
        self.assert_within(err, 1e-12, requests, q, np.ones(len(q)),
                           f"{what}: unit norm")

    def assert_canonical(self, q, requests, what):
        # w >= 0 (the "canonical" results of the API)
        self.assert_within(np.maximum(-q[:, 3], 0), 0.0, requests, q,
                           np.abs(q), f"{what}: canonical (w >= 0)")

    def assert_same_orientation(self, got, expected, requests, what,
                                tol=TOL):
        self.assert_unit(got, requests, what)
        self.assert_within(qangle(got, expected), tol, requests, got,
                           expected, what)

    def assert_errors(self, requests, fields):
        for a, field in zip(self.ask(requests), fields):
            with self.subTest(request=a.request):
                self.assertTrue(a.is_error, f"{a.request!r} gave {a.line!r}, "
                                            "expected an error")
                self.assertEqual(a.field, field, a.line)
                self.assertGreater(len(a.line), len("error " + field + ": "),
                                   "the error has no message")


# --------------------------------------------------------------------------


def middle_limits(seq):
    return (0.0, PI) if seq[0].lower() == seq[2].lower() else (-PI / 2,
                                                               PI / 2)


def scipy_euler(seq, quats):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Gimbal lock detected")
        return Rotation.from_quat(quats).as_euler(seq)


class EulerTest(ReferenceCase):

    def check_from_euler(self, angles_by_seq, what):
        reqs, expected = [], []
        for seq, angles in angles_by_seq.items():
            reqs += [request("from_euler", seq, a) for a in angles]
            expected.append(Rotation.from_euler(seq, angles).as_quat())
        got = self.ask_values(reqs, 4)
        expected = np.vstack(expected)
        self.assert_same_orientation(got, expected, reqs, what)
        self.assert_canonical(got, reqs, what)

    def test_from_euler_random_all_24_sequences(self):
        rng = np.random.default_rng(101)
        self.check_from_euler(
            {s: rng.uniform(-2 * PI, 2 * PI, size=(1000, 3))
             for s in SEQUENCES}, "from_euler random")

    def test_from_euler_edge_angles(self):
        special = [0.0, 1e-9, -1e-9, 1.0, PI / 2, -PI / 2, PI, -PI,
                   PI - 1e-9, 3 * PI / 2, 2 * PI]
        grid = np.array(np.meshgrid(special, special, special)).reshape(3, -1).T
        self.check_from_euler({s: grid for s in SEQUENCES},
                              "from_euler edge angles")

    def check_to_euler(self, quats, what):
        """to_euler of quats (and of -quats) in every sequence against
        scipy. Away from gimbal lock the angles are compared directly;
        close to it only the rotation they give back, and the flag where the
        distance to the limit is clearly inside or outside the tolerance."""
        quats = np.vstack([quats, -quats])
        reqs = []
        for seq in SEQUENCES:
            reqs += [request("to_euler", seq, q) for q in quats]
        got = self.ask_values(reqs, 4)
        n = len(quats)
        counts = {"direct": 0, "locked": 0}
        for k, seq in enumerate(SEQUENCES):
            g = got[k * n:(k + 1) * n]
            r = reqs[k * n:(k + 1) * n]
            angles, lock = g[:, :3], g[:, 3]
            exp = scipy_euler(seq, quats)
            lo, hi = middle_limits(seq)
            # Documented ranges.
            self.assertTrue(np.all((angles[:, [0, 2]] > -PI) &
                                   (angles[:, [0, 2]] <= PI)),
                            f"{seq}: first/third angle outside (-pi, pi]")
            self.assertTrue(np.all((angles[:, 1] >= lo) & (angles[:, 1] <= hi)),
                            f"{seq}: middle angle outside [{lo}, {hi}]")
            self.assertTrue(np.all((lock == 0) | (lock == 1)))
            # The angles always give back the rotation (scipy's from_euler).
            back = Rotation.from_euler(seq, angles).as_quat()
            self.assert_within(qangle(back, quats), TOL, r, back, quats,
                               f"{what} {seq}: round trip")
            dist = np.minimum(np.abs(exp[:, 1] - lo), np.abs(exp[:, 1] - hi))
            far = dist > 1e-3
            counts["direct"] += int(np.sum(far))
            if np.any(far):
                err = np.maximum.reduce([
                    wrapped(angles[far, 0] - exp[far, 0]),
                    np.abs(angles[far, 1] - exp[far, 1]),
                    wrapped(angles[far, 2] - exp[far, 2])])
                self.assert_within(err, TOL, np.array(r)[far], angles[far],
                                   exp[far], f"{what} {seq}: angles")
                self.assert_within(lock[far], 0, np.array(r)[far], g[far],
                                   exp[far], f"{what} {seq}: no gimbal lock")
            # scipy 1.10's middle angle (arccos of a matrix element) is off
            # by up to ~1.5e-8 at the limit itself.
            near = dist <= 3e-8
            counts["locked"] += int(np.sum(near))
            if np.any(near):
                self.assert_within(1 - lock[near], 0, np.array(r)[near],
                                   g[near], exp[near],
                                   f"{what} {seq}: gimbal lock flagged")
                self.assert_within(np.abs(angles[near, 2]), 0,
                                   np.array(r)[near], g[near], exp[near],
                                   f"{what} {seq}: third angle zero at lock")
        return counts

    def test_to_euler_random_all_24_sequences(self):
        rng = np.random.default_rng(102)
        counts = self.check_to_euler(random_quats(rng, 1000), "to_euler")
        self.assertGreater(counts["direct"], 24 * 1900)

    def test_to_euler_edge_quaternions(self):
        counts = self.check_to_euler(edge_quats(), "to_euler edge")
        # Identity and the half turns about the sequence axes are locks.
        self.assertGreater(counts["locked"], 24 * 2)
        self.assertGreater(counts["direct"], 24 * 2)

    def test_to_euler_gimbal_lock_every_sequence(self):
        """Middle angle at its limit (exactly, or within the documented
        tolerance of 1e-7 rad) must be flagged, with the third angle zero;
        a little further away must not. Either way the angles give back the
        rotation, and the middle angle is scipy's."""
        rng = np.random.default_rng(104)
        locked = [0.0, 1e-12, 1e-9, 1e-8, 5e-8]
        free = [2e-7, 1e-6, 1e-5, 1e-4, 1e-3]
        per_case = 20
        reqs, quats, expect_lock, seqs = [], [], [], []
        for seq in SEQUENCES:
            for limit, inward in zip(middle_limits(seq), (1.0, -1.0)):
                for delta in locked + free:
                    # Inside the range and, beyond the limit, outside it.
                    for side in ((1.0, -1.0) if delta else (1.0,)):
                        a = rng.uniform(-PI, PI, size=(per_case, 3))
                        a[:, 1] = limit + side * inward * delta
                        q = Rotation.from_euler(seq, a).as_quat()
                        reqs += [request("to_euler", seq, x) for x in q]
                        quats.append(q)
                        expect_lock += [delta in locked] * per_case
                        seqs += [seq] * per_case
        got = self.ask_values(reqs, 4)
        quats = np.vstack(quats)
        expect_lock = np.array(expect_lock)
        seqs = np.array(seqs)
        reqs = np.array(reqs)
        for seq in SEQUENCES:
            m = seqs == seq
            g, q, r, el = got[m], quats[m], reqs[m], expect_lock[m]
            angles, lock = g[:, :3], g[:, 3]
            back = Rotation.from_euler(seq, angles).as_quat()
            self.assert_within(qangle(back, q), TOL, r, back, q,
                               f"gimbal {seq}: angles give back the rotation")
            self.assert_within(np.abs(lock - el), 0, r, g, el,
                               f"gimbal {seq}: gimbal_lock flag")
            self.assert_within(np.abs(angles[el, 2]), 0, r[el], g[el],
                               np.zeros((int(np.sum(el)), 4)),
                               f"gimbal {seq}: third angle zero at lock")
            exp = scipy_euler(seq, q)
            self.assert_within(np.abs(angles[:, 1] - exp[:, 1]), TOL, r, g,
                               exp, f"gimbal {seq}: middle angle")

    def test_euler_errors(self):
        reqs, fields = [], []
        for seq in ("xxy", "XYY", "xYz", "xy", "xyzx", "abc", "XyZ", "zzz"):
            reqs.append(request("from_euler", seq, [0.1, 0.2, 0.3]))
            fields.append("sequence")
        for bad in (math.nan, math.inf, -math.inf):
            for i in range(3):
                a = [0.1, 0.2, 0.3]
                a[i] = bad
                for seq in ("xyz", "ZXZ"):
                    reqs.append(request("from_euler", seq, a))
                    fields.append("angles")
        self.assert_errors(reqs, fields)


# --------------------------------------------------------------------------


class AxisAngleTest(ReferenceCase):

    def test_from_axis_angle_random(self):
        rng = np.random.default_rng(201)
        n = 2000
        axes = random_units(rng, n) * 10 ** rng.uniform(-3, 3, size=(n, 1))
        angles = rng.uniform(-4 * PI, 4 * PI, size=n)
        angles[:200] = rng.uniform(-1e-8, 1e-8, size=200)
        reqs = [request("from_axis_angle", a, t) for a, t in zip(axes, angles)]
        got = self.ask_values(reqs, 4)
        exp = Rotation.from_rotvec(unit(axes) * angles[:, None]).as_quat()
        self.assert_same_orientation(got, exp, reqs, "from_axis_angle")
        self.assert_canonical(got, reqs, "from_axis_angle")

    def test_from_axis_angle_edges(self):
        axes = np.vstack([AXES, unit([[1, 1, 1], [1e-6, 1, 0]]),
                          [[3, 0, 0], [0, 1e-6, 0], [1e-11, 0, 0]]])
        angles = [0.0, 1e-9, -1e-9, 1e-12, PI / 2, PI, -PI, 2 * PI,
                  PI - 1e-9, 3 * PI, 1e6]
        cases = [(a, t) for a in axes for t in angles]
        reqs = [request("from_axis_angle", a, t) for a, t in cases]
        got = self.ask_values(reqs, 4)
        exp = Rotation.from_rotvec([unit(a) * t for a, t in cases]).as_quat()
        self.assert_same_orientation(got, exp, reqs, "from_axis_angle edges")
        # Tiny angles keep their full relative precision.
        tiny = np.array([0 < abs(t) < 1e-6 for _, t in cases])
        self.assert_within(qangle(got[tiny], exp[tiny]), 1e-18,
                           np.array(reqs)[tiny], got[tiny], exp[tiny],
                           "from_axis_angle tiny angles, absolute")

    def test_from_axis_angle_errors(self):
        reqs = [request("from_axis_angle", [0, 0, 0], 1.0),
                request("from_axis_angle", [1e-13, 0, 0], 1.0),
                request("from_axis_angle", [0, 0, 0], 0.0),
                request("from_axis_angle", [math.nan, 0, 1], 1.0),
                request("from_axis_angle", [0, math.inf, 0], 1.0),
                request("from_axis_angle", [1, 0, 0], math.nan),
                request("from_axis_angle", [1, 0, 0], math.inf),
                request("from_axis_angle", [1, 0, 0], -math.inf)]
        self.assert_errors(reqs, ["axis"] * 5 + ["angle"] * 3)

    def check_to_axis_angle(self, quats, what):
        quats = np.vstack([quats, -quats])
        reqs = [request("to_axis_angle", q) for q in quats]
        got = self.ask_values(reqs, 4)
        axis, angle = got[:, :3], got[:, 3]
        rv = Rotation.from_quat(quats).as_rotvec()
        exp_angle = np.linalg.norm(rv, axis=1)
        self.assertTrue(np.all((angle >= 0) & (angle <= PI)),
                        f"{what}: angle outside [0, pi]")
        self.assert_within(np.abs(np.linalg.norm(axis, axis=1) - 1), 1e-12,
                           reqs, got, rv, f"{what}: unit axis")
        self.assert_within(np.abs(angle - exp_angle), TOL, reqs, got, rv,
                           f"{what}: angle")
        back = Rotation.from_rotvec(axis * angle[:, None]).as_quat()
        self.assert_within(qangle(back, quats), TOL, reqs, got, rv,
                           f"{what}: axis * angle gives back the rotation")
        # At small angles the rotation check says nothing about the axis:
        # compare the axis itself, and the angle relative to its size.
        small = (exp_angle > 0) & (exp_angle < 1e-3)
        if np.any(small):
            r = np.array(reqs)[small]
            self.assert_within(
                vec_angle(axis[small], rv[small]), TOL, r, got[small],
                rv[small], f"{what}: axis of small rotations")
            self.assert_within(
                np.abs(angle[small] - exp_angle[small]) / exp_angle[small],
                1e-6, r, got[small], rv[small],
                f"{what}: relative angle of small rotations")
        return int(np.sum(small))

    def test_to_axis_angle_random(self):
        rng = np.random.default_rng(202)
        q = random_quats(rng, 1000)
        axes = random_units(rng, 200)
        tiny = Rotation.from_rotvec(
            axes * rng.uniform(1e-10, 1e-8, size=(200, 1))).as_quat()
        self.assertEqual(self.check_to_axis_angle(np.vstack([q, tiny]),
                                                  "to_axis_angle"), 400)

    def test_to_axis_angle_edges(self):
        self.check_to_axis_angle(edge_quats(), "to_axis_angle edges")
        # The documented answer for the identity (either sign).
        for q in ([0, 0, 0, 1], [0, 0, 0, -1]):
            got = self.ask_values([request("to_axis_angle", q)], 4)[0]
            self.assertEqual(got.tolist(), [1.0, 0.0, 0.0, 0.0], q)


# --------------------------------------------------------------------------


class MatrixTest(ReferenceCase):

    def test_to_mat3(self):
        rng = np.random.default_rng(301)
        q = np.vstack([random_quats(rng, 1000), edge_quats()])
        q = np.vstack([q, -q])
        reqs = [request("to_mat3", x) for x in q]
        got = self.ask_values(reqs, 9)
        exp = Rotation.from_quat(q).as_matrix().reshape(-1, 9)  # row-major
        self.assert_within(np.max(np.abs(got - exp), axis=1), TOL, reqs, got,
                           exp, "to_mat3 elements")

    def check_from_mat3(self, mats, expected_quats, what, tol=TOL):
        reqs = [request("from_mat3", m) for m in mats]  # row-major
        got = self.ask_values(reqs, 4)
        self.assert_same_orientation(got, expected_quats, reqs, what, tol)
        self.assert_canonical(got, reqs, what)

    def test_from_mat3_random(self):
        rng = np.random.default_rng(302)
        r = Rotation.from_quat(random_quats(rng, 1000))
        m = r.as_matrix()
        self.check_from_mat3(m, Rotation.from_matrix(m).as_quat(),
                             "from_mat3")

    def test_from_mat3_edges(self):
        r = Rotation.from_quat(edge_quats())
        m = r.as_matrix()
        self.check_from_mat3(m, Rotation.from_matrix(m).as_quat(),
                             "from_mat3 edges")
        # Half turns written exactly (every Shepperd branch).
        exact = [np.diag(d) for d in ([1., 1, 1], [1., -1, -1], [-1., 1, -1],
                                      [-1., -1, 1])]
        exact += [np.array([[0., 1, 0], [1, 0, 0], [0, 0, -1]]),
                  np.array([[0., 0, 1], [0, -1, 0], [1, 0, 0]]),
                  np.array([[-1., 0, 0], [0, 0, 1], [0, 1, 0]]),
                  np.array([[0., -1, 0], [1, 0, 0], [0, 0, 1]]),
                  np.array([[0., 0, 1], [1, 0, 0], [0, 1, 0]])]
        self.check_from_mat3(exact, Rotation.from_matrix(exact).as_quat(),
                             "from_mat3 exact matrices")

    def test_from_mat3_rounded_matrices_accepted(self):
        # A matrix printed with 4 decimals is a rotation within the
        # documented tolerance; its quaternion is close to the true one.
        rng = np.random.default_rng(303)
        q = random_quats(rng, 1000)
        m = np.round(Rotation.from_quat(q).as_matrix(), 4)
        self.check_from_mat3(m, q, "from_mat3 4-decimal matrices", tol=1e-3)

    def test_from_mat3_errors(self):
        rng = np.random.default_rng(304)
        base = Rotation.from_quat(random_quats(rng, 1)).as_matrix()[0]
        bad = []
        for value in (math.nan, math.inf, -math.inf):
            m = base.copy()
            m[1, 2] = value
            bad.append(m)
        bad.append(2 * base)                   # scaled
        bad.append(np.zeros((3, 3)))
        bad.append(np.diag([1.0, 1.0, -1.0]))  # reflections
        bad.append(-np.eye(3))
        flipped = base.copy()
        flipped[:, 0] *= -1
        bad.append(flipped)
        bad.append(np.array([[1.0, 0.1, 0], [0, 1, 0], [0, 0, 1]]))  # shear
        reqs = [request("from_mat3", m) for m in bad]
        self.assert_errors(reqs, ["matrix"] * len(reqs))


# --------------------------------------------------------------------------


class SlerpTest(ReferenceCase):

    def scipy_slerp(self, q1, q2, t):
        """scipy's Slerp, one key pair per case: keys at times 2i and 2i+1."""
        n = len(q1)
        keys = np.empty((2 * n, 4))
        keys[0::2], keys[1::2] = q1, q2
        s = Slerp(np.arange(2 * n, dtype=float), Rotation.from_quat(keys))
        return s(2 * np.arange(n) + np.asarray(t)).as_quat()

    def test_slerp_random(self):
        rng = np.random.default_rng(401)
        n = 2000
        q1, q2 = random_quats(rng, n), random_quats(rng, n)
        # A quarter of the pairs close together, down to 1e-9 rad.
        close = n // 4
        small = random_units(rng, close) * 10 ** rng.uniform(-9, -2, (close, 1))
        q2[:close] = qmul(q1[:close], Rotation.from_rotvec(small).as_quat())
        q2[:close] *= rng.choice([-1, 1], size=(close, 1))
        t = rng.uniform(0, 1, n)
        t[:50], t[50:100] = 0.0, 1.0
        reqs = [request("slerp", a, b, x) for a, b, x in zip(q1, q2, t)]
        got = self.ask_values(reqs, 4)
        exp = self.scipy_slerp(q1, q2, t)
        self.assert_same_orientation(got, exp, reqs, "slerp")
        # Close pairs: the angle from q1 is t times theirs, to rounding.
        sep = qangle(q1[:close], q2[:close])
        self.assert_within(np.abs(qangle(q1[:close], got[:close]) -
                                  t[:close] * sep), 1e-13, reqs[:close],
                           got[:close], exp[:close], "slerp close pairs")

    def test_slerp_extrapolation(self):
        # Beyond [0, 1] along the same great circle, at the same speed:
        # q1 * exp(t * log(q1^-1 q2)), as scipy's Slerp computes inside.
        rng = np.random.default_rng(402)
        n = 1000
        q1, q2 = random_quats(rng, n), random_quats(rng, n)
        t = rng.uniform(-1, 2, n)
        reqs = [request("slerp", a, b, x) for a, b, x in zip(q1, q2, t)]
        got = self.ask_values(reqs, 4)
        r1 = Rotation.from_quat(q1)
        rv = (r1.inv() * Rotation.from_quat(q2)).as_rotvec()
        exp = (r1 * Rotation.from_rotvec(rv * t[:, None])).as_quat()
        self.assert_same_orientation(got, exp, reqs, "slerp extrapolation")

    def test_slerp_edges(self):
        rng = np.random.default_rng(403)
        q1 = np.vstack([edge_quats(), random_quats(rng, 20)])
        ts = [0.0, 1e-9, 0.25, 0.5, 0.75, 1.0]
        cases = []
        for a in q1:
            near_half = qmul(a, Rotation.from_rotvec(
                random_units(rng, 1)[0] * (PI - 1e-6)).as_quat())
            for b in (a, -a, near_half, -near_half):
                cases += [(a, b, t) for t in ts]
        a, b, t = (np.array(x) for x in zip(*cases))
        reqs = [request("slerp", *c) for c in cases]
        got = self.ask_values(reqs, 4)
        self.assert_same_orientation(got, self.scipy_slerp(a, b, t), reqs,
                                     "slerp edges")

    def test_slerp_half_turn_apart(self):
        # b is exactly 180 degrees from a: both arcs are shortest, so only
        # the distances are determined: t * pi from a, (1 - t) * pi from b.
        rng = np.random.default_rng(404)
        n = 1000
        a = np.vstack([random_quats(rng, n - 6), np.eye(4)[[0, 1, 2]],
                       [[0, 0, 0, 1]] * 3])
        axes = np.vstack([random_units(rng, n - 6), AXES[[0, 2, 4, 0, 2, 4]]])
        b = qmul(a, np.hstack([axes, np.zeros((n, 1))]))  # a * (half turn)
        t = rng.uniform(0, 1, n)
        reqs = [request("slerp", x, y, s) for x, y, s in zip(a, b, t)]
        got = self.ask_values(reqs, 4)
        self.assert_unit(got, reqs, "slerp half turn")
        expected = np.vstack([t * PI, (1 - t) * PI]).T
        measured = np.vstack([qangle(a, got), qangle(b, got)]).T
        self.assert_within(np.max(np.abs(measured - expected), axis=1), TOL,
                           reqs, measured, expected,
                           "slerp half turn: distances to a and b")


# --------------------------------------------------------------------------


class AngleBetweenTest(ReferenceCase):

    def scipy_angle(self, a, b):
        return (Rotation.from_quat(a).inv() * Rotation.from_quat(b)).magnitude()

    def test_angle_between_random(self):
        rng = np.random.default_rng(501)
        n = 2000
        a = random_quats(rng, n)
        b = random_quats(rng, n)
        # Some close pairs, down to 1e-9 rad, and some near half turns.
        k = n // 4
        rv = random_units(rng, k) * 10 ** rng.uniform(-9, -3, (k, 1))
        b[:k] = qmul(a[:k], Rotation.from_rotvec(rv).as_quat())
        rv = random_units(rng, k) * (PI - 10 ** rng.uniform(-9, -3, (k, 1)))
        b[k:2 * k] = qmul(a[k:2 * k], Rotation.from_rotvec(rv).as_quat())
        b *= rng.choice([-1, 1], size=(n, 1))
        reqs = [request("angle_between", x, y) for x, y in zip(a, b)]
        got = self.ask_values(reqs, 1)[:, 0]
        exp = self.scipy_angle(a, b)
        self.assert_within(np.abs(got - exp), TOL, reqs, got, exp,
                           "angle_between")
        # Tiny angles to rounding, where 2 acos(|dot|) would be off by 1e-8.
        self.assert_within(np.abs(got[:k] - exp[:k]), 1e-13, reqs[:k],
                           got[:k], exp[:k], "angle_between tiny angles")

    def test_angle_between_edges(self):
        q = edge_quats()
        a = np.repeat(q, len(q), axis=0)
        b = np.tile(q, (len(q), 1))
        reqs = [request("angle_between", x, y) for x, y in zip(a, b)]
        got = self.ask_values(reqs, 1)[:, 0]
        exp = self.scipy_angle(a, b)
        self.assert_within(np.abs(got - exp), TOL, reqs, got, exp,
                           "angle_between edges")
        # True values: q vs q and q vs -q are the same orientation.
        same = [request("angle_between", x, s * x) for x in q for s in (1, -1)]
        got = self.ask_values(same, 1)[:, 0]
        self.assert_within(got, 0.0, same, got, np.zeros_like(got),
                           "angle_between(q, +-q) == 0")


# --------------------------------------------------------------------------


class RotationBetweenTest(ReferenceCase):

    def check_maps(self, got, frm, to, angle, reqs, what, tol=TOL):
        """got takes frm to to (scipy's apply), by the angle between them."""
        self.assert_unit(got, reqs, what)
        mapped = Rotation.from_quat(got).apply(unit(frm))
        self.assert_within(vec_angle(mapped, to), tol, reqs, mapped, unit(to),
                           f"{what}: maps from to to")
        rot_angle = qangle(np.tile([0, 0, 0, 1.0], (len(got), 1)), got)
        self.assert_within(np.abs(rot_angle - angle), tol, reqs, got,
                           np.asarray(angle)[:, None],
                           f"{what}: rotation angle == vector angle")

    def test_rotation_between_random(self):
        rng = np.random.default_rng(601)
        n = 2000
        frm = random_units(rng, n) * 10 ** rng.uniform(-3, 3, (n, 1))
        to = random_units(rng, n) * 10 ** rng.uniform(-3, 3, (n, 1))
        # Some small angles, down to 1e-9 rad, with a known normal.
        k = n // 5
        f = unit(frm[:k])
        p = perpendicular(rng, f)
        ang = 10 ** rng.uniform(-9, -2, k)
        to[:k] = np.cos(ang)[:, None] * f + np.sin(ang)[:, None] * p
        normal = unit(np.cross(frm, to))
        normal[:k] = unit(np.cross(f, p))
        reqs = [request("rotation_between", a, b) for a, b in zip(frm, to)]
        got = self.ask_values(reqs, 4)
        exp = scipy_min_rotation(frm, to, normal)
        self.assert_same_orientation(got, exp, reqs, "rotation_between")
        self.assert_canonical(got, reqs, "rotation_between")
        self.check_maps(got, frm, to, vec_angle(frm, to), reqs,
                        "rotation_between")
        self.assert_within(qangle(got[:k], exp[:k]), 1e-13, reqs[:k],
                           got[:k], exp[:k], "rotation_between small angles")

    def test_rotation_between_nearly_opposite(self):
        rng = np.random.default_rng(602)
        per = 200
        degrees = (177, 178, 179, 179.9, 179.999999, 180)
        frm, to, normal, angle = [], [], [], []
        for deg in degrees:
            f = np.vstack([random_units(rng, per - 6), AXES])
            p = perpendicular(rng, f)
            a = math.radians(deg)
            t = f * math.cos(a) + p * math.sin(a) if deg != 180 else -f
            frm.append(f * 10 ** rng.uniform(-2, 2, (per, 1)))
            to.append(t * 10 ** rng.uniform(-2, 2, (per, 1)))
            normal.append(unit(np.cross(f, p)))
            angle.append(vec_angle(f, t))
        frm, to, normal, angle = (np.vstack(x) if x[0].ndim == 2
                                  else np.concatenate(x)
                                  for x in (frm, to, normal, angle))
        reqs = [request("rotation_between", a, b) for a, b in zip(frm, to)]
        got = self.ask_values(reqs, 4)
        self.check_maps(got, frm, to, angle, reqs,
                        "rotation_between nearly opposite")
        # Where the shortest arc is unique, it is scipy's.
        unique = np.arange(len(reqs)) < per * (len(degrees) - 1)
        exp = scipy_min_rotation(frm[unique], to[unique], normal[unique])
        self.assert_within(qangle(got[unique], exp), TOL,
                           np.array(reqs)[unique], got[unique], exp,
                           "rotation_between nearly opposite vs scipy")
        self.assertTrue(np.all(angle[~unique] == PI))

    def test_rotation_between_axis_aligned(self):
        pairs = [(f * s, t) for f in AXES for t in AXES for s in (1, 3)]
        frm = np.array([p[0] for p in pairs])
        to = np.array([p[1] for p in pairs])
        reqs = [request("rotation_between", a, b) for a, b in pairs]
        got = self.ask_values(reqs, 4)
        angle = vec_angle(frm, to)
        self.check_maps(got, frm, to, angle, reqs,
                        "rotation_between axis-aligned")
        # Equal directions: the identity; perpendicular ones: scipy's.
        same = angle == 0
        self.assert_within(qangle(got[same], np.tile([0, 0, 0, 1.0],
                                                     (int(same.sum()), 1))),
                           0.0, np.array(reqs)[same], got[same], got[same],
                           "rotation_between(v, v) is the identity")
        perp = np.abs(angle - PI / 2) < 1e-12
        exp = scipy_min_rotation(frm[perp], to[perp],
                                 unit(np.cross(frm[perp], to[perp])))
        self.assert_within(qangle(got[perp], exp), TOL, np.array(reqs)[perp],
                           got[perp], exp, "rotation_between perpendicular")

    def test_rotation_between_errors(self):
        reqs, fields = [], []
        for bad in ([0, 0, 0], [1e-13, 0, 0], [math.nan, 0, 1],
                    [0, math.inf, 0], [0, 0, -math.inf]):
            reqs += [request("rotation_between", bad, [1, 2, 3]),
                     request("rotation_between", [1, 2, 3], bad)]
            fields += ["from", "to"]
        reqs.append(request("rotation_between", [0, 0, 0], [0, 0, 0]))
        fields.append("from")
        self.assert_errors(reqs, fields)


# --------------------------------------------------------------------------


class RotateComposeTest(ReferenceCase):

    def test_rotate_point(self):
        rng = np.random.default_rng(701)
        q = np.vstack([random_quats(rng, 1000), edge_quats()])
        n = len(q)
        p = rng.normal(size=(n, 3)) * 10 ** rng.uniform(-3, 3, (n, 1))
        p[:6] = AXES
        p[6] = 0
        q = np.vstack([q, -q])
        p = np.vstack([p, p])
        reqs = [request("rotate", a, b) for a, b in zip(q, p)]
        got = self.ask_values(reqs, 3)
        exp = Rotation.from_quat(q).apply(p)
        scale = np.maximum(np.linalg.norm(p, axis=1), 1e-300)
        self.assert_within(np.linalg.norm(got - exp, axis=1) / scale, TOL,
                           reqs, got, exp, "rotate (relative error)")
        self.assertTrue(np.all(got[6] == 0), "rotate(q, 0) != 0")

    def test_compose(self):
        rng = np.random.default_rng(702)
        n = 2000
        q1, q2 = random_quats(rng, n), random_quats(rng, n)
        e = edge_quats()
        q1 = np.vstack([q1, np.repeat(e, len(e), axis=0)])
        q2 = np.vstack([q2, np.tile(e, (len(e), 1))])
        reqs = [request("compose", a, b) for a, b in zip(q1, q2)]
        got = self.ask_values(reqs, 4)
        # compose(first, second) = second * first: apply q1, then q2.
        exp = (Rotation.from_quat(q2) * Rotation.from_quat(q1)).as_quat()
        self.assert_same_orientation(got, exp, reqs, "compose")


# --------------------------------------------------------------------------


class LookAtTest(ReferenceCase):

    def check_look_at(self, direction, up, what, op="look_at"):
        forward = [0, 0, 1] if op == "look_at" else [0, 0, -1]
        direction, up = np.asarray(direction, float), np.asarray(up, float)
        # Documented fallback: within 1e-9 rad of parallel to up (either
        # way), up gives no roll and the answer is the shortest arc from the
        # forward axis. Cases close to that tolerance are left out.
        sin_up = np.linalg.norm(np.cross(unit(up), unit(direction)), axis=1)
        self.assertFalse(np.any((sin_up > 0.5e-9) & (sin_up < 2e-9)),
                         "case too close to the parallel tolerance")
        parallel = sin_up <= 0.5e-9
        reqs = [request(op, d, u) for d, u in zip(direction, up)]
        got = self.ask_values(reqs, 4)
        exp = np.empty_like(got)
        exp[~parallel] = scipy_look_at(direction[~parallel], up[~parallel],
                                       forward)
        if np.any(parallel):
            f = np.tile(forward, (int(parallel.sum()), 1)).astype(float)
            exp[parallel] = scipy_min_rotation(
                f, direction[parallel],
                unit(np.cross(f, direction[parallel])))
        self.assert_same_orientation(got, exp, reqs, what)
        fwd = Rotation.from_quat(got).apply(forward)
        self.assert_within(vec_angle(fwd, direction), TOL, reqs, fwd,
                           unit(direction), f"{what}: forward on direction")

    def test_look_at_random(self):
        rng = np.random.default_rng(801)
        n = 1500
        d = random_units(rng, n) * 10 ** rng.uniform(-3, 3, (n, 1))
        up = np.tile([0, 1.0, 0], (n, 1))
        up[n // 3:] = random_units(rng, n - n // 3) * 10 ** rng.uniform(
            -3, 3, (n - n // 3, 1))
        self.check_look_at(d, up, "look_at")

    def test_look_at_minus_z_random(self):
        rng = np.random.default_rng(802)
        n = 1000
        d = random_units(rng, n)
        up = np.vstack([np.tile([0, 1.0, 0], (n // 2, 1)),
                        random_units(rng, n - n // 2)])
        self.check_look_at(d, up, "look_at -Z forward", op="look_at_minus_z")

    def test_look_at_behind_above_and_below(self):
        # x ~ 0, z < 0: where the tutorial's two-turn LookAt flips.
        xs = [0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3,
              1e-2, -1e-2]
        ys = [1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0, 10.0, 100.0, 1e4]
        zs = [-1.0, -1e-3, -1e-6, 1e-6]
        d = np.array([[x, s * y, z] for x in xs for y in ys for z in zs
                      for s in (1, -1)])
        # And a sweep through the band: elevations to +-89.9 degrees, just
        # either side of straight behind.
        el = np.radians(np.linspace(-89.9, 89.9, 181))
        az = np.radians([179.0, 179.9, 179.99, 180.0, 180.01, 180.1, 181.0])
        e, a = np.meshgrid(el, az)
        sweep = np.stack([np.cos(e) * np.sin(a), np.sin(e),
                          np.cos(e) * np.cos(a)], axis=-1).reshape(-1, 3)
        d = np.vstack([d, sweep])
        up = np.tile([0, 1.0, 0], (len(d), 1))
        self.check_look_at(d, up, "look_at behind, above and below")
        self.check_look_at(d, up, "look_at -Z behind, above and below",
                           op="look_at_minus_z")

    def test_look_at_axis_aligned(self):
        ups = [u for u in AXES]
        pairs = [(d, u) for d in AXES for u in ups
                 if abs(np.dot(d, u)) < 0.5]
        self.check_look_at(np.array([p[0] for p in pairs]),
                           np.array([p[1] for p in pairs]),
                           "look_at axis-aligned")

    def test_look_at_up_parallel_falls_back_to_shortest_arc(self):
        # Documented fallback: direction parallel to up (within 1e-9 rad)
        # gives rotation_between(+Z, direction).
        rng = np.random.default_rng(803)
        ups = np.vstack([AXES[[0, 1, 2, 3]], random_units(rng, 200)])
        d, up = [], []
        for u in ups:
            for s in (1.0, -1.0, 5.0, -0.01):
                d.append(u * s)
                up.append(u * 2.0)
            # Off parallel by 1e-12 rad: still within the tolerance.
            d.append(unit(u + 1e-12 * perpendicular(rng, u[None])[0]))
            up.append(u)
        d, up = np.array(d), np.array(up)
        reqs = [request("look_at", a, b) for a, b in zip(d, up)]
        got = self.ask_values(reqs, 4)
        z = np.array([0, 0, 1.0])
        normal = np.cross(z, unit(d))
        ok = np.linalg.norm(normal, axis=1) > 1e-6  # unique shortest arc
        exp = scipy_min_rotation(np.tile(z, (int(ok.sum()), 1)), d[ok],
                                 unit(normal[ok]))
        self.assert_same_orientation(got[ok], exp, np.array(reqs)[ok],
                                     "look_at parallel fallback")
        fwd = Rotation.from_quat(got).apply(z)
        self.assert_within(vec_angle(fwd, d), TOL, reqs, fwd, unit(d),
                           "look_at parallel: forward on direction")
        # Not parallel any more (1e-6 and 1e-4 rad): up gives the roll.
        d2 = np.vstack([unit(ups + eps * perpendicular(rng, ups))
                        for eps in (1e-6, 1e-4)])
        self.check_look_at(d2, np.vstack([ups, ups]),
                           "look_at nearly parallel to up")

    def test_look_at_errors(self):
        reqs, fields = [], []
        for bad in ([0, 0, 0], [0, 1e-13, 0], [math.nan, 0, 1],
                    [0, math.inf, 0]):
            reqs += [request("look_at", bad, [0, 1, 0]),
                     request("look_at", [0, 0, 1], bad),
                     request("look_at_minus_z", bad, [0, 1, 0])]
            fields += ["direction", "up", "direction"]
        self.assert_errors(reqs, fields)


# --------------------------------------------------------------------------


def main():
    global ORACLE_PATH
    argv = list(sys.argv)
    if "--oracle" not in argv or argv.index("--oracle") + 1 >= len(argv):
        sys.exit("usage: scipy_reference_test.py --oracle PATH [unittest "
                 "arguments]")
    i = argv.index("--oracle")
    ORACLE_PATH = argv[i + 1]
    del argv[i:i + 2]
    unittest.main(argv=argv, verbosity=2)


if __name__ == "__main__":
    main()
