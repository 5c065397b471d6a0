"""rotsync_client.segments: the SEGMENTS decoder against frames built here by
a test-side encoder (segments_encoder.py, from the proto's spec): every
precision (4..16 bits and 32-bit floats) within its bound at every tick,
180-degree turns both ways (the negate bit), arrival exactly at the target,
fractional ticks, index table and motion updates, every malformed payload
(the named error, the decoder unchanged), the streams' and the client's
options; and InterpolatedRoom with SEGMENTS frames (motions evaluated at
the render tick). No server.

Environment (CMake sets it): ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
import math
import os
import random
import struct
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, HERE)

import compact_encoder as cenc  # noqa: E402
import segments_encoder as senc  # noqa: E402
import rotsync_client as rc  # noqa: E402
from rotsync_client import (EXTRAPOLATED, HELD, INTERPOLATED, CompactDecoder, CompactFrameError,  # noqa: E402
                            InterpolatedRoom, Rest, RoomState, SegmentsDecoder,
                            SegmentsFrameError, Turn)
from rotsync_client._stubs import pb  # noqa: E402
from rotsync_client.client import resume_decoder, stream_decoder, subscribe_request  # noqa: E402
from rotsync_client.compact import MAX_INDEX  # noqa: E402
from rotsync_client.streams import Subscription  # noqa: E402

SNAPSHOT, DELTA, COALESCED = (pb.FRAME_KIND_SNAPSHOT, pb.FRAME_KIND_DELTA,
                              pb.FRAME_KIND_COALESCED)
T0 = 1_700_000_000_000_000_000  # server ns of tick 0
TICK_NS = 1_000_000_000 // 60   # 60 Hz
ALL_BITS = list(range(4, 17)) + [senc.FLOAT_BITS]
angle_deg = cenc.angle_deg


def segments_frame(kind, tick, rests=None, turns=None, removed=(), entries=None, bits=10,
                   max_error_deg=None, raw=None, tick_ns=TICK_NS):
    """A Frame message with `segments`: rests {index: q}, turns {index:
    TurnSpec}, removed indexes, entries {index: id}; raw overrides fields."""
    fields = senc.segments_fields(tick, rests, turns, removed, bits)
    s = pb.SegmentsFrame(
        component_bits=bits,
        max_error_deg=(max_error_deg if max_error_deg is not None
                       else senc.bound_deg(bits) if bits in ALL_BITS else 1.0),
        index_entries=[pb.CompactIndexEntry(index=i, object_id=o)
                       for i, o in (entries or {}).items()], **fields)
    for name, value in (raw or {}).items():
        setattr(s, name, value)
    m = pb.Frame(room_id="arena", tick=tick, kind=kind, segments=s)
    ns = T0 + tick * tick_ns
    m.server_time.seconds, m.server_time.nanos = divmod(ns, 1_000_000_000)
    return m


def yaw(deg):
    return senc.axis_angle((0, 1, 0), math.radians(deg))


def random_axis(rng):
    return cenc.random_quat(rng)[:3]


def random_turn(rng, origin, angle=None):
    """A turn from a random orientation about a random axis, by `angle` (rad;
    default random up to pi), 5 to 60 steps."""
    angle = rng.uniform(0.01, math.pi) if angle is None else angle
    return senc.make_turn(origin, cenc.random_quat(rng), random_axis(rng), angle,
                          angle / rng.uniform(5, 60))


def state_of(decoder):
    return (dict(decoder.table), dict(decoder.motions), decoder.component_bits,
            decoder.max_error_deg, decoder.tick)


class TurnTest(unittest.TestCase):
    """Turn.at, the closed form, against the reference formula."""

    def test_the_closed_form_matches_the_reference(self):
        rng = random.Random(1)
        for _ in range(200):
            spec = random_turn(rng, origin=rng.randint(0, 1000))
            turn = Turn(spec.origin, spec.start, spec.target, spec.fraction, spec.steps)
            for k in list(range(-2, spec.steps + 3)) + [rng.uniform(0, spec.steps)
                                                        for _ in range(5)]:
                got = turn.at(spec.origin + k)
                self.assertAlmostEqual(sum(c * c for c in got), 1.0, delta=1e-12)
                self.assertLess(angle_deg(got, spec.exact_at(spec.origin + k)), 1e-9, k)

    def test_before_the_origin_start_and_from_the_arrival_the_target_exactly(self):
        turn = Turn(100, yaw(0), yaw(90), 0.3, 4)  # 4 steps: 0.3, 0.6, 0.9, then 1
        for tick in (50, 99, 99.5, 100):
            self.assertIs(turn.at(tick), turn.start)
        for tick in (104, 104.0, 105, 10 ** 9):
            self.assertIs(turn.at(tick), turn.target)
        self.assertLess(angle_deg(turn.at(103), yaw(81)), 1e-9)
        # Between steps 3 and 4: x = min(1, k f) reaches 1 at k = 3.33...
        self.assertLess(angle_deg(turn.at(103.5), yaw(90)), 1e-9)
        self.assertLess(angle_deg(turn.at(101.5), yaw(40.5)), 1e-9)

    def test_no_sign_change_the_long_way_when_asked(self):
        # t with a negative dot product: the turn goes the long way (270
        # degrees), as the frame says; q and -q alike at the end.
        s, t = yaw(0), cenc.normalise(tuple(-c for c in yaw(90)))
        turn = Turn(0, s, t, 0.25, 4)
        self.assertLess(angle_deg(turn.at(2), yaw(-135)), 1e-9)
        self.assertLess(angle_deg(turn.at(4), yaw(90)), 1e-9)

    def test_tiny_turns_use_the_normalised_lerp(self):
        s = yaw(10)
        t = cenc.normalise((s[0] + 1e-8, s[1], s[2] - 1e-8, s[3]))
        turn = Turn(0, s, t, 0.5, 2)
        got = turn.at(1)
        self.assertAlmostEqual(sum(c * c for c in got), 1.0, delta=1e-12)
        self.assertLess(angle_deg(got, s), 1e-5)
        self.assertLess(angle_deg(got, t), 1e-5)
        rest = Rest(yaw(5))
        self.assertIs(rest.at(3.7), rest.orientation)


class PrecisionTest(unittest.TestCase):
    """Frames of random turns and rests, decoded and evaluated at every tick
    against the exact turn: within the bound for every component_bits."""

    def check(self, bits, turns, rests, tick=500):
        d = SegmentsDecoder()
        entries = {i: f"o{i}" for i in list(turns) + list(rests)}
        f = d.decode(segments_frame(SNAPSHOT, tick, rests, turns, entries=entries, bits=bits))
        self.assertEqual(f.component_bits, bits)
        bound = senc.bound_deg(bits)
        self.assertEqual(f.max_error_deg, bound)
        endpoint = senc.FLOAT_BOUND_RAD if bits == 32 else math.radians(cenc.bound_deg(bits))
        worst = 0.0
        for i, q in rests.items():
            self.assertIsInstance(d.motions[f"o{i}"], Rest)
            got = d.orientation_at(f"o{i}", tick + 7)
            self.assertLessEqual(math.radians(angle_deg(got, q)), endpoint + 1e-12)
            self.assertEqual(f.objects[f"o{i}"].orientation, got)
        for i, spec in turns.items():
            self.assertIsInstance(d.motions[f"o{i}"], Turn)
            self.assertEqual(d.motions[f"o{i}"].origin, spec.origin)
            self.assertEqual(d.motions[f"o{i}"].steps, spec.steps)
            ticks = list(range(spec.origin - 1, spec.origin + spec.steps + 2))
            ticks += [spec.origin + (k + 0.37) for k in range(spec.steps)]
            for t in ticks:
                error = angle_deg(d.orientation_at(f"o{i}", t), spec.exact_at(t))
                worst = max(worst, error)
                self.assertLessEqual(error, bound + 1e-9, f"{bits} bits, o{i}, tick {t}")
            # The endpoints alone are within the endpoint (COMPACT) bound.
            motion = d.motions[f"o{i}"]
            for got, want in ((motion.start, spec.start), (motion.target, spec.target)):
                self.assertLessEqual(math.radians(angle_deg(got, want)), endpoint + 1e-12)
        self.assertEqual(f.objects[f"o{min(turns)}"].orientation,
                         d.orientation_at(f"o{min(turns)}", tick))
        return worst

    def test_every_precision_within_its_bound(self):
        rng = random.Random(2)
        for bits in ALL_BITS:
            with self.subTest(bits=bits):
                turns = {i: random_turn(rng, origin=500 - rng.randint(0, 30))
                         for i in range(0, 120, 2)}
                rests = {i: cenc.random_quat(rng) for i in range(1, 60, 2)}
                self.check(bits, turns, rests)

    def test_floats_keep_the_sign_and_are_close(self):
        rng = random.Random(3)
        turns = {i: random_turn(rng, origin=490) for i in range(40)}
        turns[40] = senc.make_turn(490, (0.0, 0.0, 0.0, -1.0), (0, 0, 1), math.pi, 0.1)
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 500, turns=turns, entries={i: f"o{i}" for i in turns},
                                bits=32))
        for i, spec in turns.items():
            motion = d.motions[f"o{i}"]
            for got, want in ((motion.start, spec.start), (motion.target, spec.target)):
                self.assertGreater(sum(a * b for a, b in zip(got, want)), 0.0)  # the same sign
                for a, b in zip(got, want):
                    self.assertAlmostEqual(a, b, delta=1e-7)
        self.assertLessEqual(self.check(32, turns, {100: (0.0, -1.0, 0.0, 0.0)}),
                             math.degrees(senc.FLOAT_BOUND_RAD))

    def test_the_worst_case_endpoints(self):
        # Largest components near 1/2 (the smallest-three worst case).
        rng = random.Random(4)
        for bits in (9, 10, 12, 16):
            turns = {}
            for i in range(40):
                s = cenc.normalise([rng.choice((-0.5, 0.5)) + rng.uniform(-0.01, 0.01)
                                    for _ in range(4)])
                angle = rng.uniform(math.pi / 2, math.pi)
                turns[i] = senc.make_turn(480, s, random_axis(rng), angle, angle / 25)
            with self.subTest(bits=bits):
                self.check(bits, turns, {})


class NegateTest(unittest.TestCase):
    """180-degree turns both ways: the same target rotation with either
    sign; smallest-three drops the sign, the negate bit restores it."""

    def test_half_turns_both_ways(self):
        rng = random.Random(5)
        for bits in (4, 8, 10, 16, 32):
            turns, negated = {}, 0
            for i in range(60):
                s = cenc.random_quat(rng)
                axis = random_axis(rng)
                # About axis and about -axis: targets t and -t.
                turns[i] = senc.make_turn(100, s, axis if i % 2 else tuple(-c for c in axis),
                                          math.pi, math.pi / 20)
                negated += senc.negate_bit(turns[i], bits)
            if bits != 32:
                self.assertGreater(negated, 10, "too few turns needing the bit")
            else:
                self.assertEqual(negated, 0)
            d = SegmentsDecoder()
            d.decode(segments_frame(SNAPSHOT, 101, turns=turns,
                                    entries={i: f"o{i}" for i in turns}, bits=bits))
            bound = senc.bound_deg(bits)
            for i, spec in turns.items():
                for k in (0, 5, 10, 15, 20, 25):  # 10: the half-way point, 90 degrees
                    error = angle_deg(d.orientation_at(f"o{i}", 100 + k), spec.exact_at(100 + k))
                    self.assertLessEqual(error, bound + 1e-9, f"{bits} bits, o{i}, step {k}")

    def test_without_the_bit_the_turn_goes_the_other_way(self):
        s = yaw(0)
        spec = senc.make_turn(0, s, (0, -1, 0), math.pi, math.pi / 10)  # yaw -180
        self.assertTrue(senc.negate_bit(spec, 10))
        good = segments_frame(SNAPSHOT, 1, turns={0: spec}, entries={0: "a"})
        d = SegmentsDecoder()
        d.decode(good)
        self.assertLess(angle_deg(d.orientation_at("a", 5), yaw(-90)), 0.4)
        # The same record with the bit cleared: the half-way point is 180 off.
        bad = segments_frame(SNAPSHOT, 1, turns={0: spec}, entries={0: "a"},
                             raw={"turns": senc.turn_record(1, spec.steps, False, spec.fraction)})
        d.decode(bad)
        self.assertLess(angle_deg(d.orientation_at("a", 5), yaw(90)), 0.4)

    def test_floats_ignore_the_bit(self):
        spec = senc.make_turn(0, yaw(0), (0, -1, 0), math.pi, math.pi / 10)
        m = segments_frame(SNAPSHOT, 1, turns={0: spec}, entries={0: "a"}, bits=32,
                           raw={"turns": senc.turn_record(1, spec.steps, True, spec.fraction)})
        d = SegmentsDecoder()
        d.decode(m)
        self.assertLess(math.radians(angle_deg(d.orientation_at("a", 5), yaw(-90))), 1e-5)


class ArrivalTest(unittest.TestCase):
    def test_the_target_exactly_from_step_n_on(self):
        rng = random.Random(6)
        for bits in (6, 10, 32):
            turns = {i: random_turn(rng, origin=200 + i) for i in range(30)}
            d = SegmentsDecoder()
            d.decode(segments_frame(SNAPSHOT, 230, turns=turns,
                                    entries={i: f"o{i}" for i in turns}, bits=bits))
            for i, spec in turns.items():
                motion = d.motions[f"o{i}"]
                arrival = spec.origin + spec.steps
                for tick in (arrival, arrival + 1, arrival + 0.5, arrival + 10 ** 6):
                    self.assertEqual(d.orientation_at(f"o{i}", tick), motion.target)
                self.assertNotEqual(d.orientation_at(f"o{i}", arrival - 1), motion.target)
                self.assertEqual(d.orientation_at(f"o{i}", spec.origin), motion.start)
                # The decoded target is the endpoint bound from the server's.
                self.assertLessEqual(angle_deg(motion.target, spec.target),
                                     cenc.bound_deg(bits) if bits != 32 else 1e-5)

    def test_a_turn_of_one_step(self):
        spec = senc.TurnSpec(9, yaw(0), yaw(10), 1.0, 1)
        d = SegmentsDecoder()
        f = d.decode(segments_frame(SNAPSHOT, 10, turns={0: spec}, entries={0: "a"}))
        self.assertEqual(f.objects["a"].orientation, d.motions["a"].target)
        self.assertEqual(d.orientation_at("a", 9), d.motions["a"].start)


class DecoderTest(unittest.TestCase):
    def test_snapshot_deltas_and_room_state(self):
        d, state = SegmentsDecoder(), RoomState()
        turn = senc.make_turn(9, yaw(0), (0, 1, 0), math.radians(90), math.radians(3))
        f = d.decode(segments_frame(SNAPSHOT, 10, rests={0: yaw(10), 2: yaw(30)},
                                    turns={1: turn}, entries={0: "a", 1: "b", 2: "c"}))
        self.assertEqual((f.kind, f.tick, f.room_id), ("SNAPSHOT", 10, "arena"))
        self.assertEqual(f.server_time_ns, T0 + 10 * TICK_NS)
        self.assertEqual(sorted(f.motions), ["a", "b", "c"])
        self.assertEqual(sorted(f.objects), ["a", "b", "c"])
        self.assertEqual((f.removed, d.tick, d.component_bits), ([], 10, 10))
        self.assertEqual(dict(d.table), {0: "a", 1: "b", 2: "c"})
        self.assertLess(angle_deg(f.objects["b"].orientation, yaw(3)), 0.4)
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "b", "c"])
        # Nothing is sent while b turns: the decoder evaluates it.
        self.assertLess(angle_deg(d.orientation_at("b", 25), yaw(48)), 0.4)
        self.assertEqual(set(d.orientations_at(25)), {"a", "b", "c"})
        self.assertLess(angle_deg(d.orientations_at(39)["b"], yaw(90)), 0.4)
        # A heartbeat: no motions, nothing changes.
        f = d.decode(segments_frame(DELTA, 30))
        self.assertEqual((f.objects, f.removed, f.motions, d.tick), ({}, [], {}, 30))
        self.assertEqual(len(d.motions), 3)
        # c deleted, d created at its index (the smallest free), b snapped.
        f = d.decode(segments_frame(DELTA, 31, rests={1: yaw(-20), 2: yaw(5)}, removed=[2],
                                    entries={2: "d"}))
        self.assertEqual(f.removed, ["c"])
        self.assertEqual(sorted(f.motions), ["b", "d"])
        self.assertIsInstance(d.motions["b"], Rest)
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "b", "d"])
        self.assertEqual(dict(d.table), {0: "a", 1: "b", 2: "d"})
        self.assertEqual(sorted(d.motions), ["a", "b", "d"])
        self.assertLess(angle_deg(d.orientation_at("b", 100), yaw(-20)), 0.3)
        with self.assertRaises(KeyError):
            d.orientation_at("c", 31)

    def test_deleted_and_created_again(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1), 1: yaw(2)},
                                entries={0: "a", 1: "b"}))
        f = d.decode(segments_frame(DELTA, 2, rests={0: yaw(50)}, removed=[0], entries={0: "a"}))
        self.assertEqual((f.removed, sorted(f.motions)), (["a"], ["a"]))
        self.assertLess(angle_deg(d.orientation_at("a", 2), yaw(50)), 0.3)
        # b deleted and created again at a new index while index 1 went to c.
        turn = senc.make_turn(2, yaw(0), (1, 0, 0), 1.0, 0.1)
        d.decode(segments_frame(DELTA, 3, rests={1: yaw(3)}, turns={2: turn}, removed=[1],
                                entries={1: "c", 2: "b"}))
        self.assertEqual(dict(d.table), {0: "a", 1: "c", 2: "b"})
        self.assertIsInstance(d.motions["b"], Turn)
        self.assertEqual(sorted(d.motions), ["a", "b", "c"])

    def test_an_index_given_to_another_object_drops_the_old_motion(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1), 1: yaw(2)},
                                entries={0: "a", 1: "b"}))
        d.decode(segments_frame(DELTA, 2, rests={1: yaw(9)}, entries={1: "z"}))
        self.assertEqual(sorted(d.motions), ["a", "z"])
        # An entry repeating the same id keeps the motion.
        d.decode(segments_frame(DELTA, 3, entries={0: "a"}))
        self.assertEqual(sorted(d.motions), ["a", "z"])

    def test_unknown_removed_indexes_do_nothing(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={4: yaw(1)}, entries={4: "a"}))
        f = d.decode(segments_frame(DELTA, 2, removed=[0, 1, 2, 3, 5, 100]))
        self.assertEqual(f.removed, [])
        self.assertEqual((dict(d.table), sorted(d.motions)), ({4: "a"}, ["a"]))
        f = d.decode(segments_frame(DELTA, 3, raw={"removed": cenc.pairs((0, MAX_INDEX))}))
        self.assertEqual((f.removed, dict(d.table), dict(d.motions)), (["a"], {}, {}))

    def test_a_snapshot_replaces_everything(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1), 1: yaw(2)},
                                entries={0: "a", 1: "b"}))
        f = d.decode(segments_frame(SNAPSHOT, 2, rests={0: yaw(3)}, entries={0: "z"}))
        self.assertEqual(list(f.motions), ["z"])
        self.assertEqual((dict(d.table), sorted(d.motions)), ({0: "z"}, ["z"]))
        with self.assertRaisesRegex(SegmentsFrameError, "rested: index 1 has no index table"):
            d.decode(segments_frame(DELTA, 3, rests={1: yaw(4)}))

    def test_keyframes_replace_the_motion_with_its_origin(self):
        d = SegmentsDecoder()
        spec = senc.make_turn(10, yaw(0), (0, 1, 0), 2.0, 0.05)
        d.decode(segments_frame(SNAPSHOT, 11, turns={0: spec}, entries={0: "a"}))
        before = d.orientation_at("a", 25)
        f = d.decode(segments_frame(DELTA, 20, turns={0: spec}))  # k0 = 10
        self.assertEqual(f.motions["a"].origin, 10)
        self.assertEqual(d.orientation_at("a", 25), before)

    def test_copy_and_reset(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1)}, entries={0: "a"}))
        c = d.copy()
        self.assertEqual(state_of(c), state_of(d))
        d.decode(segments_frame(DELTA, 2, rests={1: yaw(2)}, removed=[0], entries={1: "b"}))
        self.assertEqual((dict(c.table), sorted(c.motions), c.tick), ({0: "a"}, ["a"], 1))
        c.reset()
        self.assertEqual(state_of(c), ({}, {}, None, None, None))
        self.assertEqual(sorted(d.motions), ["b"])

    def test_proto_frames_pass_through_and_a_proto_snapshot_resets(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1)}, entries={0: "a"}))
        m = pb.Frame(room_id="arena", tick=2, kind=DELTA, removed_object_ids=["x"],
                     objects=[pb.ObjectState(object_id="a", orientation=pb.Quaternion(w=1))])
        f = d.decode(m)
        self.assertEqual((f.component_bits, f.motions, f.removed), (None, None, ["x"]))
        self.assertEqual(sorted(d.motions), ["a"])
        m.kind = SNAPSHOT
        d.decode(m)
        self.assertEqual(state_of(d), ({}, {}, None, None, None))

    def test_a_frame_needs_its_encodings_decoder(self):
        seg = segments_frame(SNAPSHOT, 1, rests={0: yaw(1)}, entries={0: "a"})
        with self.assertRaisesRegex(ValueError, "SegmentsDecoder"):
            rc.Frame.from_message(seg)
        with self.assertRaisesRegex(SegmentsFrameError, "CompactDecoder"):
            CompactDecoder().decode(seg)
        compact = pb.Frame(room_id="arena", tick=1, kind=SNAPSHOT,
                           compact=pb.CompactFrame(component_bits=10, max_error_deg=0.275))
        with self.assertRaisesRegex(CompactFrameError, "SegmentsDecoder"):
            SegmentsDecoder().decode(compact)
        self.assertTrue(issubclass(SegmentsFrameError, CompactFrameError))

    def test_malformed_frames_raise_naming_the_field_and_change_nothing(self):
        rests = {0: yaw(1), 1: yaw(2)}
        spec = senc.make_turn(5, yaw(0), (0, 1, 0), 1.0, 0.1)
        two = cenc.orientations(rests.values(), 10)
        record = senc.turn_record(1, spec.steps, False, spec.fraction)
        ends = cenc.orientations([spec.start, spec.target], 10)
        float_ends = senc.float_orientations([spec.start, spec.target])
        cases = [
            # (field named, what the message says, frame arguments)
            ("rested", "truncated varint", dict(raw={"rested": b"\x00\x81"})),
            # A turn from before tick 0 (its step past the frame's tick).
            ("turns", "past tick", dict(turns={3: senc.make_turn(-5, yaw(0), (0, 1, 0), 1.0, 0.1)})),
            ("removed", "truncated varint", dict(raw={"removed": b"\x80\x80"})),
            ("turning", "no extra", dict(raw={"turning": b"\x05"})),
            ("rested", "not strictly increasing",
             dict(raw={"rested": cenc.pairs((0, 0), (MAX_INDEX, 0)), "rest_orientations": two})),
            ("removed", "longer than 10 bytes", dict(raw={"removed": b"\xff" * 11})),
            ("rest_orientations", "too short", dict(rests=rests,
                                                    raw={"rest_orientations": two[:-1]})),
            ("rest_orientations", "more than", dict(rests=rests,
                                                    raw={"rest_orientations": two + b"\0"})),
            ("rest_orientations", "more than", dict(raw={"rest_orientations": b"\0"})),
            # 2^32 rests claimed against 8 bytes: refused before expanding.
            ("rest_orientations", "too short",
             dict(raw={"rested": cenc.pairs((0, MAX_INDEX)), "rest_orientations": two})),
            ("turn_orientations", "too short", dict(turns={3: spec},
                                                    raw={"turn_orientations": ends[:4]})),
            ("turn_orientations", "too short",
             dict(turns={3: spec}, raw={"turn_orientations": cenc.orientations([spec.start], 10)})),
            ("turn_orientations", "too short", dict(turns={3: spec}, bits=32,
                                                    raw={"turn_orientations": float_ends[:-1]})),
            ("turn_orientations", "more than", dict(turns={3: spec}, bits=32,
                                                    raw={"turn_orientations": float_ends + b"\0"})),
            ("turn_orientations", "not a rotation",
             dict(turns={3: spec}, bits=32,
                  raw={"turn_orientations": struct.pack("<4f", math.nan, 0, 0, 1) +
                       float_ends[16:]})),
            ("turn_orientations", "not a rotation",
             dict(turns={3: spec}, bits=32, raw={"turn_orientations": bytes(32)})),
            ("rest_orientations", "not a rotation",
             dict(rests={0: yaw(1)}, bits=32,
                  raw={"rest_orientations": struct.pack("<4f", math.inf, 0, 0, 1)})),
            ("turns", "too short", dict(turns={3: spec}, raw={"turns": b""})),
            ("turns", "too short", dict(turns={3: spec, 4: spec}, raw={"turns": record})),
            ("turns", "steps 0", dict(turns={3: spec},
                                      raw={"turns": senc.turn_record(1, 0, False, 0.5)})),
            ("turns", "steps 0", dict(turns={3: spec},
                                      raw={"turns": senc.turn_record(1, 0, True, 0.5)})),
            ("turns", "steps 2147483648",
             dict(turns={3: spec}, raw={"turns": senc.turn_record(1, 2 ** 31, False, 0.5)})),
            ("turns", "fraction 0.0", dict(turns={3: spec},
                                           raw={"turns": senc.turn_record(1, 5, False, 0.0)})),
            ("turns", "fraction -0.5", dict(turns={3: spec},
                                            raw={"turns": senc.turn_record(1, 5, False, -0.5)})),
            ("turns", "fraction nan",
             dict(turns={3: spec}, raw={"turns": senc.turn_record(1, 5, False, math.nan)})),
            ("turns", "fraction inf",
             dict(turns={3: spec}, raw={"turns": senc.turn_record(1, 5, False, math.inf)})),
            # k0 = 300 (two bytes), steps 5, then 3 of the fraction's 4 bytes.
            ("turns", "fraction is truncated",
             dict(turns={3: spec}, raw={"turns": b"\xac\x02\x0a\x00\x00\x00"})),
            ("turns", "bytes more than", dict(turns={3: spec}, raw={"turns": record + b"\0"})),
            ("turns", "truncated varint",
             dict(turns={3: spec}, raw={"turns": b"\x81\x81\x81\x81\x81\x81"})),
            ("rested", "index 5 has no index table entry", dict(rests={0: yaw(1), 5: yaw(2)})),
            ("turning", "index 7 has no index table entry", dict(turns={7: spec})),
            ("turning", "given two motions", dict(rests={0: yaw(1)}, turns={0: spec})),
            ("rested", "given two motions", dict(rests={0: yaw(1), 9: yaw(2)},
                                                 entries={9: "a"})),
            ("component_bits", "is 3", dict(bits=3, rests=rests)),
            ("component_bits", "is 17", dict(bits=17)),
            ("component_bits", "is 0", dict(bits=0)),
            ("component_bits", "is 31", dict(bits=31)),
            ("max_error_deg", "nan", dict(max_error_deg=float("nan"))),
            ("max_error_deg", "0.0", dict(max_error_deg=0.0)),
            ("index_entries", "given twice", None),
            ("index_entries", "empty object_id", dict(entries={7: ""})),
            ("removed_object_ids", "must not also carry", None),
        ]
        for field, message, kwargs in cases:
            d = SegmentsDecoder()
            d.decode(segments_frame(SNAPSHOT, 1, rests, entries={0: "a", 1: "b", 3: "c"},
                                    raw={"rested": cenc.index_list([0, 1, 3]),
                                         "rest_orientations": cenc.orientations(
                                             [yaw(1), yaw(2), yaw(3)], 10)}))
            before = state_of(d)
            if message == "given twice":
                m = segments_frame(DELTA, 6)
                m.segments.index_entries.add(index=3, object_id="p")
                m.segments.index_entries.add(index=3, object_id="q")
            elif message == "must not also carry":
                m = segments_frame(DELTA, 6)
                m.removed_object_ids.append("a")
            else:
                m = segments_frame(DELTA, 6, **kwargs)
            with self.subTest(field=field, message=message):
                with self.assertRaises(SegmentsFrameError) as e:
                    d.decode(m)
                self.assertIn(field, str(e.exception))
                self.assertIn(message, str(e.exception))
                self.assertEqual(state_of(d), before)  # unchanged

    def test_a_failed_snapshot_keeps_everything(self):
        d = SegmentsDecoder()
        d.decode(segments_frame(SNAPSHOT, 1, rests={0: yaw(1)}, entries={0: "a"}))
        before = state_of(d)
        with self.assertRaises(SegmentsFrameError):
            d.decode(segments_frame(SNAPSHOT, 2, rests={0: yaw(1)}, entries={0: "b"},
                                    raw={"rest_orientations": b""}))
        self.assertEqual(state_of(d), before)


class _FakeCall:
    """A Subscribe call's response iterator, already received."""

    def __init__(self, frames):
        self._responses = [pb.SubscribeResponse(frame=f) for f in frames]
        self.cancelled = False

    def __iter__(self):
        return iter(self._responses)

    def cancel(self):
        self.cancelled = True


