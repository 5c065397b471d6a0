"""A test-side COMPACT encoder, written from rotsync.v1.CompactFrame's
comment (the normative spec) and independent of the client's decoder, to
build frames the decoder is checked against. Also quaternion helpers.

Not a production encoder: it favours plainness over speed.
"""
import math


def varint(value):
    out = bytearray()
    while True:
        b = value & 0x7F
        value >>= 7
        if value:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def index_list(indexes):
    """Strictly increasing indexes -> bytes of varint pairs (gap, extra)."""
    indexes = list(indexes)
    assert all(a < b for a, b in zip(indexes, indexes[1:])), "not strictly increasing"
    out = bytearray()
    end = 0
    i = 0
    while i < len(indexes):
        j = i
        while j + 1 < len(indexes) and indexes[j + 1] == indexes[j] + 1:
            j += 1
        out += varint(indexes[i] - end) + varint(j - i)
        end = indexes[j] + 1
        i = j + 1
    return bytes(out)


def pairs(*pairs_):
    """Bytes of explicit (gap, extra) pairs, canonical or not."""
    return b"".join(varint(g) + varint(e) for g, e in pairs_)


def quantise(q, bits):
    """(largest component's position, [n for the other three in x, y, z, w
    order]) of a quaternion, smallest-three."""
    norm = math.sqrt(sum(c * c for c in q))
    q = [c / norm for c in q]
    k = max(range(4), key=lambda i: abs(q[i]))
    if q[k] < 0:
        q = [-c for c in q]
    top = (1 << bits) - 1
    ns = []
    for i in range(4):
        if i != k:
            n = round((q[i] * math.sqrt(2.0) + 1.0) / 2.0 * top)
            ns.append(min(top, max(0, n)))
    return k, ns


def orientations(quats, bits):
    """Packed orientations, 2 + 3 * bits bits each, LSB first."""
    acc = 0
    nbits = 0
    for q in quats:
        k, ns = quantise(q, bits)
        acc |= k << nbits
        nbits += 2
        for n in ns:
            acc |= n << nbits
            nbits += bits
    return acc.to_bytes((nbits + 7) // 8, "little")


def normalise(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def angle_deg(a, b):
    """The rotation angle between two orientations, in degrees (q and -q
    alike): 2 acos(|a . b|), computed as 4 atan2(|a - s b|, |a + s b|)
    (s the sign of the dot product), which is exact near 0 too."""
    a = normalise(a)
    b = normalise(b)
    s = 1.0 if sum(x * y for x, y in zip(a, b)) >= 0 else -1.0
    d = math.sqrt(sum((x - s * y) ** 2 for x, y in zip(a, b)))
    e = math.sqrt(sum((x + s * y) ** 2 for x, y in zip(a, b)))
    return math.degrees(4.0 * math.atan2(d, e))


def random_quat(rng):
    """Uniform over rotations (Shoemake)."""
    u1, u2, u3 = rng.random(), rng.random(), rng.random()
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    return (a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2),
            b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3))


# The bounds rotsync.proto documents (degrees), by component_bits.
DOCUMENTED_BOUND_DEG = {9: 0.5517, 10: 0.2750, 12: 0.0686, 16: 0.0043}


def loose_bound_deg(bits):
    """A bound derived here for any component_bits, looser than the
    documented ones: each of the three components is off by at most
    h = sqrt(2) / (2 (2^bits - 1)), so |e| <= sqrt(3) h; the largest (at
    least 1/2) is then off by at most (sqrt(3) |e| + |e|^2) / (1/2 + w'),
    bounded by 2 sqrt(3) |e| + 2 |e|^2; the chord between the unit
    quaternions is at most twice the error vector's length (normalising
    at most doubles it), and the rotation angle is 4 asin(chord / 2)."""
    h = math.sqrt(2.0) / (2.0 * ((1 << bits) - 1))
    e = math.sqrt(3.0) * h
    d = math.sqrt(e * e + (2 * math.sqrt(3.0) * e + 2 * e * e) ** 2)
    chord = min(2.0, 2.0 * d)
    return math.degrees(4.0 * math.asin(chord / 2.0))


def bound_deg(bits):
    return DOCUMENTED_BOUND_DEG.get(bits, loose_bound_deg(bits))
