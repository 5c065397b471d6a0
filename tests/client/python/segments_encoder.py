"""A test-side SEGMENTS encoder, written from rotsync.v1.SegmentsFrame's
comment (the normative spec) and independent of the client's decoder, to
build frames the decoder is checked against; and a reference evaluation of
a turn by another formula (s (s^-1 t)^x) than the proto's (sin weights).

Index lists and smallest-three orientations are COMPACT's (compact_encoder).
Not a production encoder: it favours plainness over speed.
"""
import math
import struct
from dataclasses import dataclass

import compact_encoder as cenc

FLOAT_BITS = 32
FLOAT_BOUND_RAD = 1e-5  # the proto's bound with 32-bit components


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def conj(q):
    return (-q[0], -q[1], -q[2], q[3])


def axis_angle(axis, angle):
    n = math.sqrt(sum(c * c for c in axis))
    s = math.sin(angle / 2) / n
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


def negate(q):
    return tuple(-c for c in q)


def largest_sign(q):
    """The sign smallest-three gives q: that of its first largest-magnitude
    component (x, y, z, w order), which the encoding makes positive."""
    k = max(range(4), key=lambda i: abs(q[i]))
    return -1.0 if q[k] < 0 else 1.0


@dataclass(frozen=True)
class TurnSpec:
    """A turn as the server holds it: origin tick, start s, target t (with
    the sign the turn needs), fraction per step (a double; the wire sends
    it as a float32) and steps (the first n with n f >= 1)."""
    origin: int
    start: tuple
    target: tuple
    fraction: float
    steps: int

    def exact_at(self, tick):
        """The orientation at a (fractional) tick, as s (s^-1 t)^x with x =
        min(1, k f): the same curve as the proto's slerp, another formula."""
        k = tick - self.origin
        if k >= self.steps:
            return self.target
        if k <= 0:
            return self.start
        x = min(1.0, k * self.fraction)
        r = qmul(conj(self.start), self.target)  # s^-1 t, w = s . t
        v = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
        if v == 0.0:
            return self.start
        a = math.atan2(v, r[3])  # in [0, pi]: no sign change
        s = math.sin(x * a) / v
        return qmul(self.start, (r[0] * s, r[1] * s, r[2] * s, math.cos(x * a)))


def make_turn(origin, start, axis, angle, step_angle):
    """A turn from `start` by `angle` (radians, 3D) about `axis`, at
    step_angle radians per tick; its target has the sign of start * the
    rotation (so a turn of pi about axis and one about -axis differ)."""
    target = qmul(start, axis_angle(axis, angle))
    fraction = step_angle / angle
    steps = math.ceil(1.0 / fraction)
    while steps > 1 and (steps - 1) * fraction >= 1.0:
        steps -= 1
    while steps * fraction < 1.0:
        steps += 1
    return TurnSpec(origin, start, target, fraction, steps)


def float_orientations(quats):
    """Four little-endian float32 per orientation, x y z w, sign kept."""
    return b"".join(struct.pack("<4f", *q) for q in quats)


def orientations(quats, bits):
    if bits == FLOAT_BITS:
        return float_orientations(quats)
    return cenc.orientations(quats, bits)


def turn_record(k0, steps, negate_bit, fraction):
    """varint k0, varint 2 steps + negate, fraction as a little-endian float32."""
    return (cenc.varint(k0) + cenc.varint(2 * steps + (1 if negate_bit else 0))
            + struct.pack("<f", fraction))


def negate_bit(turn, bits):
    """Whether a turn's record says to negate its target: with
    smallest-three, when s and t are sent with different signs; never with
    floats (which keep the sign)."""
    if bits == FLOAT_BITS:
        return False
    return largest_sign(turn.start) != largest_sign(turn.target)


def segments_fields(tick, rests=None, turns=None, removed=(), bits=10):
    """The byte fields of a SegmentsFrame at `tick`: rests {index: q},
    turns {index: TurnSpec}, removed indexes."""
    rests = dict(sorted((rests or {}).items()))
    turns = dict(sorted((turns or {}).items()))
    ends = []
    records = b""
    for turn in turns.values():
        ends += [turn.start, turn.target]
        records += turn_record(tick - turn.origin, turn.steps, negate_bit(turn, bits),
                               turn.fraction)
    return dict(removed=cenc.index_list(sorted(removed)),
                rested=cenc.index_list(rests), rest_orientations=orientations(rests.values(), bits),
                turning=cenc.index_list(turns), turns=records,
                turn_orientations=orientations(ends, bits))


def bound_rad(bits):
    """The bound at every tick (radians): sqrt(2) times the endpoints'
    (compact_encoder.bound_deg) plus its square and float rounding, as the
    proto states it; 1e-5 rad for floats."""
    if bits == FLOAT_BITS:
        return FLOAT_BOUND_RAD
    e = math.radians(cenc.bound_deg(bits))
    return math.sqrt(2.0) * e + e * e + 1e-6


def bound_deg(bits):
    return math.degrees(bound_rad(bits))
