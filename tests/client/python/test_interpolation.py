"""rotsync_client.InterpolatedRoom and slerp, no server: slerp against
scipy's (an independent implementation), a constant-speed turn sampled at
144 Hz from 20 Hz frames exact to 1e-9 rad, held before and after the
stream, sign flips taken the short way, objects absent from a DELTA held,
removals, creations, snapshots, idle gaps, extrapolation, the clock
offset from jittered arrivals, bounded history.

Environment (CMake sets it): ROTSYNC_PYTHON_STUBS (the generated stubs,
which importing rotsync_client needs). Needs Debian's python3-scipy.
"""
import math
import os
import random
import sys
import unittest

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))

from rotsync_client import (EXTRAPOLATED, HELD, INTERPOLATED, Frame,  # noqa: E402
                            InterpolatedRoom, ObjectState, slerp)

MS = 1_000_000
T0 = 1_700_000_000_000_000_000  # a server time (ns since the epoch)
STEP = 50 * MS                  # 20 frames a second
AXIS = tuple(c / math.sqrt(14.0) for c in (1.0, 2.0, -3.0))
TOL = 1e-9


def turned(angle, axis=AXIS):
    """The rotation by angle (radians) about a unit axis, (x, y, z, w)."""
    s = math.sin(angle / 2)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


def negated(q):
    return tuple(-c for c in q)


