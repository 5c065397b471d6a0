"""Decoding SEGMENTS frames (rotsync.v1.SegmentsFrame): each object's
*motion* (at rest, or a turn evaluated tick by tick with a closed form),
sent when it changes, so that a steady turn costs one frame.

The wire format is the one proto/rotsync/v1/rotsync.proto states at
SegmentsFrame (normative). Index lists, the index table and smallest-three
orientations are COMPACT's (compact.py's helpers); orientations may also be
four little-endian float32 (component_bits 32); a turn's record is varint
k0 (its step at the frame's tick), varint 2 n + negate, fixed32 fraction.

Decoding is strict, as COMPACT's: every count is checked against the bytes
before anything is expanded, a malformed payload raises SegmentsFrameError
naming the field, and a frame that fails changes nothing in the decoder.

Quaternions are (x, y, z, w) tuples; ticks are room tick numbers (ints, or
floats for a render time between ticks).

Thread-safety: a SegmentsDecoder belongs to one stream and is not
thread-safe; feed it that stream's frames in order, from one thread.
Rest and Turn are immutable values, safe to share.
"""
import math
import struct
from dataclasses import dataclass
from types import MappingProxyType
from typing import Union

from .compact import (MAX_COMPONENT_BITS, MIN_COMPONENT_BITS, CompactFrameError, TableUpdate,
                      check_length, check_max_error_deg, decode_orientations, index_runs,
                      read_varint)
from .types import Frame, ObjectState, Quat

FLOAT_COMPONENT_BITS = 32  # component_bits of orientations sent as four float32
MAX_STEPS = 2 ** 31 - 1    # the largest steps a turn record may give
_NLERP_ANGLE = 1e-6        # rad (as 4-vectors): below it, the proto's normalised lerp
_MIN_FLOAT_NORM = 1e-3     # float orientations shorter than this are no rotation
_SNAPSHOT = 1              # rotsync.v1.FRAME_KIND_SNAPSHOT
_MIN_RECORD_BYTES = 6      # a turn record: two 1-byte varints and a fixed32
_FLOAT_QUAT = struct.Struct("<4f")
_FRACTION = struct.Struct("<f")

Tick = Union[int, float]


class SegmentsFrameError(CompactFrameError):
    """A SEGMENTS frame that does not follow rotsync.v1.SegmentsFrame (a bug
    in the server, or corrupted data); the message names the field. A
    CompactFrameError (the client's frame error), so code and streams that
    handle COMPACT's handle it: the stream cannot be decoded further."""


@dataclass(frozen=True)
class Rest:
    """At rest: the orientation is `orientation` at every tick."""
    orientation: Quat

    def at(self, tick: Tick) -> Quat:
        return self.orientation


@dataclass(frozen=True)
class Turn:
    """A turn as SegmentsFrame states it: at tick T, with k = T - origin,
    `target` when k >= steps, slerp(start, target, min(1, k * fraction))
    when 0 < k < steps, `start` when k <= 0. T may be fractional (a render
    time between ticks). `target` has the sign the turn needs (as decoded:
    never re-aligned with `start`), `fraction` > 0 (of the arc per step,
    a float32's value), steps >= 1 (the arrival step)."""
    origin: int
    start: Quat
    target: Quat
    fraction: float
    steps: int

    def at(self, tick: Tick) -> Quat:
        k = tick - self.origin
        if k >= self.steps:
            return self.target  # exactly: the turn has arrived
        if k <= 0:
            return self.start
        return _slerp(self.start, self.target, min(1.0, k * self.fraction))


Motion = Union[Rest, Turn]


def _slerp(s, t, x):
    """The proto's slerp: acos of the dot product, no sign change, the
    normalised lerp below 1e-6 rad; `t` when the result has no length (only
    for s = -t, which no server sends)."""
    dot = max(-1.0, min(1.0, sum(a * b for a, b in zip(s, t))))
    a = math.acos(dot)
    sa = math.sin(a)
    if a < _NLERP_ANGLE or sa == 0.0:
        ws, wt = 1.0 - x, x
    else:
        ws, wt = math.sin((1.0 - x) * a) / sa, math.sin(x * a) / sa
    q = [ws * p + wt * r for p, r in zip(s, t)]
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q) if n > 0 else t


def segment_orientation_bytes(count, component_bits):
    """Bytes that `count` orientations of `component_bits` take."""
    if component_bits == FLOAT_COMPONENT_BITS:
        return 16 * count
    return (count * (2 + 3 * component_bits) + 7) // 8


def check_segment_bits(component_bits):
    """Raises SegmentsFrameError unless component_bits is 4..16 or 32."""
    if component_bits != FLOAT_COMPONENT_BITS and \
            not MIN_COMPONENT_BITS <= component_bits <= MAX_COMPONENT_BITS:
        raise SegmentsFrameError(
            f"component_bits is {component_bits}, not within {MIN_COMPONENT_BITS}.."
            f"{MAX_COMPONENT_BITS} or {FLOAT_COMPONENT_BITS} (floats)")


