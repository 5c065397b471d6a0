"""Every target form (checked against scipy) and the engine seen through frames."""
import math
import random
import unittest

import grpc
import numpy as np
from scipy.spatial.transform import Rotation

from rotsyncd import (ServerTestCase, angle_between, axis_angle_quat, pb, q, qmul, qnormalize,
                      qt, rotate, ticks_to_arrive, wait_for)

RAD, DEG = pb.ANGLE_UNIT_RADIANS, pb.ANGLE_UNIT_DEGREES
SEQUENCES = ["XYZ", "YXZ", "ZYX", "ZXZ", "YZY", "xyz", "zyx", "yxz", "xzx", "zyz"]


def normalize(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def vec(v):
    return pb.Vector3(x=v[0], y=v[1], z=v[2])


class TargetFormsTest(ServerTestCase):
    FLAGS = ("--tick-hz", "120")

    def setUp(self):
        self.rid = self.room(tick_hz=120)
        self.rng = random.Random(self._testMethodName)

    def set_target(self, oid, target):
        return self.stub.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id=oid,
                                                       target=target)).resolved

    def target_after_tick(self, oid):
        self.wait_ticks(self.rid, 2)
        return qt(self.get(self.rid, oid).target)

    def test_quaternion(self):
        oid = self.obj(self.rid)
        for _ in range(5):
            want = tuple(Rotation.random(random_state=self.rng.randrange(2**31)).as_quat())
            resolved = self.set_target(oid, pb.Target(quaternion=q(*want)))
            self.assertSameRotation(qt(resolved), want, 1e-6)
            self.assertSameRotation(self.target_after_tick(oid), want, 1e-6)

    def test_near_unit_quaternion_is_normalised(self):
        oid = self.obj(self.rid)
        want = qnormalize((0.1, 0.5, -0.3, 0.8))
        scaled = tuple(c * 1.03 for c in want)
        resolved = qt(self.set_target(oid, pb.Target(quaternion=q(*scaled))))
        self.assertAlmostEqual(math.sqrt(sum(c * c for c in resolved)), 1.0, places=6)
        self.assertSameRotation(resolved, want, 1e-6)
        target = self.target_after_tick(oid)
        self.assertAlmostEqual(math.sqrt(sum(c * c for c in target)), 1.0, places=6)
        self.assertSameRotation(target, want, 1e-6)

    def test_euler_against_scipy(self):
        oid = self.obj(self.rid)
        for seq in SEQUENCES:
            for unit in (RAD, DEG):
                angles = [self.rng.uniform(-3.0, 3.0), self.rng.uniform(0.2, 1.3),
                          self.rng.uniform(-3.0, 3.0)]
                if unit == DEG:
                    angles = [math.degrees(a) for a in angles]
                want = Rotation.from_euler(seq, angles, degrees=(unit == DEG)).as_quat()
                resolved = self.set_target(oid, pb.Target(euler=pb.EulerAngles(
                    sequence=seq, first=angles[0], second=angles[1], third=angles[2], unit=unit)))
                self.assertSameRotation(qt(resolved), tuple(want), 1e-6,
                                        f"{seq} {unit} {angles}: {qt(resolved)} vs {want}")
        self.assertSameRotation(self.target_after_tick(oid), tuple(want), 1e-6)

    def test_intrinsic_equals_reversed_extrinsic(self):
        oid = self.obj(self.rid)
        a = (10.0, 20.0, 30.0)
        r1 = self.set_target(oid, pb.Target(euler=pb.EulerAngles(
            sequence="YXZ", first=a[0], second=a[1], third=a[2], unit=DEG)))
        r2 = self.set_target(oid, pb.Target(euler=pb.EulerAngles(
            sequence="zxy", first=a[2], second=a[1], third=a[0], unit=DEG)))
        self.assertSameRotation(qt(r1), qt(r2), 1e-6)
        # And intrinsic differs from extrinsic of the same letters.
        r3 = self.set_target(oid, pb.Target(euler=pb.EulerAngles(
            sequence="yxz", first=a[0], second=a[1], third=a[2], unit=DEG)))
        self.assertGreater(angle_between(qt(r1), qt(r3)), 0.01)

    def test_axis_angle(self):
        oid = self.obj(self.rid)
        for unit in (RAD, DEG):
            axis = (self.rng.uniform(-2, 2), self.rng.uniform(-2, 2), self.rng.uniform(-2, 2))
            angle = self.rng.uniform(-3, 3)
            want = Rotation.from_rotvec(np.array(normalize(axis)) * angle).as_quat()
            given = math.degrees(angle) if unit == DEG else angle
            resolved = self.set_target(oid, pb.Target(axis_angle=pb.AxisAngle(
                axis=vec(axis), angle=given, unit=unit)))
            self.assertSameRotation(qt(resolved), tuple(want), 1e-6)
        self.assertSameRotation(self.target_after_tick(oid), tuple(want), 1e-6)

    def test_relative_world_and_local_compose_in_order(self):
        t0 = tuple(Rotation.from_euler("xyz", [0.3, -0.4, 1.1]).as_quat())
        oid = self.obj(self.rid, orientation=t0)
        r1 = axis_angle_quat((0, 0, 1), 0.5)
        r2 = tuple(Rotation.from_euler("YXZ", [20, 30, -40], degrees=True).as_quat())
        r3 = axis_angle_quat((1, 1, 0), -0.8)
        batch = [
            pb.ObjectTarget(object_id=oid, target=pb.Target(relative=pb.RelativeRotation(
                quaternion=q(*r1), frame=pb.RELATIVE_FRAME_WORLD))),
            pb.ObjectTarget(object_id=oid, target=pb.Target(relative=pb.RelativeRotation(
                euler=pb.EulerAngles(sequence="YXZ", first=20, second=30, third=-40, unit=DEG),
                frame=pb.RELATIVE_FRAME_LOCAL))),
            pb.ObjectTarget(object_id=oid, target=pb.Target(relative=pb.RelativeRotation(
                axis_angle=pb.AxisAngle(axis=vec((1, 1, 0)), angle=-0.8, unit=RAD),
                frame=pb.RELATIVE_FRAME_WORLD))),
        ]
        resp = self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(room_id=self.rid,
                                                                   targets=batch))
        self.assertEqual(resp.accepted_count, 3)
        want = qmul(r3, qmul(qmul(r1, t0), r2))
        self.assertSameRotation(self.target_after_tick(oid), want, 1e-5)
        # SetTarget: resolved is the rotation itself; then it composes.
        resolved = self.set_target(oid, pb.Target(relative=pb.RelativeRotation(
            quaternion=q(*r1), frame=pb.RELATIVE_FRAME_LOCAL)))
        self.assertSameRotation(qt(resolved), r1, 1e-6)
        self.assertSameRotation(self.target_after_tick(oid), qmul(want, r1), 1e-5)
        # World and local differ for non-commuting rotations.
        self.assertGreater(angle_between(qmul(r1, t0), qmul(t0, r1)), 0.01)

    def check_look(self, qa, direction, up, forward_axis):
        d = normalize(direction)
        f = rotate(qa, forward_axis)
        self.assertGreater(dot(f, d), 1 - 1e-6, f"forward {f} vs direction {d}")
        # Up: the object's +Y is the world up made perpendicular to direction.
        u = normalize(up)
        u_perp = normalize(tuple(a - dot(u, d) * b for a, b in zip(u, d)))
        y = rotate(qa, (0, 1, 0))
        self.assertGreater(dot(y, u_perp), 1 - 1e-6, f"up {y} vs {u_perp}")

    def test_look_at_direction(self):
        oid = self.obj(self.rid)
        cases = [((1, 0, 0), None), ((0.3, -0.2, 2.0), (0, 1, 0)), ((-1, 2, -3), (1, 0, 0)),
                 ((0, 0, -5), (0, 0.5, 0.5))]
        for direction, up in cases:
            for forward, axis in ((pb.FORWARD_AXIS_UNSPECIFIED, (0, 0, 1)),
                                  (pb.FORWARD_AXIS_PLUS_Z, (0, 0, 1)),
                                  (pb.FORWARD_AXIS_MINUS_Z, (0, 0, -1))):
                look = pb.LookAtDirection(direction=vec(direction), forward=forward)
                if up is not None:
                    look.up.CopyFrom(vec(up))
                resolved = qt(self.set_target(oid, pb.Target(look_at_direction=look)))
                self.check_look(resolved, direction, up or (0, 1, 0), axis)
        self.check_look(self.target_after_tick(oid), (0, 0, -5), (0, 0.5, 0.5), (0, 0, -1))

    def test_look_at_direction_parallel_up_is_shortest_turn(self):
        oid = self.obj(self.rid)
        resolved = qt(self.set_target(oid, pb.Target(look_at_direction=pb.LookAtDirection(
            direction=vec((0, 3, 0)), up=vec((0, 1, 0))))))
        self.assertGreater(dot(rotate(resolved, (0, 0, 1)), (0, 1, 0)), 1 - 1e-6)
        self.assertAlmostEqual(angle_between(resolved, (0, 0, 0, 1)), math.pi / 2, places=5)

    def test_look_at_point(self):
        pos = (1.0, 2.0, -3.0)
        oid = self.obj(self.rid, position=pos)
        point = (4.0, -1.0, 2.5)
        resolved = qt(self.set_target(oid, pb.Target(look_at_point=pb.LookAtPoint(
            point=vec(point), up=vec((0, 1, 0))))))
        direction = tuple(p - s for p, s in zip(point, pos))
        self.check_look(resolved, direction, (0, 1, 0), (0, 0, 1))
        self.check_look(self.target_after_tick(oid), direction, (0, 1, 0), (0, 0, 1))
        resolved = qt(self.set_target(oid, pb.Target(look_at_point=pb.LookAtPoint(
            point=vec(point), forward=pb.FORWARD_AXIS_MINUS_Z))))
        self.check_look(resolved, direction, (0, 1, 0), (0, 0, -1))

    def test_look_at_point_without_position(self):
        oid = self.obj(self.rid)
        before = self.get(self.rid, oid)
        self.assertRpcError(grpc.StatusCode.FAILED_PRECONDITION, self.stub.SetTarget,
                            pb.SetTargetRequest(room_id=self.rid, object_id=oid, target=pb.Target(
                                look_at_point=pb.LookAtPoint(point=vec((1, 2, 3))))),
                            contains=["look_at_point", oid, "position"])
        self.wait_ticks(self.rid, 2)
        self.assertEqual(self.get(self.rid, oid).target, before.target)

    def test_snap(self):
        oid = self.obj(self.rid, speed=0.1)
        sub = self.subscribe(self.rid, [oid])
        sub.next()
        want = axis_angle_quat((0.2, 1, 0.4), 2.5)
        self.set_target(oid, pb.Target(quaternion=q(*want), snap=True))
        f = sub.next_with(oid)
        self.assertSameRotation(qt(f.objects[0].orientation), want, 1e-6)
        # It arrived at once: the following frames do not carry it.
        for _ in range(5):
            nxt = sub.next()
            self.assertEqual(len(nxt.objects), 0, nxt)
        o = self.get(self.rid, oid)
        self.assertTrue(o.at_target)
        self.assertEqual(o.last_changed_tick, f.tick)


