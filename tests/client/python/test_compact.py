"""rotsync_client.compact: the COMPACT decoder against frames built here by
a test-side encoder (compact_encoder.py, from the proto's spec), index list
edge cases, every malformed payload, and the stream's use of it. No server.

Environment (CMake sets it): ROTSYNC_PYTHON_STUBS (the generated stubs).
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
sys.path.insert(0, HERE)

import compact_encoder as enc  # noqa: E402
import rotsync_client as rc  # noqa: E402
from rotsync_client import CompactDecoder, CompactFrameError, RoomState  # noqa: E402
from rotsync_client._stubs import pb  # noqa: E402
from rotsync_client.client import resume_decoder, subscribe_request  # noqa: E402
from rotsync_client.compact import (MAX_INDEX, decode_index_list,  # noqa: E402
                                    decode_orientations, index_runs)
from rotsync_client.streams import Subscription  # noqa: E402

SNAPSHOT, DELTA, COALESCED = (pb.FRAME_KIND_SNAPSHOT, pb.FRAME_KIND_DELTA,
                              pb.FRAME_KIND_COALESCED)


def compact_frame(kind, tick, changed=None, removed=(), entries=None, bits=10,
                  max_error_deg=None, raw=None):
    """A Frame message with `compact`: changed {index: quaternion}, removed
    indexes, entries {index: object id}; raw overrides fields' bytes."""
    changed = dict(sorted((changed or {}).items()))
    c = pb.CompactFrame(
        component_bits=bits,
        max_error_deg=(max_error_deg if max_error_deg is not None
                       else enc.bound_deg(bits) if 4 <= bits <= 16 else 1.0),
        index_entries=[pb.CompactIndexEntry(index=i, object_id=o)
                       for i, o in (entries or {}).items()],
        removed=enc.index_list(sorted(removed)),
        changed=enc.index_list(changed),
        orientations=enc.orientations(changed.values(), bits))
    for name, value in (raw or {}).items():
        setattr(c, name, value)
    m = pb.Frame(room_id="arena", tick=tick, kind=kind, compact=c)
    m.server_time.seconds = 1_700_000_000
    m.server_time.nanos = tick
    return m


def yaw(deg):
    r = math.radians(deg) / 2
    return (0.0, math.sin(r), 0.0, math.cos(r))


class IndexListTest(unittest.TestCase):
    def test_the_proto_examples(self):
        self.assertEqual(enc.index_list([3, 4, 5, 9]), enc.pairs((3, 2), (3, 0)))
        self.assertEqual(decode_index_list(enc.pairs((3, 2), (3, 0))), [3, 4, 5, 9])
        self.assertEqual(decode_index_list(enc.pairs((0, 999))), list(range(1000)))
        self.assertEqual(index_runs(enc.pairs((0, 999))), [(0, 1000)])

    def test_edge_cases(self):
        self.assertEqual(decode_index_list(b""), [])
        self.assertEqual(decode_index_list(enc.pairs((0, 0))), [0])
        self.assertEqual(decode_index_list(enc.pairs((MAX_INDEX, 0))), [MAX_INDEX])
        self.assertEqual(decode_index_list(enc.pairs((MAX_INDEX - 2, 2))),
                         [MAX_INDEX - 2, MAX_INDEX - 1, MAX_INDEX])
        # Adjacent runs (gap 0 after the first): not canonical, still increasing.
        self.assertEqual(decode_index_list(enc.pairs((1, 0), (0, 1), (0, 0))), [1, 2, 3, 4])
        # Multi-byte varints, and a non-minimal varint (0 in two bytes).
        self.assertEqual(decode_index_list(enc.pairs((300, 0), (16384, 1))),
                         [300, 16685, 16686])
        self.assertEqual(decode_index_list(b"\x85\x00\x00"), [5])

    def test_round_trips(self):
        rng = random.Random(7)
        for _ in range(300):
            indexes = sorted(rng.sample(range(rng.choice([5, 200, 70000])), rng.randint(0, 5)))
            self.assertEqual(decode_index_list(enc.index_list(indexes)), indexes)

    def test_malformed(self):
        cases = {
            b"\x80": "truncated varint",                    # continuation, then nothing
            b"\x03": "no extra",                            # a gap without its extra
            b"\x03\x02\x81": "truncated varint",
            b"\xff" * 11: "longer than 10 bytes",
            enc.pairs((MAX_INDEX, 0), (0, 0)): "not strictly increasing",
            enc.pairs((MAX_INDEX, 1)): "not strictly increasing",
            enc.pairs((2 ** 63, 0)): "not strictly increasing",
        }
        for data, message in cases.items():
            with self.subTest(data=data), self.assertRaises(CompactFrameError) as e:
                index_runs(data, "changed")
            self.assertIn(message, str(e.exception))
            self.assertIn("changed", str(e.exception))