def decode_segment_orientations(data, count, component_bits, name):
    """`count` orientations from field `name`'s bytes, which must be exactly
    their size: smallest-three (compact.decode_orientations: unit, the
    largest component positive) or, at 32 bits, four float32 each, sign
    kept, normalised. Raises SegmentsFrameError naming `name` for a wrong
    length, and for floats that are not finite or have no length."""
    check_segment_bits(component_bits)
    if component_bits != FLOAT_COMPONENT_BITS:
        return decode_orientations(data, count, component_bits, name, SegmentsFrameError)
    data = bytes(data)
    check_length(data, segment_orientation_bytes(count, component_bits), count,
                 "orientations of four float32", name, SegmentsFrameError)
    out = []
    for k, q in enumerate(_FLOAT_QUAT.iter_unpack(data)):
        n = math.sqrt(sum(c * c for c in q))
        if not math.isfinite(n) or n < _MIN_FLOAT_NORM:
            raise SegmentsFrameError(f"{name}: orientation {k} is {q}, not a rotation "
                                     f"(not finite, or of length {n})")
        out.append(tuple(c / n for c in q))
    return out


def decode_turn_records(data, count):
    """`count` turn records [(k0, steps, negate, fraction)] from the bytes of
    SegmentsFrame.turns, which must hold exactly that many. Raises
    SegmentsFrameError naming `turns` for truncated or over-long varints or
    fractions, steps of 0 or past 2^31 - 1, a fraction that is not finite
    and positive, and bytes left over."""
    data = bytes(data)
    if count * _MIN_RECORD_BYTES > len(data):
        raise SegmentsFrameError(f"turns: {len(data)} bytes, too short for {count} turn "
                                 f"records (at least {_MIN_RECORD_BYTES} bytes each)")
    records = []
    pos = 0
    for r in range(count):
        k0, pos = read_varint(data, pos, f"turns: record {r}'s step", SegmentsFrameError)
        steps2, pos = read_varint(data, pos, f"turns: record {r}'s steps",
                                  SegmentsFrameError)
        steps = steps2 >> 1
        if not 1 <= steps <= MAX_STEPS:
            raise SegmentsFrameError(f"turns: record {r} has steps {steps}, not within "
                                     f"1..{MAX_STEPS}")
        if len(data) - pos < 4:
            raise SegmentsFrameError(f"turns: record {r}'s fraction is truncated "
                                     f"({len(data) - pos} of 4 bytes)")
        (fraction,) = _FRACTION.unpack_from(data, pos)
        pos += 4
        if not (math.isfinite(fraction) and fraction > 0):
            raise SegmentsFrameError(f"turns: record {r} has fraction {fraction}, not finite "
                                     f"and positive")
        records.append((k0, steps, bool(steps2 & 1), fraction))
    if pos != len(data):
        raise SegmentsFrameError(f"turns: {len(data) - pos} bytes more than {count} turn "
                                 f"records take ({pos} bytes)")
    return records


def _negated(q):
    return (-q[0], -q[1], -q[2], -q[3])