class EngineTest(ServerTestCase):
    """Turning as the frames show it: speed limit, arrival tick, retarget."""
    HZ = 60.0
    SPEED = 3.0  # rad/s: a step of 0.05 rad per tick

    def follow(self, sub, oid, targets_by_phase, max_frames=200):
        """Frames of oid until it stays at the last target; returns them."""
        frames = []
        while True:
            f = sub.next_with(oid)
            frames.append(f)
            if angle_between(qt(f.objects[0].orientation), targets_by_phase[-1]) < 1e-6:
                return frames
            self.assertLess(len(frames), max_frames)

    def test_speed_limit_and_arrival_tick(self):
        rid = self.room(tick_hz=self.HZ)
        step = self.SPEED / self.HZ
        start = tuple(Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_quat())
        oid = self.obj(rid, speed=self.SPEED, orientation=start)
        sub = self.subscribe(rid, [oid])
        snap = sub.next()
        prev = qt(snap.objects[0].orientation)
        # 24.5 steps away: no rounding tie at the arrival tick.
        axis = normalize((0.3, -1.0, 0.5))
        target = qmul(axis_angle_quat(axis, 24.5 * step), start)
        angle = angle_between(start, target)
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id=oid,
                                                target=pb.Target(quaternion=q(*target))))
        missed = self.missed_ticks(rid)
        frames = self.follow(sub, oid, [target])
        self.assertEqual(len(frames), ticks_to_arrive(angle, step))
        self.assertContiguous(frames, self.missed_ticks(rid) - missed)
        for f in frames:
            cur = qt(f.objects[0].orientation)
            moved = angle_between(prev, cur)
            self.assertLessEqual(moved, step + 1e-5)
            # Along the shortest arc: the distance left shrinks by the step.
            left_before, left_now = angle_between(prev, target), angle_between(cur, target)
            self.assertAlmostEqual(left_now, max(0.0, left_before - step), delta=2e-5)
            prev = cur
        # Then it stays: later frames do not carry it, and it is at target.
        last_tick = frames[-1].tick
        for _ in range(6):
            self.assertEqual(len(sub.next().objects), 0)
        o = self.get(rid, oid)
        self.assertTrue(o.at_target)
        self.assertEqual(o.last_changed_tick, last_tick)
        self.assertSameRotation(qt(o.orientation), target, 1e-6)

    def test_retarget_mid_turn(self):
        rid = self.room(tick_hz=self.HZ)
        step = self.SPEED / self.HZ
        oid = self.obj(rid, speed=self.SPEED)
        sub = self.subscribe(rid, [oid])
        prev = qt(sub.next().objects[0].orientation)
        missed = self.missed_ticks(rid)
        first = axis_angle_quat((0, 1, 0), 60.5 * step)
        second = axis_angle_quat((1, 0, 0), 1.2)  # off the first arc
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id=oid,
                                                target=pb.Target(quaternion=q(*first))))
        frames = [sub.next_with(oid) for _ in range(8)]
        self.stub.SetTarget(pb.SetTargetRequest(room_id=rid, object_id=oid,
                                                target=pb.Target(quaternion=q(*second))))
        frames += self.follow(sub, oid, [second])
        orientations = [prev] + [qt(f.objects[0].orientation) for f in frames]
        self.assertContiguous(frames, self.missed_ticks(rid) - missed)

        def toward(a, b, target):
            return abs(angle_between(b, target) - max(0.0, angle_between(a, target) - step)) < 2e-5

        # Some frame j switches from the first target to the second.
        j = next(i for i in range(1, len(orientations))
                 if not toward(orientations[i - 1], orientations[i], first))
        self.assertGreater(j, 8, "the first target was followed until the retarget")
        for i in range(1, j):
            self.assertTrue(toward(orientations[i - 1], orientations[i], first), i)
        for i in range(j, len(orientations)):
            self.assertLessEqual(angle_between(orientations[i - 1], orientations[i]), step + 1e-5)
            self.assertTrue(toward(orientations[i - 1], orientations[i], second), i)
        remaining = angle_between(orientations[j - 1], second)
        self.assertEqual(len(orientations) - j, ticks_to_arrive(remaining, step))

    def test_many_objects_each_limited(self):
        rid = self.room(tick_hz=self.HZ)
        rng = random.Random(5)
        speeds, targets = {}, {}
        for i in range(20):
            oid = f"o{i:02d}"
            speeds[oid] = rng.uniform(1.0, 6.0)
            self.obj(rid, oid, speed=speeds[oid])
            targets[oid] = tuple(Rotation.random(random_state=rng.randrange(2**31)).as_quat())
        sub = self.subscribe(rid)
        last = {o.object_id: qt(o.orientation) for o in sub.next().objects}
        self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(room_id=rid, targets=[
            pb.ObjectTarget(object_id=oid, target=pb.Target(quaternion=q(*t)))
            for oid, t in targets.items()]))
        counts = {oid: 0 for oid in targets}
        arrived = set()
        seen = []
        missed = self.missed_ticks(rid)
        while len(arrived) < len(targets):
            f = sub.next()
            seen.append(f)
            for o in f.objects:
                self.assertNotIn(o.object_id, arrived, "moved after arriving")
                cur = qt(o.orientation)
                step = speeds[o.object_id] / self.HZ
                self.assertLessEqual(angle_between(last[o.object_id], cur), step + 2e-5)
                last[o.object_id] = cur
                counts[o.object_id] += 1
                if angle_between(cur, targets[o.object_id]) < 1e-6:
                    arrived.add(o.object_id)
        self.assertContiguous(seen, self.missed_ticks(rid) - missed)
        for oid, t in targets.items():
            # Float speeds: allow the arrival to fall one tick either side only
            # when the angle is within 1e-4 steps of a whole number.
            exact = angle_between((0, 0, 0, 1), t) / (speeds[oid] / self.HZ)
            want = math.ceil(exact)
            if abs(exact - round(exact)) < 1e-4:
                self.assertIn(counts[oid], (round(exact), round(exact) + 1))
            else:
                self.assertEqual(counts[oid], want, oid)


if __name__ == "__main__":
    unittest.main()