class StreamTest(unittest.TestCase):
    def test_frames_are_decoded_as_they_are_read(self):
        spec = senc.make_turn(0, yaw(0), (0, 1, 0), 1.0, 0.1)
        frames = [segments_frame(SNAPSHOT, 1, turns={0: spec}, entries={0: "a"}),
                  segments_frame(DELTA, 2, rests={1: yaw(2)}, removed=[0], entries={1: "b"})]
        request = subscribe_request("arena", encoding="segments")
        with Subscription(_FakeCall(frames), stream_decoder(request, None)) as sub:
            self.assertIsInstance(sub.decoder, SegmentsDecoder)
            f = sub.next_frame(timeout=10)
            self.assertEqual(list(f.motions), ["a"])
            self.assertEqual(sorted(sub.decoder.motions), ["a"])  # the next is not applied yet
            f = sub.next_frame(timeout=10)
            self.assertEqual((f.removed, list(f.motions)), (["a"], ["b"]))
            self.assertEqual(dict(sub.decoder.table), {1: "b"})
            self.assertIsNone(sub.next_frame(timeout=10))

    def test_a_malformed_frame_ends_the_stream(self):
        frames = [segments_frame(SNAPSHOT, 1, rests={0: yaw(1)}, entries={0: "a"}),
                  segments_frame(DELTA, 2, rests={3: yaw(2)}),
                  segments_frame(DELTA, 3)]
        call = _FakeCall(frames)
        sub = Subscription(call, SegmentsDecoder())
        self.assertEqual(sub.next_frame(timeout=10).tick, 1)
        with self.assertRaisesRegex(SegmentsFrameError, "rested: index 3"):
            sub.next_frame(timeout=10)
        self.assertTrue(call.cancelled)
        with self.assertRaisesRegex(SegmentsFrameError, "index 3"):
            sub.next_frame(timeout=10)
        self.assertEqual(sub.last_frame.tick, 1)


