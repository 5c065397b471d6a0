'use strict';
// A test-side COMPACT encoder, written from rotsync.v1.CompactFrame's comment
// (the normative spec) and independent of the client's decoder, to build
// frames the decoder is checked against; and quaternion helpers. Plain, not
// fast.

function varint(value) {
  const out = [];
  let v = BigInt(value);
  for (;;) {
    const b = Number(v & 0x7fn);
    v >>= 7n;
    if (v) out.push(b | 0x80);
    else {
      out.push(b);
      return out;
    }
  }
}

/** Bytes of explicit (gap, extra) pairs, canonical or not. */
function pairs(...list) {
  return Buffer.from(list.flatMap(([gap, extra]) => [...varint(gap), ...varint(extra)]));
}

/** Strictly increasing indexes -> bytes of varint pairs (gap, extra). */
function indexList(indexes) {
  const runs = [];
  let end = 0;
  for (let i = 0; i < indexes.length;) {
    if (i > 0 && indexes[i] <= indexes[i - 1]) throw new Error('not strictly increasing');
    let j = i;
    while (j + 1 < indexes.length && indexes[j + 1] === indexes[j] + 1) j += 1;
    runs.push([indexes[i] - end, j - i]);
    end = indexes[j] + 1;
    i = j + 1;
  }
  return pairs(...runs);
}

const arr = (q) => (Array.isArray(q) ? q : [q.x, q.y, q.z, q.w]);

/** [largest component's position, [n of the other three, x y z w order]]. */
function quantise(quat, bits) {
  let q = arr(quat);
  const norm = Math.hypot(...q);
  q = q.map((c) => c / norm);
  let k = 0;
  for (let i = 1; i < 4; i += 1) if (Math.abs(q[i]) > Math.abs(q[k])) k = i;
  if (q[k] < 0) q = q.map((c) => -c);
  const top = 2 ** bits - 1;
  const ns = [];
  for (let i = 0; i < 4; i += 1) {
    if (i !== k) ns.push(Math.min(top, Math.max(0, Math.round(((q[i] * Math.SQRT2 + 1) / 2) * top))));
  }
  return [k, ns];
}

/** Packed orientations, 2 + 3 * bits bits each, LSB first. */
function orientations(quats, bits) {
  let acc = 0n;
  let n = 0n;
  for (const q of quats) {
    const [k, ns] = quantise(q, bits);
    acc |= BigInt(k) << n;
    n += 2n;
    for (const v of ns) {
      acc |= BigInt(v) << n;
      n += BigInt(bits);
    }
  }
  const out = Buffer.alloc(Number((n + 7n) / 8n));
  for (let i = 0; i < out.length; i += 1) out[i] = Number((acc >> BigInt(8 * i)) & 0xffn);
  return out;
}

/**
 * The rotation angle between two orientations in degrees (q and -q alike):
 * 2 acos(|a . b|), computed as 4 atan2(|a - s b|, |a + s b|) (s the dot's
 * sign), exact near 0 too.
 */
function angleDeg(qa, qb) {
  let a = arr(qa);
  let b = arr(qb);
  const na = Math.hypot(...a);
  const nb = Math.hypot(...b);
  a = a.map((c) => c / na);
  b = b.map((c) => c / nb);
  const s = a.reduce((t, c, i) => t + c * b[i], 0) >= 0 ? 1 : -1;
  const d = Math.hypot(...a.map((c, i) => c - s * b[i]));
  const e = Math.hypot(...a.map((c, i) => c + s * b[i]));
  // atan2(|a - s b|, |a + s b|) is half the 4D angle between a and s b,
  // and the 4D angle is half the rotation angle.
  return (4 * Math.atan2(d, e) * 180) / Math.PI;
}

/** A deterministic generator of numbers in [0, 1) (mulberry32). */
function rng(seed) {
  let t = seed >>> 0;
  return () => {
    t = (t + 0x6d2b79f5) >>> 0;
    let r = Math.imul(t ^ (t >>> 15), 1 | t);
    r ^= r + Math.imul(r ^ (r >>> 7), 61 | r);
    return ((r ^ (r >>> 14)) >>> 0) / 4294967296;
  };
}

/** Uniform over rotations (Shoemake), {x, y, z, w}. */
function randomQuat(random) {
  const [u1, u2, u3] = [random(), random(), random()];
  const a = Math.sqrt(1 - u1);
  const b = Math.sqrt(u1);
  return {
    x: a * Math.sin(2 * Math.PI * u2),
    y: a * Math.cos(2 * Math.PI * u2),
    z: b * Math.sin(2 * Math.PI * u3),
    w: b * Math.cos(2 * Math.PI * u3),
  };
}

// The bounds rotsync.proto documents (degrees), by component bits.
const DOCUMENTED_BOUND_DEG = { 9: 0.5517, 10: 0.275, 12: 0.0686, 16: 0.0043 };

/**
 * A bound derived here for any component bits, looser than the documented
 * ones (see tests/client/python/compact_encoder.py: per-component error h,
 * the largest component's error at most 2 sqrt(3) |e| + 2 |e|^2, the chord
 * at most twice the error vector, the angle 4 asin(chord / 2)).
 */
function looseBoundDeg(bits) {
  const h = Math.SQRT2 / (2 * (2 ** bits - 1));
  const e = Math.sqrt(3) * h;
  const d = Math.hypot(e, 2 * Math.sqrt(3) * e + 2 * e * e);
  const chord = Math.min(2, 2 * d);
  return (4 * Math.asin(chord / 2) * 180) / Math.PI;
}

function boundDeg(bits) {
  return DOCUMENTED_BOUND_DEG[bits] ?? looseBoundDeg(bits);
}

const yaw = (deg) => {
  const r = (deg * Math.PI) / 360;
  return { x: 0, y: Math.sin(r), z: 0, w: Math.cos(r) };
};

/**
 * A frame as the client receives it (camelCase, proto-loader's shape) with
 * compact: changed {index: quaternion}, removed indexes, entries {index:
 * object id}; raw overrides compact's fields.
 */
function compactFrame(kind, tick, {
  changed = {}, removed = [], entries = {}, bits = 10, maxErrorDeg, raw = {},
} = {}) {
  const indexes = Object.keys(changed).map(Number).sort((a, b) => a - b);
  const compact = {
    componentBits: bits,
    maxErrorDeg: maxErrorDeg ?? (bits >= 4 && bits <= 16 ? boundDeg(bits) : 1),
    indexEntries: Object.entries(entries).map(([index, objectId]) => ({ index: Number(index), objectId })),
    removed: indexList([...removed].sort((a, b) => a - b)),
    changed: indexList(indexes),
    orientations: orientations(indexes.map((i) => changed[i]), bits),
    ...raw,
  };
  return {
    objects: [],
    removedObjectIds: [],
    roomId: 'arena',
    tick,
    serverTime: { seconds: 1700000000, nanos: tick },
    kind: `FRAME_KIND_${kind}`,
    compact,
  };
}

module.exports = {
  varint, pairs, indexList, quantise, orientations, angleDeg, rng, randomQuat, boundDeg,
  looseBoundDeg, DOCUMENTED_BOUND_DEG, yaw, compactFrame,
};
