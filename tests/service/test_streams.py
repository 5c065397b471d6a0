"""Subscribe and Sync streams: snapshot, deltas, ticks, times, Euler angles,
filters, Sync's protocol, and cancellation."""
import queue
import unittest

import grpc
from scipy.spatial.transform import Rotation

from rotsyncd import (Rotsyncd, ServerTestCase, angle_between, axis_angle_quat, metric, pb, q,
                      qt, ts_nanos, wait_for)


class SubscribeTest(ServerTestCase):
    def setUp(self):
        self.rid = self.room(tick_hz=50)
        self.orient = {}
        for i, oid in enumerate(["a", "b", "c", "d"]):
            self.orient[oid] = axis_angle_quat((1, i, 0.5), 0.2 * (i + 1))
            self.obj(self.rid, oid, speed=2.0, orientation=self.orient[oid])

    def test_snapshot_then_one_delta_per_tick(self):
        sub = self.subscribe(self.rid)
        snap = sub.next()
        self.assertEqual(snap.kind, pb.FRAME_KIND_SNAPSHOT)
        self.assertEqual(snap.room_id, self.rid)
        self.assertEqual(sorted(o.object_id for o in snap.objects), sorted(self.orient))
        for o in snap.objects:
            self.assertSameRotation(qt(o.orientation), self.orient[o.object_id])
        missed = self.missed_ticks(self.rid)
        self.stub.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id="b", target=pb.Target(
            quaternion=q(*axis_angle_quat((0, 0, 1), 2.0)))))
        frames = [snap] + [sub.next() for _ in range(30)]
        self.assertContiguous(frames, self.missed_ticks(self.rid) - missed)
        moved = [f for f in frames[1:] if f.objects]
        self.assertGreater(len(moved), 20)
        for f in frames[1:]:
            self.assertEqual(f.kind, pb.FRAME_KIND_DELTA)
            self.assertEqual([o.object_id for o in f.objects], ["b"] if f in moved else [])
        # Moving frames are consecutive ticks: b turns every tick.
        self.assertEqual([f.tick for f in moved], list(range(moved[0].tick,
                                                             moved[0].tick + len(moved))))

    def test_server_time_advances_by_period(self):
        sub = self.subscribe(self.rid)
        frames = [sub.next() for _ in range(26)]
        period_ns = 1e9 / 50
        for a, b in zip(frames, frames[1:]):
            dt = ts_nanos(b.server_time) - ts_nanos(a.server_time)
            self.assertAlmostEqual(dt, (b.tick - a.tick) * period_ns, delta=1000)
        # And it is the tick's scheduled time: tick * period after room start.
        t0 = ts_nanos(frames[0].server_time) - frames[0].tick * period_ns
        for f in frames:
            self.assertAlmostEqual(ts_nanos(f.server_time) - f.tick * period_ns, t0, delta=1000)

    def test_subset_filter(self):
        sub = self.subscribe(self.rid, ["c", "a"])
        snap = sub.next()
        self.assertEqual(sorted(o.object_id for o in snap.objects), ["a", "c"])
        everything = [pb.ObjectTarget(object_id=oid, target=pb.Target(
            quaternion=q(*axis_angle_quat((0, 1, 0), 1.5)))) for oid in "abcd"]
        self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(room_id=self.rid, targets=everything))
        self.obj(self.rid, "e")  # not in the subset
        self.stub.DeleteObject(pb.DeleteObjectRequest(room_id=self.rid, object_id="d"))
        seen = set()
        for _ in range(15):
            f = sub.next()
            self.assertEqual(list(f.removed_object_ids), [])
            seen |= {o.object_id for o in f.objects}
        self.assertEqual(seen, {"a", "c"})
        self.stub.DeleteObject(pb.DeleteObjectRequest(room_id=self.rid, object_id="c"))
        f = sub.next()
        while not f.removed_object_ids:
            f = sub.next()
        self.assertEqual(list(f.removed_object_ids), ["c"])

    def test_euler_sequence_matches_scipy(self):
        for seq in ("YXZ", "xyz", "ZXZ"):
            sub = self.subscribe(self.rid, euler_sequence=seq)
            snap = sub.next()
            for o in snap.objects:
                e = o.euler
                self.assertEqual(e.sequence, seq)
                self.assertEqual(e.unit, pb.ANGLE_UNIT_DEGREES)
                want = Rotation.from_quat(qt(o.orientation)).as_euler(seq, degrees=True)
                got = (e.first, e.second, e.third)
                back = Rotation.from_euler(seq, got, degrees=True).as_quat()
                self.assertSameRotation(tuple(back), qt(o.orientation), 1e-5)
                if not e.gimbal_lock:
                    for g, w in zip(got, want):
                        self.assertAlmostEqual(g, w, delta=1e-3, msg=f"{seq} {got} {want}")
            sub.call.cancel()
        # Without the option there are no Euler angles.
        f = self.subscribe(self.rid).next()
        self.assertFalse(any(o.HasField("euler") for o in f.objects))

    def test_unknown_object_in_subset(self):
        code, details = self.subscribe(self.rid, ["a", "nobody"]).wait_end()
        self.assertEqual(code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("nobody", details)

    def test_bad_euler_sequence(self):
        code, details = self.subscribe(self.rid, euler_sequence="XYX1").wait_end()
        self.assertEqual(code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("euler_sequence", details)


class IdleFramesTest(ServerTestCase):
    """An idle stream gets an empty frame every --idle-frame-interval-ms (a
    heartbeat), and every tick again once something moves."""
    FLAGS = ("--idle-frame-interval-ms", "100")  # 5 ticks at 50 Hz

    def test_heartbeats_when_idle_every_tick_when_moving(self):
        rid = self.room(tick_hz=50)
        self.obj(rid, "a", speed=2.0)
        sub = self.subscribe(rid)
        snap = sub.next()
        self.assertEqual(snap.kind, pb.FRAME_KIND_SNAPSHOT)
        beats = [sub.next() for _ in range(4)]
        for f in beats:
            self.assertEqual(f.kind, pb.FRAME_KIND_DELTA)
            self.assertEqual(list(f.objects), [])
        self.assertLessEqual(beats[0].tick - snap.tick, 5)
        self.assertEqual([b.tick - a.tick for a, b in zip(beats, beats[1:])], [5, 5, 5])
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a", target=pb.Target(
            quaternion=q(*axis_angle_quat((0, 0, 1), 1.0)))))
        moving = sub.next_with("a")
        frames = [moving] + [sub.next() for _ in range(10)]  # 1 rad at 2 rad/s: 25 ticks
        self.assertEqual([f.tick for f in frames], list(range(moving.tick, moving.tick + 11)))
        self.assertTrue(all(len(f.objects) == 1 for f in frames))

    def test_default_interval_is_one_second(self):
        server = Rotsyncd("--tick-hz", "50").start()
        self.addCleanup(server.kill)
        stub = server.stub()
        stub.CreateRoom(pb.CreateRoomRequest(room_id="idle"))
        frames = []
        for f in stub.Subscribe(pb.SubscribeRequest(room_id="idle"), timeout=10):
            frames.append(f.frame)
            if len(frames) == 3:
                break
        self.assertEqual(frames[2].tick - frames[1].tick, 50)