class OptionsTest(unittest.TestCase):
    RESUME = dict(resume_from_tick=3, resume_tick_time=1_700_000_000_000_000_000)

    def test_the_encoding_and_precision(self):
        r = subscribe_request("arena", encoding="segments", max_error_deg=0.001)
        self.assertEqual((r.encoding, r.max_error_deg), (pb.FRAME_ENCODING_SEGMENTS, 0.001))
        for value in ("SEGMENTS", "frame_encoding_segments", pb.FRAME_ENCODING_SEGMENTS):
            self.assertEqual(subscribe_request("r", encoding=value).encoding,
                             pb.FRAME_ENCODING_SEGMENTS)
        with self.assertRaisesRegex(ValueError, "'segments'"):
            subscribe_request("r", encoding="segment")

    def test_a_segments_stream_gets_a_segments_decoder(self):
        self.assertIsInstance(stream_decoder(subscribe_request("r", encoding="segments"), None),
                              SegmentsDecoder)
        self.assertIsNone(stream_decoder(subscribe_request("r", encoding="compact"), None))
        self.assertIsNone(stream_decoder(subscribe_request("r"), None))

    def test_resume_copies_the_previous_decoder(self):
        old = SegmentsDecoder()
        spec = senc.make_turn(0, yaw(0), (0, 1, 0), 1.0, 0.1)
        old.decode(segments_frame(SNAPSHOT, 3, turns={0: spec}, entries={0: "a"}))
        request = subscribe_request("r", encoding="segments", **self.RESUME)
        start = resume_decoder(request, old)
        self.assertIsNot(start, old)
        self.assertEqual(state_of(start), state_of(old))
        # The resumed stream's COALESCED frame: a removed, b created at 0
        # again, the copy's state follows; the old decoder's does not.
        new = Subscription(_FakeCall([segments_frame(COALESCED, 9, rests={0: yaw(7)},
                                                     removed=[0], entries={0: "b"})]), start)
        f = new.next_frame(timeout=10)
        self.assertEqual((f.kind, f.removed, list(f.motions)), ("COALESCED", ["a"], ["b"]))
        self.assertEqual(sorted(start.motions), ["b"])
        self.assertEqual(sorted(old.motions), ["a"])
        new.cancel()

    def test_the_decoder_option_is_checked_before_the_call(self):
        segments_resume = subscribe_request("r", encoding="segments", **self.RESUME)
        with self.assertRaisesRegex(ValueError, "SEGMENTS resume .* needs decoder="):
            resume_decoder(segments_resume, None)
        with self.assertRaisesRegex(TypeError, "SegmentsDecoder"):
            resume_decoder(segments_resume, CompactDecoder())
        with self.assertRaisesRegex(TypeError, "CompactDecoder"):
            resume_decoder(subscribe_request("r", encoding="compact", **self.RESUME),
                           SegmentsDecoder())
        with self.assertRaisesRegex(ValueError, "decoder"):
            resume_decoder(subscribe_request("r"), SegmentsDecoder())
        with rc.Client("127.0.0.1:1") as c:  # refused locally: nothing is sent
            for call in (c.subscribe, c.sync):
                with self.assertRaisesRegex(ValueError, "decoder"):
                    call("r", encoding="segments", **self.RESUME)
                with self.assertRaisesRegex(TypeError, "SegmentsDecoder"):
                    call("r", encoding="segments", decoder=CompactDecoder(), **self.RESUME)


