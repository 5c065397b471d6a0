"""The error contract (rotsync.proto, Errors): exact codes, messages naming
the field and value, nothing changed by a rejected request, limits, batch
all-or-nothing, PushTargets, and rotsyncd's own bad settings."""
import socket
import subprocess
import unittest

import grpc

from rotsyncd import (ROTSYNCD, ServerTestCase, axis_angle_quat, metric, pb, q, qt,
                      wait_for)

INVALID = grpc.StatusCode.INVALID_ARGUMENT
NAN, INF = float("nan"), float("inf")
V = pb.Vector3
RAD = pb.ANGLE_UNIT_RADIANS

# (name, target, code, substrings the message must contain)
BAD_TARGETS = [
    ("nan component", pb.Target(quaternion=q(NAN, 0, 0, 1)), INVALID,
     ["target.quaternion", "NaN"]),
    ("inf component", pb.Target(quaternion=q(0, INF, 0, 1)), INVALID,
     ["target.quaternion", "inf"]),
    ("zero quaternion", pb.Target(quaternion=q(0, 0, 0, 0)), INVALID,
     ["target.quaternion", "zero", "w=0"]),
    ("far from unit", pb.Target(quaternion=q(0, 0, 0, 1.2)), INVALID,
     ["target.quaternion", "1.2"]),
    ("under unit", pb.Target(quaternion=q(0, 0.9, 0, 0)), INVALID,
     ["target.quaternion", "0.9"]),
    ("zero axis", pb.Target(axis_angle=pb.AxisAngle(axis=V(), angle=1, unit=RAD)), INVALID,
     ["target.axis_angle.axis", "(0, 0, 0)"]),
    ("nan angle", pb.Target(axis_angle=pb.AxisAngle(axis=V(x=1), angle=NAN, unit=RAD)), INVALID,
     ["target.axis_angle.angle", "NaN"]),
    ("unspecified unit", pb.Target(axis_angle=pb.AxisAngle(axis=V(x=1), angle=1)), INVALID,
     ["target.axis_angle.unit", "ANGLE_UNIT_UNSPECIFIED"]),
    ("euler unspecified unit", pb.Target(euler=pb.EulerAngles(sequence="XYZ")), INVALID,
     ["target.euler.unit", "ANGLE_UNIT_UNSPECIFIED"]),
    ("zero direction", pb.Target(look_at_direction=pb.LookAtDirection(direction=V())), INVALID,
     ["target.look_at_direction.direction", "(0, 0, 0)"]),
    ("zero up", pb.Target(look_at_direction=pb.LookAtDirection(direction=V(z=1), up=V())),
     INVALID, ["target.look_at_direction.up"]),
    ("nan direction", pb.Target(look_at_direction=pb.LookAtDirection(direction=V(x=NAN))),
     INVALID, ["target.look_at_direction.direction", "NaN"]),
    ("unknown sequence", pb.Target(euler=pb.EulerAngles(sequence="XXY", unit=RAD)), INVALID,
     ["target.euler.sequence", "XXY"]),
    ("bad letters", pb.Target(euler=pb.EulerAngles(sequence="abc", unit=RAD)), INVALID,
     ["target.euler.sequence", "abc"]),
    ("nan euler", pb.Target(euler=pb.EulerAngles(sequence="xyz", second=NAN, unit=RAD)),
     INVALID, ["target.euler.second", "NaN"]),
    ("no kind", pb.Target(), INVALID, ["target"]),
    ("relative no frame", pb.Target(relative=pb.RelativeRotation(quaternion=q(0, 0, 0, 1))),
     INVALID, ["target.relative.frame", "RELATIVE_FRAME_UNSPECIFIED"]),
    ("relative bad quaternion", pb.Target(relative=pb.RelativeRotation(
        quaternion=q(0, 0, 0, 0), frame=pb.RELATIVE_FRAME_WORLD)), INVALID,
     ["target.relative.quaternion"]),
]


