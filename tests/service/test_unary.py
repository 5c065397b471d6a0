"""Unary RPCs of rotsync.v1.RotsyncService, health, reflection and metrics."""
import random
import time
import unittest

import grpc

from rotsyncd import (SERVICE_NAME, Rotsyncd, ServerTestCase, angle_between, axis_angle_quat,
                      health_pb2, health_pb2_grpc, metric, pb, q, qt, reflection_pb2,
                      reflection_pb2_grpc, ticks_to_arrive, ts_nanos, wait_for)


class RoomsTest(ServerTestCase):
    FLAGS = ("--tick-hz", "50")

    def test_create_room_default_rate_and_create_time(self):
        before = time.time_ns()
        room = self.stub.CreateRoom(pb.CreateRoomRequest(room_id=self.unique())).room
        after = time.time_ns()
        self.assertEqual(room.tick_hz, 50.0)  # the server's --tick-hz
        self.assertEqual(room.object_count, 0)
        self.assertTrue(room.HasField("create_time"))
        # Server wall clock, same machine: within the call (1 s slack).
        self.assertGreaterEqual(ts_nanos(room.create_time), before - 1_000_000_000)
        self.assertLessEqual(ts_nanos(room.create_time), after + 1_000_000_000)

    def test_create_room_explicit_rate_and_get(self):
        rid = self.unique()
        created = self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid, tick_hz=120)).room
        self.assertEqual(created.tick_hz, 120.0)
        got = self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room
        self.assertEqual(got.room_id, rid)
        self.assertEqual(got.tick_hz, 120.0)
        self.assertEqual(got.create_time, created.create_time)
        # It ticks: last_tick advances.
        t0 = got.last_tick
        wait_for(lambda: self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room.last_tick > t0 + 3,
                 5, "room ticks")

    def test_room_counts(self):
        rid = self.room()
        self.obj(rid, "a", speed=1.0)
        self.obj(rid, "b", speed=1.0)
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a", target=pb.Target(
            quaternion=q(*axis_angle_quat((0, 1, 0), 3.0)))))
        room = wait_for(lambda: (lambda r: r if r.moving_count == 1 else None)(
            self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room), 5, "moving_count 1")
        self.assertEqual(room.object_count, 2)

    def test_list_rooms_paging(self):
        # A server of its own, so the listing holds exactly these rooms.
        server = Rotsyncd().start()
        try:
            stub = server.stub()
            rng = random.Random(7)
            ids = [f"room-{rng.randrange(10**6):06d}-{i}" for i in range(23)]
            for rid in ids:
                stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
            for page_size in (1, 5, 23, 100):
                seen, token, pages = [], "", 0
                while True:
                    resp = stub.ListRooms(pb.ListRoomsRequest(page_size=page_size,
                                                              page_token=token))
                    self.assertLessEqual(len(resp.rooms), page_size)
                    seen += [r.room_id for r in resp.rooms]
                    pages += 1
                    token = resp.next_page_token
                    if not token:
                        break
                self.assertEqual(seen, sorted(ids), page_size)
                self.assertEqual(pages, -(-len(ids) // page_size), page_size)
            # page_size 0 means 100: everything in one page.
            resp = stub.ListRooms(pb.ListRoomsRequest())
            self.assertEqual([r.room_id for r in resp.rooms], sorted(ids))
            self.assertEqual(resp.next_page_token, "")
            for bad in ("nonsense", "r1.!!!", "r2.YQ"):
                with self.assertRaises(grpc.RpcError) as cm:
                    stub.ListRooms(pb.ListRoomsRequest(page_token=bad))
                self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
                self.assertIn("page_token", cm.exception.details())
            with self.assertRaises(grpc.RpcError) as cm:
                stub.ListRooms(pb.ListRoomsRequest(page_size=1001))
            self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
            self.assertIn("page_size", cm.exception.details())
            self.assertIn("1001", cm.exception.details())
        finally:
            server.kill()

    def test_delete_room_ends_subscriptions_not_found(self):
        rid = self.room()
        self.obj(rid, "a")
        readers = [self.subscribe(rid), self.subscribe(rid, ["a"])]
        for r in readers:
            self.assertEqual(r.next().kind, pb.FRAME_KIND_SNAPSHOT)
        self.stub.DeleteRoom(pb.DeleteRoomRequest(room_id=rid))
        for r in readers:
            code, details = r.wait_end(5)
            self.assertEqual(code, grpc.StatusCode.NOT_FOUND, details)
            self.assertIn(rid, details)
        self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.GetRoom,
                            pb.GetRoomRequest(room_id=rid), contains=[rid])
        self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.DeleteRoom,
                            pb.DeleteRoomRequest(room_id=rid), contains=[rid])
        # The id is free again.
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        self.assertEqual(self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room.object_count, 0)


