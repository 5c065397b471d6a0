"""InterpolatedRoom against a real rotsyncd: one object turning about +Y at
a known speed, a subscription with frame_interval_ticks=3 (20 frames a
second at 60 Hz); between each two consecutive frames, the interpolated
yaw at several render times lies between the frames' yaws and on the
line between them (to the server's single precision, 1e-4 rad), and the
frames themselves follow the speed. Then examples/interpolate.py, run for
a second, prints its 144 Hz lines from about 20 frames; and with
--encoding segments from a few frames (the turn evaluated at each
render's tick, 2 ticks behind).

Environment (CMake sets it): ROTSYNCD, ROTSYNC_TEST_STUBS and
ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
import math
import os
import re
import subprocess
import sys
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "service"))  # the Rotsyncd fixture

from rotsyncd import Rotsyncd  # noqa: E402
import rotsync_client as rc  # noqa: E402
from rotsync_client import INTERPOLATED, InterpolatedRoom, Target  # noqa: E402

TICK_HZ = 60.0
INTERVAL_TICKS = 3
SPEED = 1.0     # rad/s about +Y: 0.05 rad a frame
GOAL = 2.5      # rad: a 2.5 s turn, longer than the test reads
FLOAT_TOL = 1e-4  # rad: the server's single precision, with a wide margin
FRACTIONS = (0.1, 0.25, 0.5, 0.75, 0.9)


def yaw(q):
    """The angle about +Y of a rotation about +Y, (x, y, z, w); checks the axis."""
    x, y, z, w = q
    assert abs(x) < 1e-6 and abs(z) < 1e-6, f"not about +Y: {q}"
    if w < 0:
        y, w = -y, -w
    return 2 * math.atan2(y, w)


class InterpolationServiceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Rotsyncd("--max-queued-frames", "64").start()
        cls.client = rc.Client(cls.server.listen)
        cls.client.wait_ready(timeout=10)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.kill()

    def test_a_turn_sampled_between_frames(self):
        c = self.client
        c.create_room("turn", tick_hz=TICK_HZ)
        c.create_object("turn", "o", max_speed=SPEED)
        view = InterpolatedRoom()
        checked = 0
        with c.subscribe("turn", frame_interval_ticks=INTERVAL_TICKS) as frames:
            first = frames.next_frame(timeout=10)
            self.assertEqual(first.kind, "SNAPSHOT")
            view.add_frame(first)
            c.set_target("turn", "o", Target.axis_angle((0, 1, 0), GOAL))
            carrying = []  # (tick, server_time_ns, yaw) of the frames with "o"
            deadline = time.monotonic() + 30
            for _ in range(200):  # ~20 frames carry "o" in the second this reads
                frame = frames.next_frame(timeout=10)
                self.assertIsNotNone(frame, "the stream ended")
                view.add_frame(frame)  # received now (time.time_ns())
                if "o" not in frame.objects:
                    continue
                self.assertEqual(frame.tick % INTERVAL_TICKS, 0, frame)
                carrying.append((frame.tick, frame.server_time_ns,
                                 yaw(frame.objects["o"].orientation)))
                if len(carrying) < 2:
                    continue
                (tick1, t1, a1), (tick2, t2, a2) = carrying[-2:]
                if tick2 - tick1 != INTERVAL_TICKS or len(carrying) < 3:
                    continue  # only consecutive frames of the steady turn
                self.assertAlmostEqual(a2 - a1, SPEED * (t2 - t1) / 1e9, delta=FLOAT_TOL)
                self.assertAlmostEqual(t2 - t1, INTERVAL_TICKS / TICK_HZ * 1e9, delta=1e3)
                for fraction in FRACTIONS:
                    t = t1 + round(fraction * (t2 - t1))
                    render = t + view.clock_offset_ns + view.delay_ns  # local time
                    sample = view.sample(render)
                    self.assertEqual(sample.render_server_ns, t)
                    self.assertEqual(sample.statuses["o"], INTERPOLATED)
                    a = yaw(sample.orientations["o"])
                    self.assertLessEqual(min(a1, a2) - 1e-7, a)
                    self.assertLessEqual(a, max(a1, a2) + 1e-7)
                    self.assertAlmostEqual(a, a1 + (a2 - a1) * (t - t1) / (t2 - t1),
                                           delta=FLOAT_TOL, msg=f"tick {tick1} + {fraction}")
                    checked += 1
                if len(carrying) >= 22 or time.monotonic() > deadline:
                    break
        c.delete_room("turn")
        self.assertGreaterEqual(checked, 10 * len(FRACTIONS), carrying)
        # The median of the frames' steps, and two of them behind.
        self.assertAlmostEqual(view.frame_interval_ns, INTERVAL_TICKS / TICK_HZ * 1e9, delta=1e3)
        self.assertEqual(view.delay_ns, 2 * view.frame_interval_ns)

    def run_example(self, *args):
        """examples/interpolate.py for a second: (its lines, the render
        lines, the summary's match)."""
        out = subprocess.run(
            ["/usr/bin/python3", os.path.join(ROOT, "client", "python", "examples",
                                              "interpolate.py"),
             "--server", self.server.listen, "--seconds", "1", *args],
            capture_output=True, text=True, timeout=60, env=dict(os.environ))
        self.assertEqual(out.returncode, 0, out.stderr)
        lines = out.stdout.splitlines()
        renders = [line for line in lines
                   if re.search(r" s  (interpolated|extrapolated|held) +spinner  yaw +[-+]\d+\.\d+ deg",
                                line)]
        # Evaluated: between frames, or (SEGMENTS) exact past the newest.
        interpolated = [line for line in renders if "polated" in line]
        # 144 lines in a second; a loaded machine may print fewer, never as
        # few as the frames.
        self.assertGreaterEqual(len(interpolated), 40, out.stdout)
        summary = re.search(r"^(\d+) renders from (\d+) frames; delay (\d+\.\d) ms", lines[-1])
        self.assertIsNotNone(summary, out.stdout)
        self.assertLess(int(summary.group(2)), len(renders) / 3, out.stdout)
        self.assertEqual(list(self.client.list_rooms()), [])  # the example deleted its room
        return lines, renders, summary

    def test_the_example_runs(self):
        _, _, summary = self.run_example()
        self.assertEqual(summary.group(3), "100.0")  # two frame intervals of 50 ms

    def test_the_example_runs_with_segments(self):
        lines, renders, summary = self.run_example("--encoding", "segments")
        self.assertEqual(summary.group(3), "33.3")  # two ticks at 60 Hz
        # The spinner turns at 1 rad/s: its yaw moves between the few frames.
        yaws = [float(re.search(r"yaw +([-+]\d+\.\d+)", line).group(1))
                for line in renders if "polated" in line]
        self.assertGreater(len(set(yaws)), 40, "\n".join(lines))

if __name__ == "__main__":
    unittest.main()