class OrientationTest(unittest.TestCase):
    SPECIAL = [(0, 0, 0, 1), (0, 0, 0, -1), (1, 0, 0, 0), (0, -1, 0, 0), (0, 0, 1, 0),
               (0.5, 0.5, 0.5, 0.5), (-0.5, 0.5, -0.5, 0.5), yaw(90), yaw(179.9), yaw(-45),
               (0.5, 0.5, 0.5, -0.5), (math.sqrt(0.5), 0, 0, math.sqrt(0.5)),
               (0.5, -0.5, 0.5 + 1e-9, 0.5)]

    def check(self, bits, quats):
        self.assertTrue(quats)
        decoded = decode_orientations(enc.orientations(quats, bits), len(quats), bits)
        self.assertEqual(len(decoded), len(quats))
        worst = 0.0
        for q, d in zip(quats, decoded):
            self.assertAlmostEqual(sum(c * c for c in d), 1.0, delta=1e-12)
            worst = max(worst, enc.angle_deg(q, d))
        self.assertLessEqual(worst, enc.bound_deg(bits), f"{bits} bits")
        return worst

    def test_every_precision_within_its_bound(self):
        rng = random.Random(11)
        for bits in range(4, 17):
            n = 3000 if bits in enc.DOCUMENTED_BOUND_DEG else 300
            with self.subTest(bits=bits):
                self.check(bits, self.SPECIAL + [enc.random_quat(rng) for _ in range(n)])

    def test_worst_case_largest_component_one_half(self):
        # Around the proven worst case (every component +-1/2, so the
        # largest is 1/2), the documented bounds hold.
        rng = random.Random(5)
        quats = []
        for _ in range(3000):
            q = [rng.choice((-0.5, 0.5)) + rng.uniform(-0.01, 0.01) for _ in range(4)]
            quats.append(enc.normalise(q))
        self.assertLess(max(max(map(abs, q)) for q in quats), 0.52)
        for bits in enc.DOCUMENTED_BOUND_DEG:
            self.check(bits, quats)

    def test_bits_are_packed_lsb_first(self):
        # By hand: largest y (1), then x, z, w as 5, 10, 7 in 4 bits:
        # 1 | 5 << 2 | 10 << 6 | 7 << 10 = 0x1E95.
        (q,) = decode_orientations(bytes([0x95, 0x1E]), 1, 4)
        s = 1 / math.sqrt(2)
        x, z, w = (10 / 15 - 1) * s, (20 / 15 - 1) * s, (14 / 15 - 1) * s
        y = math.sqrt(1 - x * x - z * z - w * w)
        for got, want in zip(q, (x, y, z, w)):
            self.assertAlmostEqual(got, want, delta=1e-12)

    def test_orientations_straddle_bytes(self):
        rng = random.Random(3)
        quats = [enc.random_quat(rng) for _ in range(9)]
        for bits in (5, 7, 11, 13):  # 17, 23, 35, 41 bits each
            self.check(bits, quats)

    def test_lengths_are_exact(self):
        data = enc.orientations([yaw(10), yaw(20)], 10)
        self.assertEqual(len(data), 8)
        with self.assertRaisesRegex(CompactFrameError, "too short"):
            decode_orientations(data[:-1], 2, 10)
        with self.assertRaisesRegex(CompactFrameError, "more than"):
            decode_orientations(data + b"\0", 2, 10)
        with self.assertRaisesRegex(CompactFrameError, "too short"):
            decode_orientations(data, 3, 10)
        for bits in (0, 3, 17, 32):
            with self.assertRaisesRegex(CompactFrameError, "component_bits"):
                decode_orientations(b"", 0, bits)