class ObjectsTest(ServerTestCase):
    FLAGS = ("--tick-hz", "60")

    def test_create_object_all_fields(self):
        rid = self.room()
        o0 = axis_angle_quat((1, 2, 3), 0.7)
        created = self.stub.CreateObject(pb.CreateObjectRequest(
            room_id=rid, object_id="ship-1", orientation=q(*o0), max_speed_rad_per_s=2.5,
            owner="player-7", position=pb.Vector3(x=1.5, y=-2, z=3))).object
        for o in (created, self.get(rid, "ship-1")):
            self.assertEqual(o.object_id, "ship-1")
            self.assertSameRotation(qt(o.orientation), o0, 1e-6)
            self.assertSameRotation(qt(o.target), o0, 1e-6)
            self.assertTrue(o.at_target)
            self.assertEqual(o.max_speed_rad_per_s, 2.5)
            self.assertEqual(o.owner, "player-7")
            self.assertTrue(o.HasField("position"))
            self.assertEqual((o.position.x, o.position.y, o.position.z), (1.5, -2.0, 3.0))

    def test_create_object_defaults(self):
        rid = self.room()
        o = self.stub.CreateObject(pb.CreateObjectRequest(room_id=rid, object_id="plain")).object
        self.assertEqual(qt(o.orientation), (0.0, 0.0, 0.0, 1.0))
        self.assertTrue(o.at_target)
        self.assertEqual(o.max_speed_rad_per_s, 0.0)
        self.assertEqual(o.owner, "")
        self.assertFalse(o.HasField("position"))
        # Speed 0 holds it still, even with a target.
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="plain", target=pb.Target(
            quaternion=q(*axis_angle_quat((0, 0, 1), 1.0)))))
        self.wait_ticks(rid, 3)
        o = self.get(rid, "plain")
        self.assertEqual(qt(o.orientation), (0.0, 0.0, 0.0, 1.0))
        self.assertFalse(o.at_target)

    def test_get_object_after_turning(self):
        rid = self.room(tick_hz=60)
        self.obj(rid, "a", speed=6.0)
        target = axis_angle_quat((0, 1, 0), 1.05)  # 10.5 steps: no rounding tie
        sub = self.subscribe(rid, ["a"])
        sub.next()  # snapshot
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a",
                                                target=pb.Target(quaternion=q(*target))))
        n = ticks_to_arrive(1.05, 6.0 / 60)  # 11
        frames = [sub.next_with("a") for _ in range(n)]
        last = frames[-1]
        self.assertSameRotation(qt(last.objects[0].orientation), target, 1e-5)
        o = wait_for(lambda: (lambda o: o if o.at_target else None)(self.get(rid, "a")), 5,
                     "at_target")
        self.assertSameRotation(qt(o.orientation), target, 1e-5)
        self.assertSameRotation(qt(o.target), target, 1e-6)
        self.assertEqual(o.last_changed_tick, last.tick)
        # Mid-turn state: a fresh turn, read before arrival.
        back = (0.0, 0.0, 0.0, 1.0)
        self.stub.SetObjectSpeed(pb.SetObjectSpeedRequest(room_id=rid, object_id="a",
                                                          max_speed_rad_per_s=0.6))
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a",
                                                target=pb.Target(quaternion=q(*back))))
        f = sub.next_with("a")
        mid = self.get(rid, "a")
        self.assertFalse(mid.at_target)
        self.assertSameRotation(qt(mid.target), back, 1e-6)
        self.assertGreater(angle_between(qt(mid.orientation), back), 0.5)
        self.assertGreaterEqual(mid.last_changed_tick, f.tick)

    def test_set_object_speed_changes_step(self):
        rid = self.room(tick_hz=60)
        self.obj(rid, "a", speed=0.6)
        sub = self.subscribe(rid, ["a"])
        sub.next()
        self.stub.SetObjectSpeed(pb.SetObjectSpeedRequest(room_id=rid, object_id="a",
                                                          max_speed_rad_per_s=3.0))
        self.wait_ticks(rid, 2)  # from the next tick on
        self.assertAlmostEqual(self.get(rid, "a").max_speed_rad_per_s, 3.0, places=6)
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a", target=pb.Target(
            quaternion=q(*axis_angle_quat((1, 0, 0), 2.0)))))
        prev = (0.0, 0.0, 0.0, 1.0)
        for _ in range(3):
            f = sub.next_with("a")
            cur = qt(f.objects[0].orientation)
            self.assertAlmostEqual(angle_between(prev, cur), 3.0 / 60, delta=1e-5)
            prev = cur

    def test_list_objects_paging(self):
        rid = self.room()
        rng = random.Random(11)
        ids = [f"o{rng.randrange(10**5):05d}-{i}" for i in range(37)]
        for oid in ids:
            self.obj(rid, oid)
        for page_size in (1, 4, 37, 1000):
            seen, token = [], ""
            while True:
                resp = self.stub.ListObjects(pb.ListObjectsRequest(
                    room_id=rid, page_size=page_size, page_token=token))
                self.assertLessEqual(len(resp.objects), page_size)
                seen += [o.object_id for o in resp.objects]
                token = resp.next_page_token
                if not token:
                    break
            self.assertEqual(seen, sorted(ids), page_size)
        self.assertEqual([o.object_id for o in self.stub.ListObjects(
            pb.ListObjectsRequest(room_id=rid)).objects], sorted(ids))
        details = self.assertRpcError(
            grpc.StatusCode.INVALID_ARGUMENT, self.stub.ListObjects,
            pb.ListObjectsRequest(room_id=rid, page_token="garbage"), contains=["page_token"])
        self.assertNotEqual(details, "")
        self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.ListObjects,
                            pb.ListObjectsRequest(room_id="no-such-room"),
                            contains=["no-such-room"])

    def test_delete_object_in_next_frame(self):
        rid = self.room()
        self.obj(rid, "keep")
        self.obj(rid, "gone")
        sub = self.subscribe(rid)
        snap = sub.next()
        self.assertEqual(sorted(o.object_id for o in snap.objects), ["gone", "keep"])
        self.stub.DeleteObject(pb.DeleteObjectRequest(room_id=rid, object_id="gone"))
        f = sub.next()
        while not f.removed_object_ids:
            f = sub.next()
        self.assertEqual(list(f.removed_object_ids), ["gone"])
        self.assertEqual(f.kind, pb.FRAME_KIND_DELTA)
        self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.GetObject,
                            pb.GetObjectRequest(room_id=rid, object_id="gone"),
                            contains=["gone"])
        self.assertRpcError(grpc.StatusCode.NOT_FOUND, self.stub.DeleteObject,
                            pb.DeleteObjectRequest(room_id=rid, object_id="gone"),
                            contains=["gone"])
        self.assertEqual([o.object_id for o in self.stub.ListObjects(
            pb.ListObjectsRequest(room_id=rid)).objects], ["keep"])

    def test_created_object_appears_in_next_frame(self):
        rid = self.room()
        sub = self.subscribe(rid)
        self.assertEqual(len(sub.next().objects), 0)
        o0 = axis_angle_quat((0, 0, 1), 0.3)
        self.obj(rid, "late", orientation=o0)
        f = sub.next_with("late")
        self.assertSameRotation(qt(f.objects[0].orientation), o0, 1e-6)


