"""COMPACT subscriptions of the Python client against a real rotsyncd: the
same room streamed as PROTO (the reference: the server's orientations
exactly) and as COMPACT must describe the same objects at every tick both
streams have a frame for, each orientation within the frame's
max_error_deg; frame_interval_ticks=3 sends frames only at multiples of 3;
objects deleted and created (indexes given again) keep the id sets equal;
a resumed PROTO stream continues the state it held, and so does a resumed
COMPACT stream given the previous stream's decoder (an index given again
between the two included); the options the server refuses are refused,
and a COMPACT resume without a decoder locally.

Every loop is bounded by a count and every wait by a timeout; nothing
sleeps to synchronise (frames are keyed by tick, not by arrival).

Environment (CMake sets it): ROTSYNCD, ROTSYNC_TEST_STUBS and
ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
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

from rotsyncd import Rotsyncd, axis_angle_quat, qmul  # noqa: E402
import rotsync_client as rc  # noqa: E402
from compact_encoder import angle_deg, random_quat  # noqa: E402
from rotsync_client import RoomState, Target  # noqa: E402

TICK_HZ = 30.0
OBJECTS = 200
FRAME_TIMEOUT = 10.0  # s, for one frame
TEST_DEADLINE = 60.0  # s, for one test's reading
DEFAULT_BITS, DEFAULT_BOUND = 10, 0.3  # what the proto promises for max_error_deg 0
EPS_DEG = 1e-9


class Recorder:
    """Reads a stream into a RoomState and keeps the state after every
    frame, by tick: {tick: ({id: orientation}, frame)}."""

    def __init__(self, stream, deadline):
        self.stream = stream
        self.state = RoomState()
        self.by_tick = {}
        self.frames = []
        self.deadline = deadline

    def read(self, count):
        for _ in range(count):
            if time.monotonic() > self.deadline:
                raise AssertionError(f"the test ran past its {TEST_DEADLINE} s deadline")
            frame = self.stream.next_frame(timeout=FRAME_TIMEOUT)
            if frame is None:
                raise AssertionError("the stream ended early")
            self.apply(frame)
        return self

    def read_until_tick(self, tick, max_frames):
        for _ in range(max_frames):
            if self.frames and self.frames[-1].tick >= tick:
                return self
            self.read(1)
        raise AssertionError(f"no frame at or after tick {tick} within {max_frames} frames")

    def apply(self, frame):
        self.state.apply(frame)
        self.frames.append(frame)
        self.by_tick[frame.tick] = ({i: s.orientation for i, s in self.state.objects.items()},
                                    frame)


class CompactStreamsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # Objects turn every tick, so no stream is ever idle: no heartbeats
        # (and 64 queued frames before a slow reader gets coalesced ones).
        cls.server = Rotsyncd("--idle-frame-interval-ms", "600000",
                              "--max-queued-frames", "64").start()
        cls.client = rc.Client(cls.server.listen)
        cls.client.wait_ready(timeout=10)
        cls.rooms = 0

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.kill()

    def turning_room(self, seed, count=OBJECTS):
        """A room of `count` objects, each turning 120 to 180 degrees at
        0.15 to 0.5 rad/s: at least 4 s (120 ticks) of turning, longer
        than any test reads. Returns (room, {id: initial orientation})."""
        type(self).rooms += 1
        room = f"compact-{type(self).rooms}"
        self.client.create_room(room, tick_hz=TICK_HZ)
        rng = random.Random(seed)
        initial, targets = {}, {}
        for i in range(count):
            object_id = f"obj-{i:03d}"
            q = random_quat(rng)
            self.client.create_object(room, object_id, orientation=q,
                                      max_speed=rng.uniform(0.15, 0.5))
            axis = random_quat(rng)[:3]
            turn = axis_angle_quat(axis, math.radians(rng.uniform(120, 180)))
            initial[object_id] = q
            targets[object_id] = Target.quaternion(qmul(q, turn))
        self.assertEqual(self.client.batch_set_targets(room, targets), count)
        return room, initial

    def assertSameState(self, got, want, max_error_deg, where):
        """Same ids; each orientation within max_error_deg (+ EPS_DEG)."""
        self.assertEqual(sorted(got), sorted(want), f"{where}: object ids")
        worst_id, worst = None, 0.0
        for object_id, q in want.items():
            error = angle_deg(got[object_id], q)
            if error > worst:
                worst_id, worst = object_id, error
        self.assertLessEqual(worst, max_error_deg + EPS_DEG,
                             f"{where}: {worst_id} is {worst:.5f} deg off "
                             f"(max_error_deg {max_error_deg})")

    def assertCompactFrame(self, frame):
        self.assertEqual(frame.component_bits, DEFAULT_BITS, f"tick {frame.tick}")
        self.assertLessEqual(frame.max_error_deg, DEFAULT_BOUND, f"tick {frame.tick}")

    def compare(self, reference, compact, where):
        """The ticks both streams have a frame for, each compared; returns them."""
        common = sorted(set(reference.by_tick) & set(compact.by_tick))
        for tick in common:
            want, _ = reference.by_tick[tick]
            got, frame = compact.by_tick[tick]
            self.assertCompactFrame(frame)
            self.assertSameState(got, want, frame.max_error_deg, f"{where}, tick {tick}")
        return common

    def test_compact_matches_proto_at_every_common_tick(self):
        room, initial = self.turning_room(seed=1)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p, \
                self.client.subscribe(room, encoding="compact") as c, \
                self.client.subscribe(room, encoding="compact", frame_interval_ticks=3) as e:
            proto = Recorder(p, deadline).read(60)
            compact = Recorder(c, deadline).read(60)
            every3 = Recorder(e, deadline).read_until_tick(proto.frames[-1].tick, 40)
        for r in (proto, compact, every3):
            self.assertEqual(r.frames[0].kind, "SNAPSHOT")
            self.assertEqual(len(r.frames[0].objects), OBJECTS)
            self.assertNotIn("SNAPSHOT", [f.kind for f in r.frames[1:]])
        for f in proto.frames:
            self.assertIsNone(f.component_bits)
            self.assertIsNone(f.max_error_deg)
        # All of them turn: each moved since its creation by the last tick.
        last, _ = proto.by_tick[proto.frames[-1].tick]
        still = [i for i, q in last.items() if angle_deg(q, initial[i]) < 1.0]
        self.assertEqual(still, [], "objects that did not turn")

        common = self.compare(proto, compact, "COMPACT vs PROTO")
        self.assertGreaterEqual(len(common), 40, f"only {len(common)} common ticks")

        # frame_interval_ticks=3: after the snapshot, only multiples of 3.
        later = every3.frames[1:]
        self.assertGreaterEqual(len(later), 10)
        self.assertEqual([f.tick for f in later if f.tick % 3], [],
                         "frames at ticks that are not multiples of 3")
        for f in later:
            self.assertEqual(len(f.objects), OBJECTS, f"tick {f.tick}: every object turned")
        common3 = self.compare(proto, every3, "COMPACT every 3 ticks vs PROTO")
        self.assertGreaterEqual(len([t for t in common3 if t % 3 == 0]), 8)

    def test_deletions_and_creations_keep_the_ids_equal(self):
        room, _ = self.turning_room(seed=2, count=60)
        deadline = time.monotonic() + TEST_DEADLINE
        rng = random.Random(3)
        with self.client.subscribe(room) as p, \
                self.client.subscribe(room, encoding="compact") as c:
            proto = Recorder(p, deadline).read(1)
            fresh = 0
            for round_ in range(4):
                # Delete some, create some anew under old and new ids: the
                # freed indexes are given again (the smallest first).
                ids = sorted(proto.state.objects)
                gone = rng.sample(ids, 6)
                for object_id in gone:
                    self.client.delete_object(room, object_id)
                for object_id in gone[:2] + [f"new-{fresh + k}" for k in range(3)]:
                    self.client.create_object(room, object_id, orientation=random_quat(rng),
                                              max_speed=0.3)
                    self.client.set_target(room, object_id, Target.quaternion(random_quat(rng)))
                fresh += 3
                proto.read(8)
            compact = Recorder(c, deadline).read_until_tick(proto.frames[-1].tick, 200)
        self.assertTrue(any(f.removed for f in compact.frames), "no removals were streamed")
        common = self.compare(proto, compact, "with deletions")
        self.assertGreaterEqual(len(common), 20)
        self.assertEqual(len(proto.state), 60 - 4 * 6 + 4 * 5)

    def test_a_resumed_proto_stream_continues_its_state(self):
        # resume_from_tick with the tick and server_time of the last frame
        # applied: the first frame is COALESCED (what changed since) when the
        # server remembers that tick's removals, a SNAPSHOT otherwise; either
        # way the kept RoomState is the room's at that frame's tick.
        room, _ = self.turning_room(seed=4, count=50)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room, encoding="compact") as c:
            reference = Recorder(c, deadline)
            with self.client.subscribe(room) as p:
                resumed = Recorder(p, deadline).read(10)
            last = p.last_frame
            self.assertIs(last, resumed.frames[-1])
            # While no stream is open: two deletions, one creation.
            for object_id in ("obj-003", "obj-017"):
                self.client.delete_object(room, object_id)
            self.client.create_object(room, "late", max_speed=0.3)
            self.client.set_target(room, "late", Target.axis_angle((0, 1, 0), 2.0))
            with self.client.subscribe(room, resume_from_tick=last.tick,
                                       resume_tick_time=last.server_time_ns) as p2:
                resumed.stream = p2
                resumed.read(5)
            head = resumed.frames[10]
            self.assertIn(head.kind, ("COALESCED", "SNAPSHOT"))
            self.assertGreater(head.tick, last.tick)
            if head.kind == "COALESCED":
                self.assertIn("obj-003", head.removed)
                self.assertIn("obj-017", head.removed)
            self.assertNotIn("SNAPSHOT", [f.kind for f in resumed.frames[11:]])
            self.assertNotIn("obj-003", resumed.state)
            self.assertIn("late", resumed.state)
            reference.read_until_tick(resumed.frames[-1].tick, 300)
        # The COMPACT reference against the resumed PROTO stream.
        after = {f.tick for f in resumed.frames[10:]}
        common = [t for t in self.compare(resumed, reference, "resumed") if t in after]
        self.assertGreaterEqual(len(common), 3)

    def test_a_resumed_compact_stream_continues_its_state_and_table(self):
        # The previous stream's decoder (its index table at the tick resumed
        # from) decodes the COALESCED first frame: removals by index, the
        # index given again to a new object, the others by their old index.
        room, _ = self.turning_room(seed=8, count=50)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p:
            reference = Recorder(p, deadline)  # PROTO, alongside throughout
            with self.client.subscribe(room, encoding="compact") as c:
                compact = Recorder(c, deadline).read(10)
            last = c.last_frame
            self.assertIs(last, compact.frames[-1])
            reference.read_until_tick(last.tick, 100)
            table = dict(c.decoder.table)
            index_of = {object_id: i for i, object_id in table.items()}
            self.assertEqual(len(table), 50)
            # While no stream is open: one deletion, one creation, which is
            # given the deleted object's index (the smallest free one).
            self.client.delete_object(room, "obj-007")
            self.client.create_object(room, "late", max_speed=0.3)
            self.client.set_target(room, "late", Target.axis_angle((0, 1, 0), 2.0))
            with self.client.subscribe(room, encoding="compact", resume_from_tick=last.tick,
                                       resume_tick_time=last.server_time_ns,
                                       decoder=c.decoder) as c2:
                self.assertIsNot(c2.decoder, c.decoder)
                compact.stream = c2
                compact.read(5)
            reference.read_until_tick(compact.frames[-1].tick, 300)
        head = compact.frames[10]
        self.assertEqual(head.kind, "COALESCED")
        self.assertGreater(head.tick, last.tick)
        self.assertCompactFrame(head)
        self.assertEqual(head.removed, ["obj-007"])
        self.assertIn("late", head.objects)
        self.assertEqual(c2.decoder.table[index_of["obj-007"]], "late")
        self.assertNotIn("SNAPSHOT", [f.kind for f in compact.frames[11:]])
        # The old stream's decoder is as it was: the new one has a copy.
        self.assertEqual(dict(c.decoder.table), table)
        # The continued RoomState: exactly the PROTO stream's ids, and its
        # orientations within max_error_deg, at every tick both have after
        # the resume, the first frame's included.
        after = {f.tick for f in compact.frames[10:]}
        common = [t for t in self.compare(reference, compact, "resumed COMPACT") if t in after]
        self.assertIn(head.tick, common)
        self.assertGreaterEqual(len(common), 3)
        self.assertNotIn("obj-007", compact.state)
        self.assertEqual(len(compact.state), 50)

    def test_a_resume_from_another_time_gets_a_snapshot(self):
        room, _ = self.turning_room(seed=5, count=20)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p:
            proto = Recorder(p, deadline).read(3)
        last = proto.frames[-1]
        with self.client.subscribe(room, resume_from_tick=last.tick,
                                   resume_tick_time=last.server_time_ns + 1) as p2:
            proto.stream = p2
            proto.read(1)
        self.assertEqual(proto.frames[-1].kind, "SNAPSHOT")
        self.assertEqual(len(proto.state), 20)

    def test_compact_options_the_server_refuses(self):
        room, _ = self.turning_room(seed=6, count=1)
        for kwargs in (dict(encoding="compact", euler_sequence="YXZ"),
                       dict(encoding="proto", max_error_deg=0.5),
                       dict(encoding="compact", max_error_deg=0.001),
                       dict(encoding="compact", max_error_deg=float("inf")),
                       dict(frame_interval_ticks=241),
                       # a tick the room has not run yet
                       dict(resume_from_tick=10 ** 12, resume_tick_time=1)):
            with self.subTest(**{k: str(v) for k, v in kwargs.items()}):
                field = next(iter(kwargs)) if "encoding" not in kwargs else list(kwargs)[1]
                with self.assertRaisesRegex(rc.InvalidArgumentError, field):
                    with self.client.subscribe(room, **kwargs) as s:
                        s.next_frame(timeout=FRAME_TIMEOUT)
        # A COMPACT resume without the previous stream's decoder could not
        # decode its first frame: refused before the call.
        for call in (self.client.subscribe, self.client.sync):
            with self.assertRaisesRegex(ValueError, "decoder"):
                call(room, encoding="compact", resume_from_tick=1,
                     resume_tick_time=1_700_000_000_000_000_000)

    def test_a_finer_precision_is_honoured(self):
        room, _ = self.turning_room(seed=7, count=30)
        deadline = time.monotonic() + TEST_DEADLINE
        with self.client.subscribe(room) as p, \
                self.client.subscribe(room, encoding="compact", max_error_deg=0.05) as c:
            proto = Recorder(p, deadline).read(20)
            compact = Recorder(c, deadline).read_until_tick(proto.frames[-1].tick, 60)
        for f in compact.frames:
            self.assertLessEqual(f.max_error_deg, 0.05)
            self.assertGreaterEqual(f.component_bits, 13)  # 12 bits promise 0.0686
        common = sorted(set(proto.by_tick) & set(compact.by_tick))
        self.assertGreaterEqual(len(common), 10)
        for tick in common:
            got, frame = compact.by_tick[tick]
            self.assertSameState(got, proto.by_tick[tick][0], frame.max_error_deg, f"tick {tick}")


if __name__ == "__main__":
    unittest.main()