class SyncTest(ServerTestCase):
    def setUp(self):
        self.rid = self.room(tick_hz=60)
        self.obj(self.rid, "a", speed=30.0)

    def open(self):
        requests = queue.Queue()

        def gen():
            while True:
                item = requests.get()
                if item is None:
                    return
                yield item
        from rotsyncd import FrameReader
        return requests, FrameReader(self.stub.Sync(gen()))

    def test_push_and_frames_then_half_close_ok(self):
        requests, reader = self.open()
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        snap = reader.next()
        self.assertEqual(snap.kind, pb.FRAME_KIND_SNAPSHOT)
        target = axis_angle_quat((0, 1, 0), 0.25)  # 30 rad/s at 60 Hz: one tick
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[pb.ObjectTarget(
            object_id="a", target=pb.Target(quaternion=q(*target)))])))
        f = reader.next_with("a")
        self.assertSameRotation(qt(f.objects[0].orientation), target, 1e-6)
        requests.put(None)  # half-close
        code, details = reader.wait_end()
        self.assertEqual(code, grpc.StatusCode.OK, details)

    def test_first_message_must_subscribe(self):
        requests, reader = self.open()
        requests.put(pb.SyncRequest(targets=pb.SyncTargets()))
        code, details = reader.wait_end()
        requests.put(None)
        self.assertEqual(code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("message 0", details)
        self.assertIn("subscribe", details)

    def test_bad_targets_message_ends_it_naming_the_message(self):
        requests, reader = self.open()
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        reader.next()
        good = axis_angle_quat((1, 0, 0), 0.2)
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[pb.ObjectTarget(
            object_id="a", target=pb.Target(quaternion=q(*good)))])))
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[pb.ObjectTarget(
            object_id="a", target=pb.Target(quaternion=q(0, 0, 0, 0)))])))
        code, details = reader.wait_end()
        requests.put(None)
        self.assertEqual(code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("message 2", details)
        self.assertIn("targets.targets[0].target.quaternion", details)
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(qt(self.get(self.rid, "a").target), good)

    def test_second_subscribe_rejected(self):
        requests, reader = self.open()
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        reader.next()
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        code, details = reader.wait_end()
        requests.put(None)
        self.assertEqual(code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("message 1", details)


class CancelTest(unittest.TestCase):
    def test_cancel_frees_the_stream(self):
        server = Rotsyncd("--max-streams", "1").start()
        try:
            stub = server.stub()
            stub.CreateRoom(pb.CreateRoomRequest(room_id="c"))
            stub.CreateObject(pb.CreateObjectRequest(room_id="c", object_id="a"))

            def open_streams():
                return metric(server.metrics(), "rotsync_open_streams", kind="subscribe")
            base = open_streams()
            from rotsyncd import FrameReader
            for _ in range(3):
                reader = FrameReader(stub.Subscribe(pb.SubscribeRequest(room_id="c")))
                self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
                reader.next()  # mid-stream
                self.assertEqual(open_streams(), base + 1)
                reader.call.cancel()
                code, _ = reader.wait_end()
                self.assertEqual(code, grpc.StatusCode.CANCELLED)
                wait_for(lambda: open_streams() == base, 5, "open_streams back to its value")
            m = server.metrics()
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="Subscribe", code="CANCELLED"),
                             3)
        finally:
            server.kill()


if __name__ == "__main__":
    unittest.main()