class HealthReflectionTest(ServerTestCase):
    def test_health_serving(self):
        health = health_pb2_grpc.HealthStub(self.server.stub() and self.server._default_channel)
        for service in ("", SERVICE_NAME):
            resp = health.Check(health_pb2.HealthCheckRequest(service=service), timeout=5)
            self.assertEqual(resp.status, health_pb2.HealthCheckResponse.SERVING, service)
        with self.assertRaises(grpc.RpcError) as cm:
            health.Check(health_pb2.HealthCheckRequest(service="no.such.Service"), timeout=5)
        self.assertEqual(cm.exception.code(), grpc.StatusCode.NOT_FOUND)

    def test_reflection_lists_services(self):
        refl = reflection_pb2_grpc.ServerReflectionStub(self.server._default_channel)
        responses = list(refl.ServerReflectionInfo(
            iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=5))
        names = {s.name for s in responses[0].list_services_response.service}
        self.assertIn(SERVICE_NAME, names)
        self.assertIn("grpc.health.v1.Health", names)
        # The schema is served under the proto's own path.
        responses = list(refl.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(
            file_containing_symbol=SERVICE_NAME)]), timeout=5))
        from google.protobuf import descriptor_pb2
        files = [descriptor_pb2.FileDescriptorProto.FromString(b) for b in
                 responses[0].file_descriptor_response.file_descriptor_proto]
        self.assertIn("rotsync/v1/rotsync.proto", [f.name for f in files])


