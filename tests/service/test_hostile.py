"""Hostile sequences of requests, seen from outside through gRPC.

* A target (absolute, relative, snap) or a speed change sent to an object,
  then the object deleted and created again with the same id, all between
  two ticks: the new object starts from its creation state, and the next
  frame lists the id in removed_object_ids and in objects (applied
  removals first, it is the new object).
* A snap to the orientation an object already has (q, -q, or a relative
  snap by the identity) changes nothing: no frame entry, the same
  last_changed_tick, the same orientation.
"""
import unittest

from rotsyncd import ServerTestCase, pb, q, qt

IDENTITY = (0.0, 0.0, 0.0, 1.0)
# Unit and exact in float and double alike: sent back as read, the
# server's normalisation keeps every bit.
Q = (0.5, 0.5, 0.5, 0.5)
Y90 = (0.0, 0.7071067811865476, 0.0, 0.7071067811865476)


def fold(state, frame):
    """A client's view after a frame: removals first, then objects."""
    if frame.kind == pb.FRAME_KIND_SNAPSHOT:
        state.clear()
    for oid in frame.removed_object_ids:
        state.pop(oid, None)
    for o in frame.objects:
        state[o.object_id] = qt(o.orientation)


class RecreatedObjectTest(ServerTestCase):
    """All between two ticks of a 1 Hz room (empty frames every tick)."""

    ATTEMPTS = 5  # a tick may fall inside the sequence: then it is redone
    OLD_SPEED = 1.0
    NEW_SPEED = 2.0

    def commands(self, rid, oid, kind):
        if kind == "target":
            self.stub.SetTarget(pb.SetTargetRequest(
                room_id=rid, object_id=oid, target=pb.Target(quaternion=q(*Y90))))
        elif kind == "relative":
            self.stub.SetTarget(pb.SetTargetRequest(
                room_id=rid, object_id=oid, target=pb.Target(relative=pb.RelativeRotation(
                    quaternion=q(*Y90), frame=pb.RELATIVE_FRAME_WORLD))))
        elif kind == "snap":
            self.stub.SetTarget(pb.SetTargetRequest(
                room_id=rid, object_id=oid, target=pb.Target(quaternion=q(*Y90), snap=True)))
        else:
            self.stub.SetObjectSpeed(pb.SetObjectSpeedRequest(
                room_id=rid, object_id=oid, max_speed_rad_per_s=0.25))

    def last_tick(self, rid):
        return self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room.last_tick

    def test_a_recreated_object_does_not_inherit_commands(self):
        rid = self.room(tick_hz=1.0)
        kinds = ("target", "relative", "snap", "speed")
        reader = self.subscribe(rid)
        state = {}
        fold(state, reader.next(timeout=5))  # the snapshot
        for attempt in range(self.ATTEMPTS):
            ids = {kind: f"{kind}-{attempt}" for kind in kinds}
            for oid in ids.values():
                self.obj(rid, oid, speed=self.OLD_SPEED, orientation=IDENTITY)
            # Start right after a tick: its frame has just arrived.
            fold(state, reader.next(timeout=5))
            t0 = self.last_tick(rid)
            for kind, oid in ids.items():
                self.commands(rid, oid, kind)
                self.stub.DeleteObject(pb.DeleteObjectRequest(room_id=rid, object_id=oid))
                self.obj(rid, oid, speed=self.NEW_SPEED, orientation=Q)
            if self.last_tick(rid) == t0:
                break
        else:
            self.fail(f"a tick fell inside each of {self.ATTEMPTS} sequences")

        # The frame of tick t0 + 1 (earlier ones may still be queued).
        frame = reader.next(timeout=5)
        while frame.tick <= t0:
            fold(state, frame)
            frame = reader.next(timeout=5)
        self.assertEqual(frame.tick, t0 + 1)
        self.assertEqual(sorted(frame.removed_object_ids), sorted(ids.values()))
        carried = {o.object_id: qt(o.orientation) for o in frame.objects}
        self.assertEqual(len(carried), len(frame.objects), "an id twice in objects")
        fold(state, frame)
        for kind, oid in ids.items():
            with self.subTest(kind):
                self.assertIn(oid, carried)
                self.assertSameRotation(carried[oid], Q, 1e-7)
                self.assertIn(oid, state)  # removals first: it exists

        # It stays where it was created, for the following ticks too.
        for _ in range(2):
            later = reader.next(timeout=5)
            fold(state, later)
            self.assertFalse({o.object_id for o in later.objects} & set(ids.values()),
                             f"tick {later.tick}")
        for kind, oid in ids.items():
            with self.subTest(kind):
                got = self.get(rid, oid)
                self.assertSameRotation(qt(got.orientation), Q, 1e-7)
                self.assertSameRotation(qt(got.target), Q, 1e-7)
                self.assertTrue(got.at_target)
                self.assertEqual(got.max_speed_rad_per_s, self.NEW_SPEED)
                self.assertEqual(got.last_changed_tick, t0 + 1)
                self.assertSameRotation(state[oid], Q, 1e-7)
        reader.call.cancel()


class NoOpSnapTest(ServerTestCase):
    """A snap that leaves an object where it is: nothing to send. Frames
    come only for changes here (heartbeats an hour apart)."""

    FLAGS = ("--idle-frame-interval-ms", "3600000")

    def snap(self, rid, oid, target):
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id=oid, target=target))

    def test_a_snap_to_the_current_orientation_is_no_change(self):
        rid = self.room(tick_hz=20.0)
        self.obj(rid, "q", orientation=Q)
        self.obj(rid, "minus-q", orientation=Q)
        self.obj(rid, "identity", orientation=IDENTITY)
        self.obj(rid, "relative", orientation=Q)
        self.obj(rid, "marker", orientation=IDENTITY)
        reader = self.subscribe(rid)
        snapshot = reader.next(timeout=5)
        self.assertEqual(snapshot.kind, pb.FRAME_KIND_SNAPSHOT)
        quiet = ("q", "minus-q", "identity", "relative")
        before = {oid: self.get(rid, oid) for oid in quiet}

        self.snap(rid, "q", pb.Target(quaternion=q(*Q), snap=True))
        self.snap(rid, "minus-q", pb.Target(quaternion=q(*(-c for c in Q)), snap=True))
        self.snap(rid, "identity", pb.Target(quaternion=q(0, 0, 0, -1), snap=True))
        self.snap(rid, "relative", pb.Target(relative=pb.RelativeRotation(
            quaternion=q(*IDENTITY), frame=pb.RELATIVE_FRAME_LOCAL), snap=True))
        # Queued after them: its frame is at their tick or later.
        self.snap(rid, "marker", pb.Target(quaternion=q(*Y90), snap=True))

        seen = []
        while True:
            frame = reader.next(timeout=5)
            seen.append(frame)
            if any(o.object_id == "marker" for o in frame.objects):
                break
        for frame in seen:
            self.assertFalse({o.object_id for o in frame.objects} & set(quiet),
                             f"tick {frame.tick}: {[o.object_id for o in frame.objects]}")
        for oid in quiet:
            with self.subTest(oid):
                got = self.get(rid, oid)
                self.assertEqual(got.last_changed_tick, before[oid].last_changed_tick)
                self.assertEqual(qt(got.orientation), qt(before[oid].orientation))
                self.assertTrue(got.at_target)
        reader.call.cancel()


if __name__ == "__main__":
    unittest.main()