class DecoderTest(unittest.TestCase):
    def test_snapshot_then_deltas_through_room_state(self):
        d, state = CompactDecoder(), RoomState()
        f = d.decode(compact_frame(SNAPSHOT, 10, {0: yaw(10), 1: yaw(20), 2: yaw(30)},
                                   entries={0: "a", 1: "b", 2: "c"}))
        self.assertEqual((f.kind, f.tick, f.room_id), ("SNAPSHOT", 10, "arena"))
        self.assertEqual(f.server_time_ns, 1_700_000_000 * 10 ** 9 + 10)
        self.assertEqual((f.component_bits, f.max_error_deg), (10, 0.2750))
        self.assertEqual(dict(d.table), {0: "a", 1: "b", 2: "c"})
        self.assertEqual(f.removed, [])
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "b", "c"])
        self.assertLess(enc.angle_deg(state.get("b").orientation, yaw(20)), 0.275)
        self.assertIsNone(state.get("b").euler)
        # b deleted, d created at b's index (the smallest free), a turned.
        f = d.decode(compact_frame(DELTA, 11, {0: yaw(11), 1: yaw(-5)}, removed=[1],
                                   entries={1: "d"}))
        self.assertEqual(f.removed, ["b"])
        self.assertEqual(sorted(f.objects), ["a", "d"])
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "c", "d"])
        self.assertEqual(dict(d.table), {0: "a", 1: "d", 2: "c"})
        # A heartbeat: nothing, but the precision.
        f = d.decode(compact_frame(DELTA, 12))
        self.assertEqual((f.objects, f.removed, f.component_bits), ({}, [], 10))
        state.apply(f)
        self.assertEqual(state.tick, 12)
        self.assertEqual(len(state), 3)

    def test_deleted_and_created_again_is_in_both_lists(self):
        d, state = CompactDecoder(), RoomState()
        state.apply(d.decode(compact_frame(SNAPSHOT, 1, {0: yaw(1), 1: yaw(2)},
                                           entries={0: "a", 1: "b"})))
        # a deleted (index 0 freed), created again: gets index 0 again.
        f = d.decode(compact_frame(DELTA, 2, {0: yaw(50)}, removed=[0], entries={0: "a"}))
        self.assertEqual((f.removed, sorted(f.objects)), (["a"], ["a"]))
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "b"])
        self.assertLess(enc.angle_deg(state.get("a").orientation, yaw(50)), 0.275)
        # b deleted and created again at a new index while index 1 went to c.
        f = d.decode(compact_frame(DELTA, 3, {1: yaw(3), 2: yaw(4)}, removed=[1],
                                   entries={1: "c", 2: "b"}))
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "b", "c"])
        self.assertEqual(dict(d.table), {0: "a", 1: "c", 2: "b"})

    def test_unknown_removed_indexes_do_nothing(self):
        d = CompactDecoder()
        d.decode(compact_frame(SNAPSHOT, 1, {4: yaw(1)}, entries={4: "a"}))
        f = d.decode(compact_frame(DELTA, 2, removed=[0, 1, 2, 3, 5, 100]))
        self.assertEqual(f.removed, [])
        self.assertEqual(dict(d.table), {4: "a"})

    def test_a_huge_removed_run_is_bounded_by_the_table(self):
        d = CompactDecoder()
        d.decode(compact_frame(SNAPSHOT, 1, {7: yaw(1), 9: yaw(2)}, entries={7: "a", 9: "b"}))
        start = time.monotonic()
        f = d.decode(compact_frame(DELTA, 2, raw={"removed": enc.pairs((8, MAX_INDEX - 8))}))
        self.assertLess(time.monotonic() - start, 1.0)
        self.assertEqual(f.removed, ["b"])
        self.assertEqual(dict(d.table), {7: "a"})

    def test_a_snapshot_replaces_the_table(self):
        d = CompactDecoder()
        d.decode(compact_frame(SNAPSHOT, 1, {0: yaw(1), 1: yaw(2)}, entries={0: "a", 1: "b"}))
        f = d.decode(compact_frame(SNAPSHOT, 2, {0: yaw(3)}, entries={0: "z"}))
        self.assertEqual(list(f.objects), ["z"])
        self.assertEqual(dict(d.table), {0: "z"})
        with self.assertRaisesRegex(CompactFrameError, "index 1 has no index table entry"):
            d.decode(compact_frame(DELTA, 3, {1: yaw(4)}))

    def test_coalesced_frames_carry_entries_for_every_object(self):
        d, state = CompactDecoder(), RoomState()
        state.apply(d.decode(compact_frame(SNAPSHOT, 1, {0: yaw(1), 1: yaw(2), 2: yaw(3)},
                                           entries={0: "a", 1: "b", 2: "c"})))
        f = d.decode(compact_frame(COALESCED, 40, {0: yaw(9), 2: yaw(8), 3: yaw(7)},
                                   removed=[0, 1], entries={0: "a", 2: "c", 3: "d"}))
        self.assertEqual(f.kind, "COALESCED")
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["a", "c", "d"])
        self.assertEqual(state.tick, 40)

    def test_larger_rooms_and_every_precision(self):
        rng = random.Random(1)
        for bits in (4, 9, 10, 12, 16):
            quats = {i: enc.random_quat(rng) for i in range(0, 1500, 3)}
            d = CompactDecoder()
            f = d.decode(compact_frame(SNAPSHOT, 1, quats, entries={i: f"o{i}" for i in quats},
                                       bits=bits))
            self.assertEqual(len(f.objects), len(quats))
            worst = max(enc.angle_deg(f.objects[f"o{i}"].orientation, q)
                        for i, q in quats.items())
            self.assertLessEqual(worst, f.max_error_deg)

    def test_proto_frames_pass_through(self):
        d = CompactDecoder()
        d.decode(compact_frame(SNAPSHOT, 1, {0: yaw(1)}, entries={0: "a"}))
        m = pb.Frame(room_id="arena", tick=2, kind=DELTA, removed_object_ids=["x"],
                     objects=[pb.ObjectState(object_id="a", orientation=pb.Quaternion(w=1))])
        f = d.decode(m)
        self.assertEqual((f.component_bits, f.max_error_deg), (None, None))
        self.assertEqual(f.objects["a"].orientation, (0.0, 0.0, 0.0, 1.0))
        self.assertEqual(f.removed, ["x"])
        self.assertEqual(dict(d.table), {0: "a"})  # a PROTO delta leaves the table
        f = rc.Frame.from_message(m)  # no decoder needed without compact
        self.assertIsNone(f.component_bits)
        m.kind = SNAPSHOT
        d.decode(m)
        self.assertEqual(dict(d.table), {})
        with self.assertRaisesRegex(ValueError, "CompactDecoder"):
            rc.Frame.from_message(compact_frame(DELTA, 1))

    def test_malformed_frames_raise_and_change_nothing(self):
        ok = {0: yaw(1), 1: yaw(2)}
        two = enc.orientations(ok.values(), 10)
        cases = [
            ("truncated varint", dict(raw={"changed": b"\x00\x81"})),
            ("truncated varint", dict(raw={"removed": b"\x80\x80"})),
            ("no extra", dict(raw={"removed": b"\x05"})),
            ("not strictly increasing",
             dict(raw={"changed": enc.pairs((0, 0), (MAX_INDEX, 0)), "orientations": two})),
            ("not strictly increasing", dict(raw={"removed": enc.pairs((1, 0), (MAX_INDEX, 0))})),
            ("too short", dict(changed=ok, raw={"orientations": two[:-1]})),
            ("too short", dict(changed=ok, raw={"orientations": b""})),
            ("more than", dict(changed=ok, raw={"orientations": two + b"\0"})),
            ("more than", dict(raw={"orientations": b"\0"})),
            # A run claiming 2^32 objects against 8 bytes: refused before expanding.
            ("too short", dict(raw={"changed": enc.pairs((0, MAX_INDEX)), "orientations": two})),
            ("index 5 has no index table entry", dict(changed={0: yaw(1), 5: yaw(2)})),
            ("component_bits is 3", dict(bits=3, changed=ok)),
            ("component_bits is 17", dict(bits=17, changed=ok)),
            ("component_bits is 0", dict(bits=0)),
            ("max_error_deg", dict(max_error_deg=float("nan"))),
            ("max_error_deg", dict(max_error_deg=0.0)),
            ("given twice", None),
            ("empty object_id", dict(entries={7: ""})),
            ("must not also carry", None),
        ]
        for message, kwargs in cases:
            d = CompactDecoder()
            d.decode(compact_frame(SNAPSHOT, 1, ok, entries={0: "a", 1: "b"}))
            if message == "given twice":
                m = compact_frame(DELTA, 2)
                m.compact.index_entries.add(index=3, object_id="p")
                m.compact.index_entries.add(index=3, object_id="q")
            elif message == "must not also carry":
                m = compact_frame(DELTA, 2)
                m.removed_object_ids.append("a")
            else:
                m = compact_frame(DELTA, 2, **kwargs)
            with self.subTest(message=message, kwargs=kwargs):
                with self.assertRaises(CompactFrameError) as e:
                    d.decode(m)
                self.assertIn(message, str(e.exception))
                self.assertEqual(dict(d.table), {0: "a", 1: "b"})  # unchanged

    def test_a_failed_snapshot_keeps_the_old_table(self):
        d = CompactDecoder()
        d.decode(compact_frame(SNAPSHOT, 1, {0: yaw(1)}, entries={0: "a"}))
        with self.assertRaises(CompactFrameError):
            d.decode(compact_frame(SNAPSHOT, 2, {0: yaw(1)}, entries={0: "b"},
                                   raw={"orientations": b""}))
        self.assertEqual(dict(d.table), {0: "a"})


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
        frames = [compact_frame(SNAPSHOT, 1, {0: yaw(1)}, entries={0: "a"}),
                  compact_frame(DELTA, 2, {1: yaw(2)}, removed=[0], entries={1: "b"})]
        with Subscription(_FakeCall(frames)) as sub:
            f = sub.next_frame(timeout=10)
            self.assertEqual(list(f.objects), ["a"])
            # The second frame is queued, not yet applied to the table.
            self.assertEqual(dict(sub.decoder.table), {0: "a"})
            self.assertIs(sub.last_frame, f)
            f = sub.next_frame(timeout=10)
            self.assertEqual((f.removed, list(f.objects)), (["a"], ["b"]))
            self.assertEqual(dict(sub.decoder.table), {1: "b"})
            self.assertIsNone(sub.next_frame(timeout=10))

    def test_a_malformed_frame_ends_the_stream(self):
        frames = [compact_frame(SNAPSHOT, 1, {0: yaw(1)}, entries={0: "a"}),
                  compact_frame(DELTA, 2, {3: yaw(2)}),
                  compact_frame(DELTA, 3)]
        call = _FakeCall(frames)
        sub = Subscription(call)
        self.assertEqual(sub.next_frame(timeout=10).tick, 1)
        with self.assertRaisesRegex(CompactFrameError, "index 3"):
            sub.next_frame(timeout=10)
        self.assertTrue(call.cancelled)
        with self.assertRaisesRegex(CompactFrameError, "index 3"):
            sub.next_frame(timeout=10)
        self.assertEqual(sub.last_frame.tick, 1)


