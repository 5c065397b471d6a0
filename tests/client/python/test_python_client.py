"""The Python client (client/python, rotsync_client) against a real rotsyncd.

Every target form goes through the wrapper; each stream must converge to the
target the C++ library computes (`rotsync math ...`, the command line over
rotsync::math), tick after tick, each step within max_speed / tick_hz, and
each tick's orientation within 1e-6 rad of the C++ library's
`rotsync math towards` trajectory. Errors arrive as the right exception
class with the server's message; health and reflection answer.

Environment (CMake sets it): ROTSYNCD, ROTSYNC_CLI (build/bin/rotsync),
ROTSYNC_TEST_STUBS and ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
import json
import math
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "service"))  # the Rotsyncd fixture

from rotsyncd import (Rotsyncd, angle_between, reflection_pb2, reflection_pb2_grpc,  # noqa: E402
                      wait_for)
import rotsync_client as rc  # noqa: E402
from rotsync_client import Target  # noqa: E402

CLI = os.environ.get("ROTSYNC_CLI", "")
if not CLI:
    sys.exit("set ROTSYNC_CLI (ctest does)")

TICK_HZ = 60.0
SPEED = 3.0  # rad/s: 0.05 rad per tick, a 90 degree turn in 32 ticks
STEP = SPEED / TICK_HZ
TOL = 1e-6


def cli(*args):
    """The C++ library's answer, through `rotsync math ... --json`."""
    out = subprocess.run([CLI, "math", *[str(a) for a in args], "--json"], check=True,
                         capture_output=True, text=True, timeout=30)
    return json.loads(out.stdout)


def quat(d):
    return (d["x"], d["y"], d["z"], d["w"])


