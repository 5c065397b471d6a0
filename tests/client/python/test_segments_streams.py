"""SEGMENTS subscriptions of the Python client against a real rotsyncd: a
room of 200 objects retargeted at random (fixed seed; each about once a
second, with random speeds, some snapped) streamed as PROTO (the
reference: the server's orientations) and as SEGMENTS twice, at the
default 0.3 degrees and at max_error_deg=0.001 (32-bit floats). At every
tick the PROTO stream reports, every object's orientation evaluated from
each SEGMENTS stream's motions (the decoder as it was after the last frame
at or before that tick) must be within that frame's max_error_deg of
PROTO's (1e-5 rad for floats). Also: a resumed SEGMENTS stream (the
previous stream's decoder, copied) gets a COALESCED first frame and goes on
matching PROTO, an index given again between the two streams included; a
Sync stream with encoding="segments"; the options the server refuses.

Every loop is bounded by a count and every wait by a timeout; nothing
sleeps to synchronise (frames are keyed by tick, not by arrival). The
retargets are paced by the PROTO stream's frames (one round per frame).

Environment (CMake sets it): ROTSYNCD, ROTSYNC_TEST_STUBS and
ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
import bisect
import math
import os
import random
import sys
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "service"))  # the Rotsyncd fixture
sys.path.insert(0, HERE)

from rotsyncd import Rotsyncd  # noqa: E402
import rotsync_client as rc  # noqa: E402
from compact_encoder import angle_deg, random_quat  # noqa: E402
from rotsync_client import SegmentsDecoder, Target, Turn  # noqa: E402

TICK_HZ = 30.0
OBJECTS = 200
RUN_TICKS = 300            # 10 s of ticks
RETARGET_P = 1.0 / TICK_HZ  # per object and tick: about once a second
FRAME_TIMEOUT = 10.0       # s, for one frame
TEST_DEADLINE = 40.0       # s, for one test's reading
FLOAT_BITS = 32
FLOAT_TOL_DEG = math.degrees(1e-5)
EPS_DEG = 1e-9


class Proto:
    """A PROTO stream's state, tracked (frames carry only what changed),
    and the state after every frame, by tick."""

    def __init__(self, stream):
        self.stream = stream
        self.state = {}
        self.by_tick = {}
        self.frames = []

    def read(self, deadline):
        if time.monotonic() > deadline:
            raise AssertionError("the test ran past its deadline")
        frame = self.stream.next_frame(timeout=FRAME_TIMEOUT)
        if frame is None:
            raise AssertionError("the PROTO stream ended early")
        if frame.kind == "SNAPSHOT":
            self.state = {}
        for object_id in frame.removed:
            self.state.pop(object_id, None)
        for object_id, s in frame.objects.items():
            self.state[object_id] = s.orientation
        self.by_tick[frame.tick] = dict(self.state)
        self.frames.append(frame)
        return frame


class Segments:
    """A SEGMENTS stream's frames, each with a copy of the stream's decoder
    as it was after it: the motions in force from that frame's tick until
    the next frame's."""

    def __init__(self, stream):
        self.stream = stream
        self.frames = []
        self.ticks = []
        self.decoders = []

    def read(self, deadline, timeout=FRAME_TIMEOUT):
        if time.monotonic() > deadline:
            raise AssertionError("the test ran past its deadline")
        frame = self.stream.next_frame(timeout=timeout)
        if frame is None:
            raise AssertionError("the SEGMENTS stream ended early")
        self.frames.append(frame)
        self.ticks.append(frame.tick)
        self.decoders.append(self.stream.decoder.copy())
        return frame

    def drain(self, deadline):
        """Reads what has arrived, without waiting."""
        for _ in range(10_000):
            try:
                self.read(deadline, timeout=0)
            except TimeoutError:
                return

    def read_until_tick(self, tick, deadline, max_frames=1000):
        for _ in range(max_frames):
            if self.ticks and self.ticks[-1] >= tick:
                return
            self.read(deadline)
        raise AssertionError(f"no SEGMENTS frame at or after tick {tick} in {max_frames}")

    def at(self, tick):
        """(decoder, frame) in force at `tick`, or None before the first frame."""
        i = bisect.bisect_right(self.ticks, tick) - 1
        return None if i < 0 else (self.decoders[i], self.frames[i])


class SegmentsStreamsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # Objects change every tick, so no stream is idle: no heartbeats.
        cls.server = Rotsyncd("--idle-frame-interval-ms", "600000",
                              "--max-queued-frames", "64").start()
        cls.client = rc.Client(cls.server.listen)
        cls.client.wait_ready(timeout=10)
        cls.rooms = 0

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.kill()

    def room(self, rng, count):
        """A room of `count` objects at random orientations and speeds, each
        given a random target. Returns the room id."""
        type(self).rooms += 1
        room = f"segments-{type(self).rooms}"
        self.client.create_room(room, tick_hz=TICK_HZ)
        targets = {}
        for i in range(count):
            object_id = f"obj-{i:03d}"
            self.client.create_object(room, object_id, orientation=random_quat(rng),
                                      max_speed=rng.uniform(0.2, 2.0))
            targets[object_id] = Target.quaternion(random_quat(rng))
        self.assertEqual(self.client.batch_set_targets(room, targets), count)
        return room

    def retarget(self, room, rng, ids, force=False):
        """One round: each object, with probability RETARGET_P, a new random
        target (one in ten snapped), half of them a new speed first; at
        least one object when `force`. Returns how many."""
        chosen = [i for i in ids if rng.random() < RETARGET_P]
        if force and not chosen:
            chosen = [rng.choice(ids)]
        targets = {}
        for object_id in chosen:
            if rng.random() < 0.5:
                self.client.set_speed(room, object_id, rng.uniform(0.2, 2.0))
            target = Target.quaternion(random_quat(rng))
            targets[object_id] = target.snapped() if rng.random() < 0.1 else target
        if targets:
            self.client.batch_set_targets(room, targets)
        return len(chosen)

    def compare(self, proto, segments, ticks, float_stream, where):
        """Every object at each tick: SEGMENTS within the bound of PROTO.
        Returns (evaluations, of which mid-turn objects absent from their
        frame, worst error in degrees)."""
        evaluations = mid_turn = 0
        worst = 0.0
        for tick in ticks:
            want = proto.by_tick[tick]
            decoder, frame = segments.at(tick)
            got = decoder.orientations_at(tick)
            self.assertEqual(sorted(got), sorted(want), f"{where}, tick {tick}: object ids")
            if float_stream:
                self.assertEqual(frame.component_bits, FLOAT_BITS, f"{where}, tick {tick}")
                tolerance = FLOAT_TOL_DEG
            else:
                self.assertLessEqual(frame.max_error_deg, 0.3, f"{where}, tick {tick}")
                tolerance = frame.max_error_deg + EPS_DEG
            for object_id, q in want.items():
                error = angle_deg(got[object_id], q)
                worst = max(worst, error)
                if error > tolerance:
                    self.fail(f"{where}, tick {tick} (frame tick {frame.tick}): {object_id} "
                              f"is {error:.6f} deg off, more than {tolerance:.6f} "
                              f"(motion {decoder.motions[object_id]})")
                motion = decoder.motions[object_id]
                if isinstance(motion, Turn) and object_id not in frame.motions and \
                        0 < tick - motion.origin < motion.steps:
                    mid_turn += 1
                evaluations += 1
        return evaluations, mid_turn, worst

    def test_segments_match_proto_at_every_proto_tick(self):
        rng = random.Random(1)
        room = self.room(rng, OBJECTS)
        ids = sorted(f"obj-{i:03d}" for i in range(OBJECTS))
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p, \
                self.client.subscribe(room, encoding="segments") as s, \
                self.client.subscribe(room, encoding="segments", max_error_deg=0.001) as fl:
            proto, coarse, fine = Proto(p), Segments(s), Segments(fl)
            for r in (proto, coarse, fine):
                self.assertEqual(r.read(deadline).kind, "SNAPSHOT")
            self.assertIsInstance(s.decoder, SegmentsDecoder)
            retargeted = 0
            for i in range(RUN_TICKS):
                proto.read(deadline)
                retargeted += self.retarget(room, rng, ids, force=i == RUN_TICKS - 1)
                if i % 30 == 0:
                    coarse.drain(deadline)
                    fine.drain(deadline)
            last = proto.frames[-1].tick
            # A change comes after `last` (the last round's retarget), so
            # each SEGMENTS stream has a frame at or after it.
            coarse.read_until_tick(last, deadline)
            fine.read_until_tick(last, deadline)
        self.assertGreater(retargeted, RUN_TICKS * OBJECTS * RETARGET_P / 2)
        self.assertEqual(len(proto.frames[0].objects), OBJECTS)
        for r, bits in ((coarse, None), (fine, FLOAT_BITS)):
            self.assertEqual(r.frames[0].kind, "SNAPSHOT")
            self.assertEqual(len(r.frames[0].motions), OBJECTS)
            self.assertNotIn("SNAPSHOT", [f.kind for f in r.frames[1:]])
            self.assertEqual(len({f.component_bits for f in r.frames}), 1)
            if bits:
                self.assertEqual(r.frames[0].component_bits, bits)
                self.assertLessEqual(r.frames[0].max_error_deg, 0.001)
            else:
                self.assertLessEqual(r.frames[0].max_error_deg, 0.3)
                self.assertNotEqual(r.frames[0].component_bits, FLOAT_BITS)
        start = max(proto.frames[0].tick, coarse.ticks[0], fine.ticks[0])
        ticks = sorted(t for t in proto.by_tick if start <= t <= last)
        self.assertGreaterEqual(len(ticks), RUN_TICKS - 10, "PROTO ticks to compare")
        for r, float_stream, name in ((coarse, False, "SEGMENTS 0.3"),
                                      (fine, True, "SEGMENTS floats")):
            evaluations, mid_turn, worst = self.compare(proto, r, ticks, float_stream, name)
            self.assertEqual(evaluations, len(ticks) * OBJECTS)
            # Most of them turned between frames that did not carry them.
            self.assertGreater(mid_turn, evaluations / 4, name)
            print(f"\n{name}: {len(r.frames)} frames, {len(ticks)} ticks x {OBJECTS} objects, "
                  f"worst {worst:.6f} deg (bound {r.frames[0].max_error_deg:.6f}), "
                  f"{mid_turn} mid-turn", file=sys.stderr)

    def test_a_resumed_segments_stream_continues_its_motions(self):
        rng = random.Random(2)
        room = self.room(rng, 50)
        ids = sorted(f"obj-{i:03d}" for i in range(50))
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p:
            proto = Proto(p)  # the reference, alongside throughout
            proto.read(deadline)
            with self.client.subscribe(room, encoding="segments") as s:
                first = Segments(s)
                for _ in range(60):
                    proto.read(deadline)
                    self.retarget(room, rng, ids, force=True)
                    first.drain(deadline)
                    if len(first.frames) >= 8:
                        break
            self.assertGreaterEqual(len(first.frames), 8)
            last = s.last_frame
            self.assertIs(last, first.frames[-1])
            table = dict(s.decoder.table)
            motions = dict(s.decoder.motions)
            index_of = {object_id: i for i, object_id in table.items()}
            # While no stream is open: a deletion, and a creation given the
            # deleted object's index (the smallest free).
            self.client.delete_object(room, "obj-007")
            self.client.create_object(room, "late", max_speed=0.5)
            self.client.set_target(room, "late", Target.axis_angle((0, 1, 0), 2.0))
            ids = [i for i in ids if i != "obj-007"] + ["late"]
            with self.client.subscribe(room, encoding="segments", resume_from_tick=last.tick,
                                       resume_tick_time=last.server_time_ns,
                                       decoder=s.decoder) as s2:
                self.assertIsNot(s2.decoder, s.decoder)
                resumed = Segments(s2)
                head = resumed.read(deadline)
                for _ in range(60):
                    proto.read(deadline)
                    self.retarget(room, rng, ids, force=True)
                    resumed.drain(deadline)
                    if len(resumed.frames) >= 8:
                        break
                end = proto.frames[-1].tick
                resumed.read_until_tick(end, deadline)
        self.assertEqual(head.kind, "COALESCED")
        self.assertGreater(head.tick, last.tick)
        self.assertEqual(head.removed, ["obj-007"])
        self.assertIn("late", head.motions)
        self.assertEqual(resumed.decoders[0].table[index_of["obj-007"]], "late")
        self.assertNotIn("SNAPSHOT", [f.kind for f in resumed.frames])
        # The old stream's decoder is as it was: the new one had a copy.
        self.assertEqual((dict(s.decoder.table), dict(s.decoder.motions)), (table, motions))
        # From the first frame on, the resumed motions match PROTO.
        ticks = sorted(t for t in proto.by_tick if head.tick <= t <= end)
        self.assertGreaterEqual(len(ticks), 5)
        evaluations, _, _ = self.compare(proto, resumed, ticks, False, "resumed SEGMENTS")
        self.assertEqual(evaluations, len(ticks) * 50)

    def test_a_sync_stream_with_segments(self):
        rng = random.Random(3)
        room = self.room(rng, 5)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.sync(room, encoding="segments") as sync:
            self.assertIsInstance(sync.decoder, SegmentsDecoder)
            self.assertEqual(sync.next_frame(timeout=FRAME_TIMEOUT).kind, "SNAPSHOT")
            sync.send({"obj-002": Target.axis_angle((0, 0, 1), 1.0)})
            for _ in range(300):
                self.assertLess(time.monotonic(), deadline)
                frame = sync.next_frame(timeout=FRAME_TIMEOUT)
                if "obj-002" in frame.motions:
                    break
            else:
                self.fail("no frame with obj-002's new motion")
            turn = frame.motions["obj-002"]
            self.assertIsInstance(turn, Turn)
            target = sync.decoder.orientation_at("obj-002", turn.origin + turn.steps)
            self.assertLessEqual(angle_deg(target, (0.0, 0.0, math.sin(0.5), math.cos(0.5))),
                                 frame.max_error_deg)

    def test_segments_options_the_server_refuses(self):
        room = self.room(random.Random(4), 1)
        for field, kwargs in (("euler_sequence", dict(euler_sequence="YXZ")),
                              ("max_error_deg", dict(max_error_deg=1e-9)),
                              ("max_error_deg", dict(max_error_deg=float("inf"))),
                              ("max_error_deg", dict(max_error_deg=-1.0))):
            with self.subTest(field=field, **{k: str(v) for k, v in kwargs.items()}):
                with self.assertRaisesRegex(rc.InvalidArgumentError, field):
                    with self.client.subscribe(room, encoding="segments", **kwargs) as s:
                        s.next_frame(timeout=FRAME_TIMEOUT)
        # A SEGMENTS resume without the previous stream's decoder could not
        # decode its first frame: refused before the call.
        for call in (self.client.subscribe, self.client.sync):
            with self.assertRaisesRegex(ValueError, "decoder"):
                call(room, encoding="segments", resume_from_tick=1,
                     resume_tick_time=1_700_000_000_000_000_000)


if __name__ == "__main__":
    unittest.main()