class ErrorsTest(ServerTestCase):
    FLAGS = ("--max-id-bytes", "16")

    def setUp(self):
        self.rid = self.room()
        self.obj(self.rid, "a", speed=2.0, orientation=axis_angle_quat((0, 1, 0), 0.4),
                 position=(1, 2, 3))
        self.obj(self.rid, "b", speed=1.0)

    def state(self):
        """Everything a rejected request could have changed, after 2 ticks."""
        self.wait_ticks(self.rid, 2)
        objects = list(self.stub.ListObjects(pb.ListObjectsRequest(room_id=self.rid)).objects)
        rooms = []
        for r in self.stub.ListRooms(pb.ListRoomsRequest(page_size=1000)).rooms:
            r.ClearField("last_tick")
            r.ClearField("missed_ticks")
            r.ClearField("moving_count")  # other tests turn objects
            rooms.append(r)
        return objects, rooms

    def assertRejected(self, code, fn, request, contains):
        before = self.state()
        details = self.assertRpcError(code, fn, request, contains=contains)
        self.assertEqual(self.state(), before, f"state changed by a rejected {request}")
        return details

    def test_bad_targets(self):
        before = self.state()
        for name, target, code, contains in BAD_TARGETS:
            with self.subTest(name):
                self.assertRpcError(code, self.stub.SetTarget, pb.SetTargetRequest(
                    room_id=self.rid, object_id="a", target=target), contains=contains)
        self.assertEqual(self.state(), before)

    def test_missing_target(self):
        self.assertRejected(INVALID, self.stub.SetTarget,
                            pb.SetTargetRequest(room_id=self.rid, object_id="a"), ["target"])

    def test_speeds(self):
        for speed, shown in ((-1.0, "-1"), (NAN, "NaN"), (INF, "inf")):
            with self.subTest(speed):
                self.assertRejected(INVALID, self.stub.SetObjectSpeed, pb.SetObjectSpeedRequest(
                    room_id=self.rid, object_id="a", max_speed_rad_per_s=speed),
                    ["max_speed_rad_per_s", shown])
                self.assertRejected(INVALID, self.stub.CreateObject, pb.CreateObjectRequest(
                    room_id=self.rid, object_id="new", max_speed_rad_per_s=speed),
                    ["max_speed_rad_per_s", shown])

    def test_create_object_bad_fields(self):
        self.assertRejected(INVALID, self.stub.CreateObject, pb.CreateObjectRequest(
            room_id=self.rid, object_id="new", orientation=q(0, 0, 0, 2)),
            ["orientation", "2"])
        self.assertRejected(INVALID, self.stub.CreateObject, pb.CreateObjectRequest(
            room_id=self.rid, object_id="new", position=V(x=NAN)), ["position", "NaN"])
        self.assertRejected(INVALID, self.stub.CreateObject, pb.CreateObjectRequest(
            room_id=self.rid, object_id="new", owner="x" * 17), ["owner", "17"])

    def test_tick_hz_out_of_range(self):
        for hz, shown in ((0.5, "0.5"), (241, "241"), (NAN, "NaN"), (-5, "-5")):
            with self.subTest(hz):
                self.assertRejected(INVALID, self.stub.CreateRoom,
                                    pb.CreateRoomRequest(room_id="hz-room", tick_hz=hz),
                                    ["tick_hz", shown])

    def test_bad_ids(self):
        cases = [("", ["room_id", "empty"]), ("x" * 17, ["room_id", "17", "16"]),
                 ("a\nb", ["room_id", "control", "\\n"]), ("a\x7fb", ["room_id", "control"])]
        for rid, contains in cases:
            with self.subTest(rid):
                self.assertRejected(INVALID, self.stub.CreateRoom,
                                    pb.CreateRoomRequest(room_id=rid), contains)
        exactly = "y" * 16  # at the limit: accepted
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=exactly))
        self.stub.DeleteRoom(pb.DeleteRoomRequest(room_id=exactly))
        for oid, contains in (("", ["object_id", "empty"]), ("z" * 17, ["object_id", "17"]),
                              ("o\tx", ["object_id", "control"])):
            with self.subTest(oid):
                self.assertRejected(INVALID, self.stub.CreateObject,
                                    pb.CreateObjectRequest(room_id=self.rid, object_id=oid),
                                    contains)
                self.assertRejected(INVALID, self.stub.SetTarget, pb.SetTargetRequest(
                    room_id=self.rid, object_id=oid, target=pb.Target(quaternion=q(0, 0, 0, 1))),
                    contains)

    def test_not_found(self):
        ok_target = pb.Target(quaternion=q(0, 0, 0, 1))
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.GetRoom,
                            pb.GetRoomRequest(room_id="ghost"), ["ghost"])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.CreateObject,
                            pb.CreateObjectRequest(room_id="ghost", object_id="x"), ["ghost"])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.SetTarget, pb.SetTargetRequest(
            room_id="ghost", object_id="a", target=ok_target), ["ghost"])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="ghost", target=ok_target), ["ghost", self.rid])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.SetObjectSpeed,
                            pb.SetObjectSpeedRequest(room_id=self.rid, object_id="ghost",
                                                     max_speed_rad_per_s=1), ["ghost"])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.GetObject,
                            pb.GetObjectRequest(room_id=self.rid, object_id="ghost"), ["ghost"])
        self.assertRejected(grpc.StatusCode.NOT_FOUND, self.stub.DeleteObject,
                            pb.DeleteObjectRequest(room_id=self.rid, object_id="ghost"),
                            ["ghost"])
        reader = self.subscribe(self.rid, ["a", "ghost"])
        code, details = reader.wait_end()
        self.assertEqual(code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("ghost", details)
        self.assertIn("object_ids", details)
        code, details = self.subscribe("ghost").wait_end()
        self.assertEqual(code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("ghost", details)

    def test_already_exists(self):
        self.assertRejected(grpc.StatusCode.ALREADY_EXISTS, self.stub.CreateRoom,
                            pb.CreateRoomRequest(room_id=self.rid), [self.rid])
        self.assertRejected(grpc.StatusCode.ALREADY_EXISTS, self.stub.CreateObject,
                            pb.CreateObjectRequest(room_id=self.rid, object_id="a"), ["'a'"])

    def test_batch_all_or_nothing(self):
        good = axis_angle_quat((1, 0, 0), 1.0)
        for k, bad, code, contains in (
                (2, pb.ObjectTarget(object_id="b", target=pb.Target(quaternion=q(0, 0, 0, 3))),
                 INVALID, ["targets[2].target.quaternion", "3"]),
                (1, pb.ObjectTarget(object_id="nobody", target=pb.Target(quaternion=q(0, 0, 0, 1))),
                 grpc.StatusCode.NOT_FOUND, ["targets[1].object_id", "nobody"]),
                (3, pb.ObjectTarget(object_id="b", target=pb.Target(look_at_point=pb.LookAtPoint(
                    point=V(x=1)))), grpc.StatusCode.FAILED_PRECONDITION,
                 ["targets[3].target.look_at_point", "position"]),
                (0, pb.ObjectTarget(object_id="", target=pb.Target(quaternion=q(0, 0, 0, 1))),
                 INVALID, ["targets[0].object_id", "empty"])):
            with self.subTest(k=k):
                entries = [pb.ObjectTarget(object_id=oid, target=pb.Target(quaternion=q(*good)))
                           for oid in ("a", "b", "a", "b")]
                entries[k] = bad
                self.assertRejected(code, self.stub.BatchSetTargets,
                                    pb.BatchSetTargetsRequest(room_id=self.rid, targets=entries),
                                    contains)

    def test_push_targets_bad_message_keeps_earlier(self):
        t1 = axis_angle_quat((0, 0, 1), 0.7)
        t2 = axis_angle_quat((1, 0, 0), 0.3)

        def requests():
            yield pb.PushTargetsRequest(room_id=self.rid, targets=[
                pb.ObjectTarget(object_id="a", target=pb.Target(quaternion=q(*t1)))])
            yield pb.PushTargetsRequest(room_id=self.rid, targets=[
                pb.ObjectTarget(object_id="b", target=pb.Target(quaternion=q(*t2)))])
            yield pb.PushTargetsRequest(room_id=self.rid, targets=[
                pb.ObjectTarget(object_id="b", target=pb.Target(quaternion=q(*t1))),
                pb.ObjectTarget(object_id="a", target=pb.Target(quaternion=q(NAN, 0, 0, 1)))])
            yield pb.PushTargetsRequest(room_id=self.rid, targets=[
                pb.ObjectTarget(object_id="b", target=pb.Target(quaternion=q(0, 0, 0, 1)))])

        details = self.assertRpcError(INVALID, self.stub.PushTargets, requests(), timeout=10)
        self.assertIn("message 2", details)
        self.assertIn("targets[1].target.quaternion", details)
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(qt(self.get(self.rid, "a").target), t1)
        self.assertSameRotation(qt(self.get(self.rid, "b").target), t2)

    def test_push_targets_ok(self):
        targets = [axis_angle_quat((0, 1, 0), 0.1 * i) for i in range(1, 6)]
        resp = self.stub.PushTargets(iter([pb.PushTargetsRequest(room_id=self.rid, targets=[
            pb.ObjectTarget(object_id="a", target=pb.Target(quaternion=q(*t))),
            pb.ObjectTarget(object_id="b", target=pb.Target(quaternion=q(*t)))])
            for t in targets]), timeout=10)
        self.assertEqual(resp.accepted_count, 10)
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(qt(self.get(self.rid, "b").target), targets[-1])

    def test_push_targets_unknown_room(self):
        details = self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.PushTargets, iter([
            pb.PushTargetsRequest(room_id="ghost", targets=[pb.ObjectTarget(
                object_id="a", target=pb.Target(quaternion=q(0, 0, 0, 1)))])]), timeout=10)
        self.assertIn("message 0", details)
        self.assertIn("ghost", details)


class LimitsTest(ServerTestCase):
    FLAGS = ("--max-rooms", "3", "--max-objects-per-room", "3", "--max-streams", "2",
             "--max-batch-targets", "4")

    def test_limits(self):
        exhausted = grpc.StatusCode.RESOURCE_EXHAUSTED
        rooms = [self.room() for _ in range(3)]
        details = self.assertRpcError(exhausted, self.stub.CreateRoom,
                                      pb.CreateRoomRequest(room_id="fourth"))
        self.assertIn("--max-rooms", details)
        self.assertEqual(len(self.stub.ListRooms(pb.ListRoomsRequest()).rooms), 3)
        rid = rooms[0]
        for oid in "abc":
            self.obj(rid, oid)
        details = self.assertRpcError(exhausted, self.stub.CreateObject,
                                      pb.CreateObjectRequest(room_id=rid, object_id="d"))
        self.assertIn("maximum", details)
        self.assertIn(rid, details)
        self.assertEqual(len(self.stub.ListObjects(pb.ListObjectsRequest(room_id=rid)).objects), 3)
        # Batch: 4 accepted, 5 refused (and nothing of it applied).
        t = pb.Target(quaternion=q(*axis_angle_quat((0, 1, 0), 0.5)))
        self.assertEqual(self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(
            room_id=rid, targets=[pb.ObjectTarget(object_id="a", target=t)] * 4)).accepted_count, 4)
        t2 = pb.Target(quaternion=q(*axis_angle_quat((1, 0, 0), 0.5)))
        details = self.assertRpcError(exhausted, self.stub.BatchSetTargets,
                                      pb.BatchSetTargetsRequest(room_id=rid, targets=[
                                          pb.ObjectTarget(object_id="b", target=t2)] * 5))
        self.assertIn("--max-batch-targets", details)
        self.assertIn("targets", details)
        self.wait_ticks(rid, 2)
        self.assertEqual(qt(self.get(rid, "b").target), (0.0, 0.0, 0.0, 1.0))
        # Streams: two open, the third refused; a slot frees on cancel.
        s1, s2 = self.subscribe(rid), self.subscribe(rid)
        s1.next(), s2.next()
        s3 = self.subscribe(rid)
        code, details = s3.wait_end()
        self.assertEqual(code, exhausted)
        self.assertIn("--max-streams", details)
        s1.call.cancel()
        s1.wait_end()
        wait_for(lambda: metric(self.server.metrics(), "rotsync_open_streams",
                                kind="subscribe") == 1, 5, "the cancelled stream to close")
        s4 = self.subscribe(rid)
        self.assertEqual(s4.next().kind, pb.FRAME_KIND_SNAPSHOT)


class BadSettingsTest(unittest.TestCase):
    def run_bad(self, *flags):
        env = {"PATH": "/usr/bin:/bin"}
        return subprocess.run([ROTSYNCD, "--listen", "127.0.0.1:0", "--metrics-listen",
                               "127.0.0.1:0", *flags], capture_output=True, text=True,
                              timeout=10, env=env)

    def test_tick_hz_out_of_range_exits_2(self):
        r = self.run_bad("--tick-hz", "500")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--tick-hz", r.stderr)
        self.assertIn("500", r.stderr)
        self.assertEqual(r.stdout.strip(), "")

    def test_port_in_use_exits_1(self):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            s.listen()
            port = s.getsockname()[1]
            r = self.run_bad("--listen", f"127.0.0.1:{port}")
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn(str(port), r.stderr)
        self.assertNotIn('"ready"', r.stdout)


if __name__ == "__main__":
    unittest.main()