def reference_trajectory(start, target):
    r = cli("towards", "--from", *start, "--to", *target, "--max-angle", repr(STEP),
            "--radians")
    assert r["arrived"], r
    return [quat(s["quaternion"]) for s in r["trajectory"]]


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # An empty frame every tick: the test reads tick by tick.
        cls.server = Rotsyncd("--idle-frame-interval-ms", "0", "--max-queued-frames", "64").start()
        cls.client = rc.Client(cls.server.listen)
        cls.client.wait_ready(timeout=10)
        cls.rooms = 0

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.kill()

    def new_room(self):
        type(self).rooms += 1
        room = f"py-{type(self).rooms}"
        info = self.client.create_room(room, tick_hz=TICK_HZ)
        self.assertEqual(info.room_id, room)
        self.assertEqual(info.tick_hz, TICK_HZ)
        return room

    def assertSameRotation(self, a, b, tol=TOL, msg=None):
        self.assertLess(angle_between(a, b), tol, msg or f"{a} vs {b}")

    def follow(self, frames, object_id, start, target, timeout=10.0):
        """Reads `frames` until object_id reaches `target`; checks every tick
        against the C++ trajectory from `start`. Returns the frames read."""
        expected = reference_trajectory(start, target)
        seen, moving = [], []
        skipped = 0
        previous = start
        # Bounded: the turn takes len(expected) - 1 ticks; allow the tick the
        # target waits for and a margin, then fail.
        for _ in range(len(expected) + 30):
            frame = frames.next_frame(timeout=timeout)
            self.assertIsNotNone(frame, "stream ended early")
            seen.append(frame)
            state = frame.objects.get(object_id)
            if state is None:
                continue
            if not moving and angle_between(state.orientation, start) < 1e-7:
                continue  # the snapshot, before the target applied
            if moving and frame.tick != moving[-1][0] + 1:
                # Only a tick the server skipped (an overrun on a loaded
                # machine: counted, never made up in a burst) may be absent.
                self.assertGreater(frame.tick, moving[-1][0], "ticks out of order")
                skipped += frame.tick - moving[-1][0] - 1
                missed = self.client.get_room(frame.room_id).missed_ticks
                self.assertLessEqual(skipped, missed,
                                     f"tick {moving[-1][0] + 1} is missing, and the room "
                                     f"missed {missed} ticks")
            step = len(moving) + 1
            self.assertLessEqual(angle_between(previous, state.orientation),
                                 STEP * (1 + 1e-6) + 1e-6, f"step {step} too large")
            self.assertSameRotation(state.orientation, expected[step],
                                    msg=f"step {step}: {state.orientation} vs C++ {expected[step]}")
            moving.append((frame.tick, state.orientation))
            previous = state.orientation
            if step == len(expected) - 1:
                self.assertSameRotation(state.orientation, target, tol=1e-7)
                return seen
        self.fail(f"{object_id} did not arrive in {len(expected) - 1} steps")

    def turn(self, target, expected, start=(0.0, 0.0, 0.0, 1.0), position=None, resolved=True):
        room = self.new_room()
        created = self.client.create_object(room, "o", orientation=start, max_speed=SPEED,
                                            position=position)
        self.assertTrue(created.at_target)
        with self.client.subscribe(room, ["o"]) as frames:
            got = self.client.set_target(room, "o", target)
            if resolved:
                self.assertSameRotation(got, expected, msg="SetTarget's resolved target")
            self.follow(frames, "o", start, expected)
        info = self.client.get_object(room, "o")
        self.assertTrue(info.at_target)
        self.assertSameRotation(info.orientation, expected)
        self.client.delete_room(room)

    # Each target form.
    def test_quaternion(self):
        n = math.sqrt(0.1 ** 2 + 0.7 ** 2 + 0.2 ** 2 + 0.6 ** 2)
        q = (0.1 / n, 0.7 / n, -0.2 / n, 0.6 / n)
        self.turn(Target.quaternion(q), q)

    def test_euler(self):
        expected = quat(cli("convert", "--euler", "YXZ", 80, -20, 10, "--degrees", "--to",
                            "quat")["quaternion"])
        self.turn(Target.euler("YXZ", 80, -20, 10, degrees=True), expected)

    def test_axis_angle(self):
        expected = quat(cli("convert", "--axis-angle", 1, 2, 0.5, 1.2, "--radians", "--to",
                            "quat")["quaternion"])
        self.turn(Target.axis_angle((1, 2, 0.5), 1.2), expected)

    def test_look_at_direction(self):
        expected = quat(cli("look-at", "--dir", 1, -0.5, -2, "--up", 0, 1, 0)["quaternion"])
        self.turn(Target.look_at_direction((1, -0.5, -2)), expected)

    def test_look_at_direction_minus_z(self):
        expected = quat(cli("look-at", "--dir", -3, 1, 1, "--forward", "-z")["quaternion"])
        self.turn(Target.look_at_direction((-3, 1, 1), forward="-z"), expected)

    def test_look_at_point(self):
        expected = quat(cli("look-at", "--from", 1, 2, 3, "--to", 4, 0, -1)["quaternion"])
        self.turn(Target.look_at_point((4, 0, -1)), expected, position=(1, 2, 3))

    def test_relative_world_and_local(self):
        start = quat(cli("convert", "--euler", "YXZ", 30, 10, 0, "--degrees", "--to",
                         "quat")["quaternion"])
        rotation = Target.axis_angle((0, 0, 1), 50, degrees=True)
        r = quat(cli("convert", "--axis-angle", 0, 0, 1, 50, "--degrees", "--to", "quat")["quaternion"])
        # world: target = rotation * target (compose applies the first given first).
        world = quat(cli("compose", *start, *r)["quaternion"])
        local = quat(cli("compose", *r, *start)["quaternion"])
        self.assertGreater(angle_between(world, local), 0.1)  # the frames differ here
        self.turn(Target.relative(rotation, "world"), world, start=start, resolved=False)
        self.turn(Target.relative(rotation, "local"), local, start=start, resolved=False)

    def test_snap_sets_the_orientation_in_one_tick(self):
        room = self.new_room()
        self.client.create_object(room, "o", max_speed=0.1)
        goal = quat(cli("convert", "--euler", "xyz", 0, 170, 0, "--degrees", "--to",
                        "quat")["quaternion"])
        with self.client.subscribe(room, ["o"]) as frames:
            self.assertEqual(frames.next_frame(timeout=10).kind, "SNAPSHOT")
            self.client.set_target(room, "o", Target.euler("xyz", 0, 170, 0, degrees=True).snapped())
            for _ in range(60):
                frame = frames.next_frame(timeout=10)
                if "o" in frame.objects:
                    self.assertSameRotation(frame.objects["o"].orientation, goal)
                    break
            else:
                self.fail("no frame carried the snap")
        self.assertTrue(self.client.get_object(room, "o").at_target)

    def test_euler_angles_in_frames_match_the_cpp_conversion(self):
        room = self.new_room()
        start = quat(cli("convert", "--euler", "YXZ", 40, 25, -5, "--degrees", "--to",
                         "quat")["quaternion"])
        self.client.create_object(room, "o", orientation=start)
        with self.client.subscribe(room, euler_sequence="YXZ") as frames:
            snapshot = frames.next_frame(timeout=10)
        self.assertEqual(snapshot.kind, "SNAPSHOT")
        state = snapshot.objects["o"]
        want = cli("convert", "--quat", *state.orientation, "--degrees", "--to", "euler:YXZ")
        self.assertEqual(state.euler.sequence, "YXZ")
        for got, exp in zip(state.euler.angles, want["euler"]["angles"]):
            self.assertAlmostEqual(got, exp, delta=1e-4)

    # The streams.
    def test_sync_pushes_targets_and_streams_frames_on_one_stream(self):
        room = self.new_room()
        self.client.create_object(room, "o", max_speed=SPEED)
        expected = quat(cli("convert", "--axis-angle", 0, 1, 0, 1.0, "--radians", "--to",
                            "quat")["quaternion"])
        with self.client.sync(room, ["o"]) as stream:
            self.assertEqual(stream.next_frame(timeout=10).kind, "SNAPSHOT")
            stream.send({"o": Target.axis_angle((0, 1, 0), 1.0)})
            self.follow(stream, "o", (0.0, 0.0, 0.0, 1.0), expected)
            stream.close()
            # Half-closed: the server ends the stream with OK (bounded read).
            for _ in range(600):
                if stream.next_frame(timeout=10) is None:
                    break
            else:
                self.fail("the stream did not end after close()")

    def test_push_targets_counts_and_a_bad_target_ends_the_stream(self):
        room = self.new_room()
        for name in ("a", "b"):
            self.client.create_object(room, name, max_speed=SPEED)
        with self.client.push_targets(room) as pusher:
            pusher.send({"a": Target.axis_angle((1, 0, 0), 0.3)})
            pusher.send([("b", Target.axis_angle((0, 1, 0), 0.3)),
                         ("a", Target.axis_angle((0, 0, 1), 0.3))])
        self.assertEqual(pusher.close(), 3)
        pusher = self.client.push_targets(room)
        pusher.send({"a": Target.quaternion((0, 0, 0, 1))})
        pusher.send({"a": Target.quaternion((float("nan"), 0, 0, 1))})
        with self.assertRaises(rc.InvalidArgumentError) as e:
            pusher.close(timeout=10)
        self.assertIn("nan", e.exception.details.lower())

    def test_batch_is_all_or_nothing(self):
        room = self.new_room()
        self.client.create_object(room, "a", max_speed=SPEED)
        self.assertEqual(self.client.batch_set_targets(
            room, {"a": Target.axis_angle((1, 0, 0), 0.2)}), 1)
        with self.assertRaises(rc.NotFoundError) as e:
            self.client.batch_set_targets(room, [("a", Target.axis_angle((1, 0, 0), 0.4)),
                                                 ("ghost", Target.axis_angle((1, 0, 0), 0.4))])
        self.assertIn("ghost", e.exception.details)

    # Errors, with their codes and messages.
    def test_errors_have_codes_and_messages(self):
        with self.assertRaises(rc.NotFoundError) as e:
            self.client.get_room("no-such-room")
        self.assertIn("no-such-room", e.exception.details)
        room = self.new_room()
        with self.assertRaises(rc.AlreadyExistsError):
            self.client.create_room(room)
        self.client.create_object(room, "o", max_speed=1)
        with self.assertRaises(rc.AlreadyExistsError) as e:
            self.client.create_object(room, "o")
        self.assertIn("'o'", e.exception.details)
        with self.assertRaises(rc.InvalidArgumentError) as e:
            self.client.set_target(room, "o", Target.quaternion((0, 0, 0, 0)))
        self.assertIn("quaternion", e.exception.details)
        with self.assertRaises(rc.InvalidArgumentError) as e:
            self.client.set_target(room, "o", Target.euler("XYQ", 0, 0, 0))
        self.assertIn("XYQ", e.exception.details)
        with self.assertRaises(rc.InvalidArgumentError) as e:
            self.client.create_object(room, "p", max_speed=-1)
        self.assertIn("max_speed", e.exception.details)
        with self.assertRaises(rc.NotFoundError) as e:
            self.client.set_target(room, "nobody", Target.quaternion((0, 0, 0, 1)))
        self.assertIn("nobody", e.exception.details)
        with self.assertRaises(rc.NotFoundError):
            with self.client.subscribe("no-such-room") as frames:
                frames.next_frame(timeout=10)
        # Nothing rejected changed anything.
        self.assertEqual([o.object_id for o in self.client.list_objects(room)], ["o"])
        self.assertTrue(self.client.get_object(room, "o").at_target)

    def test_client_side_checks_name_the_argument(self):
        with self.assertRaises(ValueError):
            Target.quaternion((0, 0, 1))
        with self.assertRaises(ValueError):
            Target.relative(Target.look_at_direction((0, 0, 1)))
        with self.assertRaises(ValueError):
            Target.look_at_direction((0, 0, 1), forward="z")

    # Rooms and objects, paging.
    def test_listing_pages_through_everything(self):
        room = self.new_room()
        for i in range(7):
            self.client.create_object(room, f"o{i}", owner="p1" if i % 2 else "",
                                      position=(i, 0, 0) if i == 3 else None)
        objects = list(self.client.list_objects(room, page_size=3))
        self.assertEqual([o.object_id for o in objects], [f"o{i}" for i in range(7)])
        self.assertEqual(objects[1].owner, "p1")
        self.assertEqual(objects[3].position, (3.0, 0.0, 0.0))
        self.assertIsNone(objects[0].position)
        self.assertIn(room, [r.room_id for r in self.client.list_rooms(page_size=1)])
        self.assertEqual(self.client.get_room(room).object_count, 7)
        self.client.delete_object(room, "o0")
        with self.assertRaises(rc.NotFoundError):
            self.client.get_object(room, "o0")
        self.client.set_speed(room, "o1", 2.5)  # a command: applies at the next tick
        wait_for(lambda: self.client.get_object(room, "o1").max_speed == 2.5, timeout=10,
                 message="the new speed")

    # Health and reflection.
    def test_health_answers_serving(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("rotsync.v1.RotsyncService"), "SERVING")

    def test_reflection_lists_the_service(self):
        stub = reflection_pb2_grpc.ServerReflectionStub(self.server.channel())
        responses = stub.ServerReflectionInfo(
            iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=10)
        names = [s.name for r in responses for s in r.list_services_response.service]
        self.assertIn("rotsync.v1.RotsyncService", names)

    # The example.
    def test_the_example_runs(self):
        env = dict(os.environ)
        out = subprocess.run(
            ["/usr/bin/python3", os.path.join(ROOT, "client", "python", "examples", "demo.py"),
             "--server", self.server.listen, "--frames", "600"],
            capture_output=True, text=True, timeout=60, env=env)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("SNAPSHOT", out.stdout)
        self.assertIn("both arrived", out.stdout)


if __name__ == "__main__":
    unittest.main()