class SegmentsDecoder:
    """One stream's SEGMENTS state: the index -> object id table and each
    object's motion (Rest or Turn).

    decode(frame message) returns the stream's next Frame (types.Frame):
    removed ids, `motions` (id -> the Rest or Turn the frame carries), and,
    so that RoomState-style consumers see the changes, `objects` with the
    orientations of those objects at the frame's tick; component_bits (4 to
    16, or 32 for floats) and max_error_deg (the bound at every tick). The
    orientation of every object held, at any tick, integer or fractional,
    is orientation_at() / orientations_at(): that is the point of the
    encoding (a turn under way is in no frame). PROTO frames pass through
    unchanged (a PROTO SNAPSHOT empties the decoder).

    The decoder must follow every frame of the stream, in order, from its
    first (a SNAPSHOT, which replaces everything), or, for a stream resumed
    with resume_from_tick, from a copy() of the previous stream's decoder
    as it was after the frame resumed from (the first frame is then a
    COALESCED frame against it, or a SNAPSHOT). Not thread-safe.
    """

    def __init__(self):
        self._ids = {}      # index -> object id
        self._motions = {}  # object id -> Rest or Turn
        self.component_bits = None  # of the last SEGMENTS frame applied
        self.max_error_deg = None
        self.tick = None  # of the last SEGMENTS frame applied

    @property
    def table(self):
        """A read-only view: index -> object id."""
        return MappingProxyType(self._ids)

    @property
    def motions(self):
        """A read-only view: object id -> its Rest or Turn."""
        return MappingProxyType(self._motions)

    def copy(self):
        """A new decoder with a copy of this one's table and motions (and
        precision): what a resumed SEGMENTS stream starts from
        (subscribe(..., decoder=previous.decoder) makes one), so that the
        two never share state."""
        other = SegmentsDecoder()
        other._ids = dict(self._ids)
        other._motions = dict(self._motions)
        other.component_bits = self.component_bits
        other.max_error_deg = self.max_error_deg
        other.tick = self.tick
        return other

    def reset(self):
        """Forgets everything (a new stream that does not resume)."""
        self._ids.clear()
        self._motions.clear()
        self.component_bits = None
        self.max_error_deg = None
        self.tick = None

    def orientation_at(self, object_id, tick: Tick) -> Quat:
        """The orientation of `object_id` at `tick` (an int, or a float
        between ticks), from the motion held; KeyError for an object not
        held. Right for ticks from that of the frame that gave the motion
        up to that of the next frame (which may replace it)."""
        motion = self._motions.get(object_id)
        if motion is None:
            raise KeyError(f"object {object_id!r} is not held by this decoder")
        return motion.at(tick)

    def orientations_at(self, tick: Tick):
        """{object id: orientation at `tick`} for every object held."""
        return {object_id: m.at(tick) for object_id, m in self._motions.items()}

    def decode(self, frame_message):
        """A rotsync.v1.Frame message -> types.Frame; see the class."""
        return Frame.from_message(frame_message, decoder=self)

    def apply(self, frame_message):
        """Applies a Frame message that carries `segments`. Returns (objects
        {id: ObjectState at the frame's tick}, removed ids, component_bits,
        max_error_deg, motions {id: Rest or Turn}). Raises
        SegmentsFrameError, leaving the decoder as it was, for a malformed
        one."""
        m = frame_message
        if m.objects or m.removed_object_ids:
            raise SegmentsFrameError("a frame with segments must not also carry objects or "
                                     "removed_object_ids")
        s = m.segments
        bits = s.component_bits
        check_segment_bits(bits)
        check_max_error_deg(s.max_error_deg, SegmentsFrameError)
        removed_runs = index_runs(s.removed, "removed", SegmentsFrameError)
        rested_runs = index_runs(s.rested, "rested", SegmentsFrameError)
        turning_runs = index_runs(s.turning, "turning", SegmentsFrameError)
        # Counts are checked against the bytes (the decoders below do so
        # first) before any list is expanded.
        rest_count = sum(n for _, n in rested_runs)
        turn_count = sum(n for _, n in turning_runs)
        rests = decode_segment_orientations(s.rest_orientations, rest_count, bits,
                                            "rest_orientations")
        ends = decode_segment_orientations(s.turn_orientations, 2 * turn_count, bits,
                                           "turn_orientations")
        records = decode_turn_records(s.turns, turn_count)

        update = TableUpdate(self._ids, m.kind == _SNAPSHOT, removed_runs, s.index_entries,
                             SegmentsFrameError)
        motions = {}
        self._collect(update, rested_runs, "rested", motions,
                      (Rest(q) for q in rests))
        self._collect(update, turning_runs, "turning", motions,
                      self._turns(m.tick, bits, ends, records))

        # Commit: everything is checked.
        removed = update.removed_ids()
        held = {} if update.base is not self._ids else self._motions
        for object_id in removed:
            held.pop(object_id, None)
        for index, object_id in update.entries.items():
            previous = update.base.get(index)
            if previous is not None and previous != object_id:
                held.pop(previous, None)  # the index was given to another object
        held.update(motions)
        self._motions = held
        self._ids = update.commit(self._ids)
        self.component_bits = bits
        self.max_error_deg = s.max_error_deg
        self.tick = m.tick
        objects = {object_id: ObjectState(motion.at(m.tick))
                   for object_id, motion in motions.items()}
        return objects, removed, bits, s.max_error_deg, motions

    @staticmethod
    def _turns(tick, bits, ends, records):
        """Turn values from the decoded orientations (s, t pairs) and records."""
        for r, (k0, steps, negate, fraction) in enumerate(records):
            # A turn started at tick T is at step 1 there: at most one past
            # the tick (origin -1 for a turn of tick 0).
            if k0 > tick + 1:
                raise SegmentsFrameError(f"turns: record {r}'s step {k0} is past tick {tick} + 1")
            start, target = ends[2 * r], ends[2 * r + 1]
            if negate and bits != FLOAT_COMPONENT_BITS:
                target = _negated(target)  # floats keep the sign they were sent with
            yield Turn(tick - k0, start, target, fraction, steps)

    @staticmethod
    def _collect(update, runs, name, motions, values):
        """motions[id] = value for each index of `runs` (field `name`), in
        order; SegmentsFrameError for an index without a table entry or an
        object listed twice (under two indexes, or both rested and turning)."""
        values = iter(values)
        for first, n in runs:
            for i in range(first, first + n):
                object_id = update.id_of(i)
                if object_id is None:
                    raise SegmentsFrameError(f"{name}: index {i} has no index table entry")
                if object_id in motions:
                    raise SegmentsFrameError(f"{name}: object {object_id!r} (index {i}) is "
                                             f"given two motions in one frame")
                motions[object_id] = next(values)