class MetricsTest(unittest.TestCase):
    def test_rpcs_total_counts_calls(self):
        server = Rotsyncd().start()
        try:
            stub = server.stub()
            stub.CreateRoom(pb.CreateRoomRequest(room_id="m"))
            stub.CreateObject(pb.CreateObjectRequest(room_id="m", object_id="a"))
            bad = pb.Target(quaternion=q(0, 0, 0, 0))
            for _ in range(3):
                with self.assertRaises(grpc.RpcError):
                    stub.SetTarget(pb.SetTargetRequest(room_id="m", object_id="a", target=bad))
            for _ in range(2):
                stub.SetTarget(pb.SetTargetRequest(room_id="m", object_id="a",
                                                   target=pb.Target(quaternion=q(0, 0, 0, 1))))
            with self.assertRaises(grpc.RpcError):
                stub.GetRoom(pb.GetRoomRequest(room_id="nope"))
            m = server.metrics()
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="SetTarget",
                                    code="INVALID_ARGUMENT"), 3)
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="SetTarget", code="OK"), 2)
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="CreateRoom", code="OK"), 1)
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="CreateObject", code="OK"), 1)
            self.assertEqual(metric(m, "rotsync_rpcs_total", method="GetRoom", code="NOT_FOUND"),
                             1)
            self.assertEqual(metric(m, "rotsync_targets_accepted_total"), 2)
            self.assertEqual(metric(m, "rotsync_rooms"), 1)
            self.assertEqual(metric(m, "rotsync_objects"), 1)
            wait_for(lambda: metric(server.metrics(), "rotsync_ticks_total") > 0, 5, "ticks")
        finally:
            server.kill()

    def test_rpcs_total_counts_streams(self):
        server = Rotsyncd().start()
        try:
            stub = server.stub()
            stub.CreateRoom(pb.CreateRoomRequest(room_id="m"))
            stub.CreateObject(pb.CreateObjectRequest(room_id="m", object_id="a"))
            ok = pb.PushTargetsRequest(room_id="m", targets=[pb.ObjectTarget(
                object_id="a", target=pb.Target(quaternion=q(0, 0, 0, 1)))])
            bad = pb.PushTargetsRequest(room_id="m", targets=[pb.ObjectTarget(
                object_id="a", target=pb.Target(quaternion=q(0, 0, 0, 0)))])
            self.assertEqual(stub.PushTargets(iter([ok, ok]), timeout=10).accepted_count, 2)
            with self.assertRaises(grpc.RpcError):
                stub.PushTargets(iter([ok, bad]), timeout=10)
            # Subscribes, then half-closes: ends OK (after a snapshot or before).
            for _ in stub.Sync(iter([pb.SyncRequest(subscribe=pb.SubscribeRequest(
                    room_id="m"))]), timeout=10):
                pass
            # A stream is counted when it is done, just after its status is sent.
            want = {("PushTargets", "OK"): 1, ("PushTargets", "INVALID_ARGUMENT"): 1,
                    ("Sync", "OK"): 1}

            def counted():
                m = server.metrics()
                return {k: metric(m, "rotsync_rpcs_total", method=k[0], code=k[1])
                        for k in want}
            wait_for(lambda: counted() == want, 5, f"rotsync_rpcs_total {want}")
            self.assertEqual(metric(server.metrics(), "rotsync_targets_accepted_total"), 3)
        finally:
            server.kill()


if __name__ == "__main__":
    unittest.main()