class ResumeTest(unittest.TestCase):
    """A COMPACT stream resumed with the previous stream's decoder."""

    def test_a_resumed_stream_applies_its_coalesced_frame_to_a_copy(self):
        old = Subscription(_FakeCall([
            compact_frame(SNAPSHOT, 1, {0: yaw(1), 1: yaw(2)}, entries={0: "a", 1: "b"})]))
        state = RoomState()
        state.apply(old.next_frame(timeout=10))
        request = subscribe_request("arena", encoding="compact", resume_from_tick=1,
                                    resume_tick_time=1_700_000_000_000_000_001)
        start = resume_decoder(request, old.decoder)
        self.assertIsNot(start, old.decoder)
        self.assertEqual(dict(start.table), {0: "a", 1: "b"})
        self.assertEqual(start.component_bits, 10)
        # What the old decoder does afterwards does not reach the copy.
        old.decoder.decode(compact_frame(DELTA, 2, removed=[0, 1], changed={2: yaw(3)},
                                         entries={2: "z"}))
        self.assertEqual(dict(start.table), {0: "a", 1: "b"})
        # a removed (index 0), c given index 0 again, b turned by its old index.
        new = Subscription(_FakeCall([compact_frame(COALESCED, 5, {0: yaw(4), 1: yaw(5)},
                                                    removed=[0], entries={0: "c"})]), start)
        self.assertIs(new.decoder, start)
        f = new.next_frame(timeout=10)
        self.assertEqual((f.kind, f.removed, sorted(f.objects)), ("COALESCED", ["a"], ["b", "c"]))
        state.apply(f)
        self.assertEqual(sorted(state.objects), ["b", "c"])
        self.assertLess(enc.angle_deg(state.objects["b"].orientation, yaw(5)), 0.3)
        self.assertEqual(dict(new.decoder.table), {0: "c", 1: "b"})
        old.cancel()
        new.cancel()

    def test_the_decoder_option_is_checked_before_the_call(self):
        compact_resume = subscribe_request("r", encoding="compact", resume_from_tick=3,
                                           resume_tick_time=1_700_000_000_000_000_000)
        with self.assertRaisesRegex(ValueError, "decoder"):
            resume_decoder(compact_resume, None)
        with self.assertRaisesRegex(TypeError, "decoder"):
            resume_decoder(compact_resume, {0: "a"})
        for proto in (subscribe_request("r", resume_from_tick=3,
                                        resume_tick_time=1_700_000_000_000_000_000),
                      subscribe_request("r", encoding="proto")):
            self.assertIsNone(resume_decoder(proto, None))
            with self.assertRaisesRegex(ValueError, "decoder"):
                resume_decoder(proto, CompactDecoder())
        # COMPACT without a resume: no decoder needed; one given is copied
        # (the SNAPSHOT that comes first replaces its table).
        self.assertIsNone(resume_decoder(subscribe_request("r", encoding="compact"), None))
        d = CompactDecoder()
        self.assertIsNot(resume_decoder(subscribe_request("r", encoding="compact"), d), d)

    def test_the_client_refuses_a_compact_resume_without_a_decoder(self):
        # Refused locally: the channel is never used (nothing listens there).
        with rc.Client("127.0.0.1:1") as c:
            for call in (c.subscribe, c.sync):
                with self.assertRaisesRegex(ValueError, "decoder"):
                    call("r", encoding="compact", resume_from_tick=3,
                         resume_tick_time=1_700_000_000_000_000_000)
                with self.assertRaisesRegex(ValueError, "decoder"):
                    call("r", decoder=CompactDecoder())