def view_frames(kind, tick, view_decoder, **kwargs):
    """The Frame a stream's decoder makes of a segments_frame."""
    return view_decoder.decode(segments_frame(kind, tick, **kwargs))


class InterpolatedSegmentsTest(unittest.TestCase):
    """InterpolatedRoom with SEGMENTS frames: each motion evaluated at the
    fractional render tick (render time - delay, mapped to ticks)."""

    def setUp(self):
        self.decoder = SegmentsDecoder()
        self.spec = senc.make_turn(99, yaw(0), (0, 1, 0), math.radians(120), math.radians(2))
        self.first = view_frames(SNAPSHOT, 100, self.decoder, turns={0: self.spec},
                                 rests={1: yaw(-30)}, entries={0: "a", 1: "b"}, bits=32)

    def test_the_turn_is_evaluated_at_the_render_tick(self):
        view = InterpolatedRoom(tick_hz=60)
        view.add_frame(self.first, received_ns=T0 + 100 * TICK_NS + 5_000_000)
        self.assertTrue(view.segments)
        self.assertAlmostEqual(view.tick_period_ns, 1e9 / 60)
        self.assertEqual(view.delay_ns, round(2e9 / 60))
        self.assertEqual(view.clock_offset_ns, 5_000_000)
        for ticks_later in (0.0, 0.25, 3.5, 17.125, 59.99, 60.0, 200.0):
            # Rendered at the local time (tick 100 + ticks_later + 2) plus the offset.
            local = T0 + 5_000_000 + 100 * TICK_NS + round((2 + ticks_later) * 1e9 / 60)
            sample = view.sample(local)
            tick = 100 + ticks_later
            self.assertAlmostEqual(sample.render_tick, tick, delta=1e-6)
            # Exact either way; past the newest frame's tick, extrapolated
            # (a change may be on its way), as the C++ and Node clients say.
            status = INTERPOLATED if ticks_later == 0 else EXTRAPOLATED
            self.assertEqual((sample.status, sample.statuses["a"]), (status, status))
            want = self.decoder.orientation_at("a", sample.render_tick)
            self.assertLess(angle_deg(sample.orientations["a"], want), 1e-9)
            self.assertLess(math.radians(angle_deg(sample.orientations["a"],
                                                   self.spec.exact_at(tick))), 1e-5)
            self.assertLess(angle_deg(sample.orientations["b"], yaw(-30)), 1e-4)
        # Before the first frame's tick: held at it.
        sample = view.sample_at_tick(98.5)
        self.assertEqual((sample.status, sample.statuses["a"]), (HELD, HELD))
        self.assertEqual(sample.orientations["a"], self.decoder.orientation_at("a", 100))
        self.assertEqual(sample.render_server_ns, T0 + 100 * TICK_NS - round(1.5 * 1e9 / 60))

    def test_the_tick_period_is_measured_from_frames(self):
        view = InterpolatedRoom()
        view.add_frame(self.first, received_ns=T0 + 100 * TICK_NS)
        self.assertEqual(view.delay_ns, 0)  # one frame: no period yet
        sample = view.sample(T0 + 200 * TICK_NS)
        self.assertEqual((sample.status, sample.render_tick), (HELD, 100.0))
        self.assertEqual(sample.orientations["a"], self.decoder.orientation_at("a", 100))
        view.add_frame(view_frames(DELTA, 160, self.decoder), received_ns=T0 + 160 * TICK_NS)
        self.assertAlmostEqual(view.tick_period_ns, TICK_NS, delta=1e-6)
        self.assertEqual(view.delay_ns, 2 * TICK_NS)
        self.assertAlmostEqual(view.tick_at(T0 + 130 * TICK_NS + TICK_NS // 2), 130.5, delta=1e-6)
        # frame_interval_ns given: one tick plus it.
        view = InterpolatedRoom(tick_hz=60, frame_interval_ns=3 * TICK_NS)
        view.add_frame(self.first, received_ns=T0)
        self.assertEqual(view.delay_ns, round(1e9 / 60) + 3 * TICK_NS)
        self.assertEqual(InterpolatedRoom(delay_ns=7, tick_hz=60).delay_ns, 7)

    def test_a_new_motion_is_in_force_from_its_turns_origin(self):
        view = InterpolatedRoom(tick_hz=60)
        view.add_frame(self.first, received_ns=T0)
        # At tick 120 b starts to turn (its first step at 120: origin 119).
        b_turn = senc.make_turn(119, yaw(-30), (0, 1, 0), math.radians(60), math.radians(3))
        view.add_frame(view_frames(DELTA, 120, self.decoder, turns={1: b_turn}, bits=32),
                       received_ns=T0)
        for tick in (110, 118.5, 119):
            self.assertLess(angle_deg(view.sample_at_tick(tick).orientations["b"], yaw(-30)),
                            1e-4, tick)
        for tick in (119.5, 120, 125.25, 200):
            self.assertLess(math.radians(angle_deg(view.sample_at_tick(tick).orientations["b"],
                                                   b_turn.exact_at(tick))), 1e-5, tick)
        # At tick 130 a is snapped: its turn until 130, the rest from it.
        view.add_frame(view_frames(DELTA, 130, self.decoder, rests={0: yaw(170)}, bits=32),
                       received_ns=T0)
        self.assertLess(math.radians(angle_deg(view.sample_at_tick(129.5).orientations["a"],
                                               self.spec.exact_at(129.5))), 1e-5)
        self.assertLess(angle_deg(view.sample_at_tick(130).orientations["a"], yaw(170)), 1e-4)

    def test_created_removed_and_snapshots(self):
        view = InterpolatedRoom(tick_hz=60)
        view.add_frame(self.first, received_ns=T0)
        view.add_frame(view_frames(DELTA, 110, self.decoder, rests={2: yaw(45)},
                                   entries={2: "c"}, removed=[1], bits=32), received_ns=T0)
        self.assertNotIn("b", view)
        self.assertEqual(len(view), 2)
        sample = view.sample_at_tick(105)
        self.assertEqual((sample.status, sample.statuses["c"], sample.statuses["a"]),
                         (INTERPOLATED, HELD, INTERPOLATED))  # c not there yet: as it appeared
        self.assertLess(angle_deg(sample.orientations["c"], yaw(45)), 1e-4)
        self.assertEqual(view.sample_at_tick(110).statuses["c"], INTERPOLATED)
        view.add_frame(view_frames(SNAPSHOT, 200, self.decoder, rests={5: yaw(1)},
                                   entries={5: "z"}, bits=32), received_ns=T0)
        self.assertEqual(sorted(view.sample_at_tick(150).orientations), ["z"])
        self.assertEqual(view.sample_at_tick(150).status, HELD)  # before the SNAPSHOT

    def test_orientations_are_sign_continuous(self):
        view = InterpolatedRoom(tick_hz=60)
        view.add_frame(self.first, received_ns=T0)
        # b's rest sent negated (q and -q are the same rotation) at 105.
        view.add_frame(view_frames(DELTA, 105, self.decoder, rests={1: yaw(-30)}, bits=32,
                                   raw={"rest_orientations": senc.float_orientations(
                                       [senc.negate(yaw(-30))])}), received_ns=T0)
        a = view.sample_at_tick(104).orientations["b"]
        b = view.sample_at_tick(106).orientations["b"]
        self.assertGreater(sum(x * y for x, y in zip(a, b)), 0.99)

    def test_frames_of_another_encoding_are_refused(self):
        view = InterpolatedRoom(tick_hz=60)
        view.add_frame(self.first, received_ns=T0)
        proto = rc.Frame("arena", 101, T0 + 101 * TICK_NS, "DELTA",
                         {"a": rc.ObjectState(yaw(1))})
        with self.assertRaisesRegex(ValueError, "PROTO or COMPACT frame"):
            view.add_frame(proto, received_ns=T0)
        # A heartbeat without segments is accepted.
        view.add_frame(rc.Frame("arena", 102, T0 + 102 * TICK_NS, "DELTA"), received_ns=T0)
        self.assertEqual(view.tick, 102)
        proto_view = InterpolatedRoom()
        proto_view.add_frame(rc.Frame("arena", 1, T0, "SNAPSHOT", {"a": rc.ObjectState(yaw(1))}))
        with self.assertRaisesRegex(ValueError, "SEGMENTS frame"):
            proto_view.add_frame(view_frames(DELTA, 101, self.decoder, rests={1: yaw(3)}))
        with self.assertRaisesRegex(ValueError, "SEGMENTS"):
            proto_view.sample_at_tick(3)
        with self.assertRaisesRegex(ValueError, "tick_hz"):
            InterpolatedRoom(tick_hz=0)


if __name__ == "__main__":
    unittest.main()