def angle_between(a, b):
    """The 3D angle between two orientations (q and -q alike), by atan2."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    # conj(a) * b
    x = aw * bx - ax * bw - ay * bz + az * by
    y = aw * by + ax * bz - ay * bw - az * bx
    z = aw * bz - ax * by + ay * bx - az * bw
    w = aw * bw + ax * bx + ay * by + az * bz
    return 2 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def frame(kind, t, objects=None, removed=(), tick=0):
    return Frame("arena", tick, t, kind,
                 {oid: ObjectState(q) for oid, q in (objects or {}).items()}, list(removed))


def random_unit(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


class SlerpTest(unittest.TestCase):
    def assertSameQuat(self, q, ref, tol=TOL):
        ref = tuple(float(c) for c in ref)
        err = min(math.dist(q, ref), math.dist(q, negated(ref)))
        self.assertLess(err, tol, f"{q} vs {ref}")

    def check(self, a, b, u):
        got = slerp(tuple(a), tuple(b), u)
        ref = Slerp([0.0, 1.0], Rotation.from_quat([a, b]))([u]).as_quat()[0]
        self.assertSameQuat(got, ref)
        self.assertAlmostEqual(math.hypot(*got), 1.0, delta=1e-15)

    def test_matches_scipy_on_random_pairs(self):
        rng = np.random.default_rng(20240611)
        for _ in range(500):
            self.check(random_unit(rng), random_unit(rng), float(rng.uniform(0.0, 1.0)))

    def test_matches_scipy_at_the_ends_and_for_close_and_opposite_pairs(self):
        rng = np.random.default_rng(7)
        for _ in range(100):
            a = random_unit(rng)
            for u in (0.0, 1.0, float(rng.uniform(0.0, 1.0))):
                self.check(a, random_unit(rng), u)
            # Nearly equal (the nlerp branch) and nearly opposite (the same
            # rotation the other sign: the short way is tiny).
            close = a + rng.normal(size=4) * 1e-8
            close /= np.linalg.norm(close)
            self.check(a, close, float(rng.uniform(0.0, 1.0)))
            self.check(a, -close, float(rng.uniform(0.0, 1.0)))

    def test_equal_and_negated_inputs(self):
        q = turned(0.7)
        self.assertSameQuat(slerp(q, q, 0.3), q)
        self.assertSameQuat(slerp(q, negated(q), 0.5), q)

    def test_extrapolates_along_the_same_rotation(self):
        got = slerp(turned(0.2), turned(0.3), 2.5)
        self.assertLess(angle_between(got, turned(0.45)), TOL)


class ConstantSpeedTest(unittest.TestCase):
    """An object turning at 2 rad/s about a fixed axis, a frame every 50 ms,
    sampled at 144 Hz: exact at every render time the frames cover."""

    OMEGA = 2.0     # rad/s: 0.1 rad per frame, past pi in 1.6 s (sign flips)
    FRAMES = 40     # 2 s
    OFFSET = -2_500_000_000 + 12 * MS  # the local clock 2.5 s behind, 12 ms latency

    def angle_at(self, server_ns):
        return self.OMEGA * (server_ns - T0) / 1e9

    def test_interpolated_exactly_between_holds(self):
        room = InterpolatedRoom()
        frames = [frame("SNAPSHOT" if k == 0 else "DELTA", T0 + k * STEP,
                        {"o": turned(self.angle_at(T0 + k * STEP))}, tick=3 * k)
                  for k in range(self.FRAMES)]
        last = frames[-1].server_time_ns
        pending = list(frames)
        start = T0 + self.OFFSET - 100 * MS
        phases = []
        interpolated = 0
        n = round((last + self.OFFSET + 400 * MS - start) * 144 / 1e9)
        for i in range(n):
            render = start + round(i * 1e9 / 144)
            while pending and pending[0].server_time_ns + self.OFFSET <= render:
                f = pending.pop(0)
                room.add_frame(f, received_ns=f.server_time_ns + self.OFFSET)
            view = room.sample(render)
            if not phases or phases[-1] != view.status:
                phases.append(view.status)
            if room.newest_server_ns is None:
                self.assertEqual((view.status, view.orientations), (HELD, {}))
                continue
            self.assertEqual(room.clock_offset_ns, self.OFFSET)
            server = render - self.OFFSET - room.delay_ns
            self.assertEqual(view.render_server_ns, server)
            self.assertEqual(view.statuses["o"], view.status)
            q = view.orientations["o"]
            if view.status == INTERPOLATED:
                self.assertEqual(room.delay_ns, 2 * STEP)
                self.assertLess(angle_between(q, turned(self.angle_at(server))), TOL,
                                f"render {i}")
                interpolated += 1
            elif server < T0:  # before the first frame: the first orientation
                self.assertLess(angle_between(q, turned(0.0)), TOL)
            else:  # past the newest frame: its orientation, not beyond
                newest = room.newest_server_ns
                self.assertGreater(server, newest)
                self.assertLess(angle_between(q, turned(self.angle_at(newest))), TOL)
                if interpolated:
                    self.assertEqual(newest, last)  # only once the stream stopped
        self.assertEqual(phases, [HELD, INTERPOLATED, HELD])
        # Every render time of the 1.95 s between the first and last frames.
        self.assertGreaterEqual(interpolated, math.floor((last - T0) * 144 / 1e9))

    def test_a_fixed_delay(self):
        room = InterpolatedRoom(delay_ns=30 * MS)
        for k in range(4):
            room.add_frame(frame("DELTA", T0 + k * STEP, {"o": turned(0.1 * k)}),
                           received_ns=T0 + k * STEP + 5 * MS)
        self.assertEqual(room.delay_ns, 30 * MS)
        self.assertEqual(room.frame_interval_ns, STEP)
        view = room.sample(T0 + 3 * STEP + 5 * MS)
        self.assertEqual(view.render_server_ns, T0 + 3 * STEP - 30 * MS)
        self.assertLess(angle_between(view.orientations["o"], turned(0.3 - 0.06)), TOL)


class SignTest(unittest.TestCase):
    def test_q_and_minus_q_interpolate_the_short_way(self):
        room = InterpolatedRoom()
        for k, q in enumerate([turned(0.2), negated(turned(0.4)), turned(0.6),
                               negated(turned(0.8))]):
            room.add_frame(frame("DELTA", T0 + k * STEP, {"o": q}), received_ns=0)
        previous = None
        for j in range(31):
            t = T0 + j * STEP // 10
            view = room.sample_at_server(t)
            q = view.orientations["o"]
            self.assertEqual(view.statuses["o"], INTERPOLATED)
            self.assertLess(angle_between(q, turned(0.2 + 0.2 * j / 10)), TOL)
            if previous is not None:  # the output's sign is continuous
                self.assertGreater(sum(a * b for a, b in zip(previous, q)), 0.99)
            previous = q

    def test_turning_past_a_full_turn(self):
        room = InterpolatedRoom()
        angles = [6.0, 6.2, 6.4, 6.6]  # the quaternion's sign flips at 2 pi
        for k, a in enumerate(angles):
            room.add_frame(frame("DELTA", T0 + k * STEP, {"o": turned(a)}), received_ns=0)
        q = room.sample_at_server(T0 + 2 * STEP + STEP // 2).orientations["o"]
        self.assertLess(angle_between(q, turned(6.5)), TOL)


class FramesTest(unittest.TestCase):
    def test_absent_from_a_delta_is_unchanged(self):
        room = InterpolatedRoom()
        t = [T0 + k * STEP for k in range(4)]
        room.add_frame(frame("SNAPSHOT", t[0], {"a": turned(0.0), "b": turned(0.0)}), 0)
        room.add_frame(frame("DELTA", t[1], {"a": turned(0.1)}), 0)
        room.add_frame(frame("DELTA", t[2], {"b": turned(0.5)}), 0)
        room.add_frame(frame("DELTA", t[3]), 0)  # a heartbeat
        mid = STEP // 2
        v = room.sample_at_server(t[0] + mid)
        self.assertLess(angle_between(v.orientations["a"], turned(0.05)), TOL)
        self.assertLess(angle_between(v.orientations["b"], turned(0.0)), TOL)
        v = room.sample_at_server(t[1] + mid)
        self.assertLess(angle_between(v.orientations["a"], turned(0.1)), TOL)
        # b did not change until t[1]: from there to t[2], not from t[0].
        self.assertLess(angle_between(v.orientations["b"], turned(0.25)), TOL)
        v = room.sample_at_server(t[2] + mid)
        self.assertEqual(v.status, INTERPOLATED)
        self.assertEqual(v.statuses, {"a": INTERPOLATED, "b": INTERPOLATED})
        self.assertLess(angle_between(v.orientations["a"], turned(0.1)), TOL)
        self.assertLess(angle_between(v.orientations["b"], turned(0.5)), TOL)
        v = room.sample_at_server(t[3] + mid)
        self.assertEqual((v.status, v.statuses["a"], v.statuses["b"]), (HELD, HELD, HELD))
        self.assertLess(angle_between(v.orientations["b"], turned(0.5)), TOL)

    def test_removals_creations_and_snapshots(self):
        room = InterpolatedRoom()
        t = [T0 + k * STEP for k in range(8)]
        room.add_frame(frame("SNAPSHOT", t[0], {"a": turned(0.0), "b": turned(0.0)}), 0)
        room.add_frame(frame("DELTA", t[1], {"a": turned(0.1), "b": turned(0.1)}), 0)
        room.add_frame(frame("DELTA", t[2], {}, ["a"]), 0)
        self.assertNotIn("a", room)
        self.assertEqual(set(room.sample_at_server(t[0]).orientations), {"b"})
        room.add_frame(frame("DELTA", t[3], {"c": turned(1.0)}), 0)
        v = room.sample_at_server(t[2])
        self.assertEqual(v.statuses, {"b": INTERPOLATED, "c": HELD})  # c not created yet
        self.assertLess(angle_between(v.orientations["c"], turned(1.0)), TOL)
        # In both lists: deleted and created again, its history restarts.
        room.add_frame(frame("DELTA", t[4], {"b": turned(2.0)}, ["b"]), 0)
        v = room.sample_at_server(t[3] + STEP // 2)
        self.assertEqual(v.statuses["b"], HELD)
        self.assertLess(angle_between(v.orientations["b"], turned(2.0)), TOL)
        self.assertEqual(len(room), 2)
        # A snapshot replaces everything, history included.
        room.add_frame(frame("SNAPSHOT", t[5], {"d": turned(0.3)}, tick=99), 0)
        self.assertEqual((len(room), room.tick), (1, 99))
        v = room.sample_at_server(t[4])
        self.assertEqual((v.status, v.statuses), (HELD, {"d": HELD}))
        self.assertEqual(room.sample_at_server(t[5]).status, INTERPOLATED)

    def test_an_idle_gap_holds_until_the_slot_before_the_change(self):
        for kind, expected in (("DELTA", 0.2), ("COALESCED", 0.25)):
            room = InterpolatedRoom()
            for k in range(3):
                room.add_frame(frame("DELTA", T0 + k * STEP, {"a": turned(0.1 * k)}), 0)
            t = T0 + 1000 * MS  # nothing for 900 ms, then a change
            room.add_frame(frame(kind, t, {"a": turned(0.3)}), 0)
            v = room.sample_at_server(T0 + 100 * MS + 450 * MS)
            # DELTA: unchanged until the slot before (950 ms); COALESCED
            # (frames were skipped): spread over the gap.
            self.assertLess(angle_between(v.orientations["a"], turned(expected)), TOL, kind)
            v = room.sample_at_server(t - STEP // 2)
            self.assertLess(angle_between(v.orientations["a"],
                                          turned(0.25 if kind == "DELTA" else 0.3 - 0.1 / 36)),
                            TOL, kind)

    def test_frames_out_of_order_are_refused(self):
        room = InterpolatedRoom()
        room.add_frame(frame("DELTA", T0 + STEP), 0)
        with self.assertRaises(ValueError):
            room.add_frame(frame("DELTA", T0), 0)
        room.add_frame(frame("SNAPSHOT", T0), 0)  # a new stream may start anywhere

    def test_history_is_bounded(self):
        room = InterpolatedRoom(history=8)
        for k in range(200):
            objects = {"a": turned(0.01 * k)}
            if k % 3 == 0:
                objects["b"] = turned(0.02 * k)
            room.add_frame(frame("DELTA", T0 + k * STEP, objects), 0)
        for track in room._tracks.values():
            self.assertLessEqual(len(track.times), 2 * 8 + 1)
        self.assertEqual(room.sample_at_server(T0 + 150 * STEP).status, HELD)
        v = room.sample_at_server(T0 + 195 * STEP + STEP // 2)
        self.assertEqual(v.status, INTERPOLATED)
        self.assertLess(angle_between(v.orientations["a"], turned(1.955)), TOL)


class ExtrapolationTest(unittest.TestCase):
    def feed(self, room):
        for k in range(5):
            objects = {"a": turned(0.1 * k)}
            if k < 3:
                objects["still"] = turned(0.1 * k)
            room.add_frame(frame("DELTA", T0 + k * STEP, objects), 0)
        return T0 + 4 * STEP

    def test_holds_by_default(self):
        room = InterpolatedRoom()
        newest = self.feed(room)
        v = room.sample_at_server(newest + 10 * MS)
        self.assertEqual((v.status, v.statuses["a"]), (HELD, HELD))
        self.assertLess(angle_between(v.orientations["a"], turned(0.4)), TOL)

    def test_continues_the_last_step_up_to_the_cap(self):
        room = InterpolatedRoom(max_extrapolation_ns=30 * MS)
        newest = self.feed(room)
        v = room.sample_at_server(newest + 10 * MS)
        self.assertEqual((v.status, v.statuses["a"]), (EXTRAPOLATED, EXTRAPOLATED))
        self.assertLess(angle_between(v.orientations["a"], turned(0.42)), TOL)
        v = room.sample_at_server(newest + 500 * MS)
        self.assertLess(angle_between(v.orientations["a"], turned(0.46)), TOL)  # capped
        # Unchanged in the last frames: its last step is none.
        self.assertLess(angle_between(v.orientations["still"], turned(0.2)), TOL)
        self.assertEqual(room.sample_at_server(newest).status, INTERPOLATED)


class ClockOffsetTest(unittest.TestCase):
    BASE = 40 * MS  # the least delay: local clock = server clock, 40 ms latency

    def arrivals(self, n, seed=5, exact_at=17):
        rng = random.Random(seed)
        out = []
        for k in range(n):
            t = T0 + k * STEP
            jitter = 0 if k == exact_at else rng.randrange(1, 20 * MS)
            out.append((frame("DELTA", t, {"o": turned(0.1 * k)}), t + self.BASE + jitter))
        return out

    def test_the_offset_is_the_least_delay(self):
        room = InterpolatedRoom()
        self.assertIsNone(room.clock_offset_ns)
        for k, (f, received) in enumerate(self.arrivals(40)):
            room.add_frame(f, received_ns=received)
            if k >= 17:
                self.assertEqual(room.clock_offset_ns, self.BASE)
        # Jitter did not move the view: still exact.
        render = T0 + 30 * STEP + self.BASE + 7 * MS
        v = room.sample(render)
        server = render - self.BASE - 2 * STEP
        self.assertEqual(v.render_server_ns, server)
        self.assertLess(angle_between(v.orientations["o"], turned(2.0 * (server - T0) / 1e9)),
                        TOL)

    def test_over_a_sliding_window(self):
        room = InterpolatedRoom(offset_window=8)
        delays = []
        for f, received in self.arrivals(40):
            room.add_frame(f, received_ns=received)
            delays.append(received - f.server_time_ns)
            self.assertEqual(room.clock_offset_ns, min(delays[-8:]))

    def test_set_clock_offset_overrides(self):
        room = InterpolatedRoom()
        for f, received in self.arrivals(20):
            room.add_frame(f, received_ns=received)
        room.set_clock_offset(-3 * MS)
        self.assertEqual(room.clock_offset_ns, -3 * MS)
        self.assertEqual(room.sample(T0).render_server_ns, T0 + 3 * MS - 2 * STEP)
        room.set_clock_offset(None)
        self.assertEqual(room.clock_offset_ns, self.BASE)

    def test_the_clock_is_the_default_time(self):
        now = [T0 + 55 * MS]
        room = InterpolatedRoom(clock=lambda: now[0])
        room.add_frame(frame("DELTA", T0, {"o": turned(0.0)}))
        room.add_frame(frame("DELTA", T0 + STEP, {"o": turned(0.1)}), T0 + STEP + 5 * MS)
        self.assertEqual(room.clock_offset_ns, 5 * MS)
        now[0] = T0 + STEP + 5 * MS + 75 * MS
        v = room.sample()
        self.assertEqual(v.render_server_ns, T0 + 25 * MS)
        self.assertLess(angle_between(v.orientations["o"], turned(0.05)), TOL)


if __name__ == "__main__":
    unittest.main()