class SubscribeRequestTest(unittest.TestCase):
    def test_fields(self):
        r = subscribe_request("arena", ["a"], frame_interval_ticks=3, encoding="compact",
                              max_error_deg=0.1, resume_from_tick=42,
                              resume_tick_time=1_700_000_000_250_000_000)
        self.assertEqual((r.room_id, list(r.object_ids), r.frame_interval_ticks),
                         ("arena", ["a"], 3))
        self.assertEqual((r.encoding, r.max_error_deg, r.resume_from_tick),
                         (pb.FRAME_ENCODING_COMPACT, 0.1, 42))
        self.assertEqual((r.resume_tick_time.seconds, r.resume_tick_time.nanos),
                         (1_700_000_000, 250_000_000))
        self.assertEqual(subscribe_request("r").encoding, pb.FRAME_ENCODING_UNSPECIFIED)
        self.assertFalse(subscribe_request("r").HasField("resume_tick_time"))
        for value, want in (("proto", pb.FRAME_ENCODING_PROTO),
                            ("COMPACT", pb.FRAME_ENCODING_COMPACT),
                            ("FRAME_ENCODING_PROTO", pb.FRAME_ENCODING_PROTO),
                            (pb.FRAME_ENCODING_COMPACT, pb.FRAME_ENCODING_COMPACT)):
            self.assertEqual(subscribe_request("r", encoding=value).encoding, want)

    def test_misuse(self):
        with self.assertRaisesRegex(ValueError, "encoding"):
            subscribe_request("r", encoding="zip")
        with self.assertRaisesRegex(ValueError, "encoding"):
            subscribe_request("r", encoding=7)
        with self.assertRaisesRegex(TypeError, "resume_tick_time"):
            subscribe_request("r", resume_from_tick=3, resume_tick_time=1.5)


if __name__ == "__main__":
    unittest.main()
