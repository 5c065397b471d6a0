'use strict';
// A test-side SEGMENTS encoder, written from rotsync.v1.SegmentsFrame's
// comment (the normative spec) and independent of the client's decoder:
// index lists and smallest-three come from the COMPACT test encoder
// (compact_encoder.js, written from CompactFrame's comment), 32-bit
// orientations as four little-endian float32s, turn records as varint k0,
// varint 2 n + negate, float32 f. Also the exact (double precision,
// unquantised) closed form the decoder's results are checked against, and
// the bounds the proto promises. Plain, not fast.

const {
  varint, indexList, orientations, boundDeg,
} = require('./compact_encoder');

const FLOAT_BITS = 32;
const DEG = 180 / Math.PI;

const arr = (q) => (Array.isArray(q) ? q : [q.x, q.y, q.z, q.w]);
const obj = ([x, y, z, w]) => ({ x, y, z, w });

function unit(q) {
  const a = arr(q);
  const n = Math.hypot(...a);
  return obj(a.map((c) => c / n));
}

const dot4 = (a, b) => a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
const neg = (q) => ({ x: -q.x, y: -q.y, z: -q.z, w: -q.w });

/** The sign smallest-three sends q with: that of its first largest-magnitude component (x y z w order). */
function wireSign(quat) {
  const q = arr(quat);
  let k = 0;
  for (let i = 1; i < 4; i += 1) if (Math.abs(q[i]) > Math.abs(q[k])) k = i;
  return q[k] < 0 ? -1 : 1;
}

/** Orientations as four little-endian float32s each (x, y, z, w, sign kept). */
function floats(quats) {
  const out = Buffer.alloc(16 * quats.length);
  quats.forEach((q, j) => arr(q).forEach((c, i) => out.writeFloatLE(c, 16 * j + 4 * i)));
  return out;
}

/** Orientations of a SEGMENTS field at `bits` (4..16 smallest-three, 32 floats). */
function segmentOrientations(quats, bits) {
  return bits === FLOAT_BITS ? floats(quats) : orientations(quats, bits);
}

function float32LE(value) {
  const b = Buffer.alloc(4);
  b.writeFloatLE(value, 0);
  return [...b];
}

/** One turn record's bytes: varint k0, varint 2 steps + negate, float32 fraction. */
function turnRecord({ k0, steps, negate = false, fraction }) {
  return [...varint(k0), ...varint(2n * BigInt(steps) + (negate ? 1n : 0n)), ...float32LE(fraction)];
}

/**
 * A turn from start to target at stepRad (a 3D angle) per tick, as the
 * server plans one: target sign-aligned with start (the short way),
 * fraction the float32 share of the arc per step, steps the first n with
 * n * fraction >= 1.
 */
function planTurn(start, target, stepRad) {
  const s = unit(start);
  let t = unit(target);
  if (dot4(s, t) < 0) t = neg(t);
  // The rotation angle: twice the 4D angle, which is twice this atan2.
  const angle = 4 * Math.atan2(Math.hypot(t.x - s.x, t.y - s.y, t.z - s.z, t.w - s.w),
    Math.hypot(t.x + s.x, t.y + s.y, t.z + s.z, t.w + s.w));
  const fraction = Math.fround(Math.min(1, stepRad / angle));
  let steps = Math.max(1, Math.ceil(1 / fraction));
  while (steps > 1 && (steps - 1) * fraction >= 1) steps -= 1;
  while (steps * fraction < 1) steps += 1;
  return { start: s, target: t, fraction, steps };
}

/** The exact orientation of `turn` (unquantised, double) with origin `origin` at a tick (fractional too). */
function exactTurnAt(turn, origin, tick) {
  const k = tick - origin;
  if (k <= 0) return turn.start;
  if (k >= turn.steps) return turn.target;
  const x = Math.min(1, k * turn.fraction);
  const s = turn.start;
  const t = turn.target;
  const a = Math.acos(Math.min(1, Math.max(-1, dot4(s, t))));
  const [ws, wt] = a < 1e-9 ? [1 - x, x] : [Math.sin((1 - x) * a) / Math.sin(a), Math.sin(x * a) / Math.sin(a)];
  return unit([ws * s.x + wt * t.x, ws * s.y + wt * t.y, ws * s.z + wt * t.z, ws * s.w + wt * t.w]);
}

/**
 * The bound the proto promises at every tick, in radians: sqrt(2) times
 * the endpoints' bound e (the COMPACT one of `bits`) plus e^2 plus 1e-6
 * (rotsync::wire::segments_max_error_rad's terms, e taken from the COMPACT
 * test encoder's documented or derived bound), or 1e-5 for floats.
 */
function segmentsBoundRad(bits) {
  if (bits === FLOAT_BITS) return 1e-5;
  const e = boundDeg(bits) / DEG;
  return Math.SQRT2 * e + e * e + 1e-6;
}

const TICK_NS = 16666667n; // 60 Hz, rounded
const T0 = 1700000000000000000n;

/** The serverTime of `tick` ({seconds, nanos}), at tickNs per tick after T0. */
function serverTime(tick, tickNs = TICK_NS) {
  const ns = T0 + BigInt(tick) * tickNs;
  return { seconds: Number(ns / 1000000000n), nanos: Number(ns % 1000000000n) };
}

/**
 * A frame as the client receives it (camelCase, proto-loader's shape) with
 * segments: rests {index: quaternion}; turns {index: {start, target,
 * fraction, steps, k0, negate?}} (negate defaults to what the spec says:
 * with smallest-three, whether start's and target's wire signs differ;
 * never with floats); removed indexes; entries {index: object id}; raw
 * overrides segments' fields.
 */
function segmentsFrame(kind, tick, {
  rests = {}, turns = {}, removed = [], entries = {}, bits = 10, maxErrorDeg, raw = {}, tickNs,
} = {}) {
  const rested = Object.keys(rests).map(Number).sort((a, b) => a - b);
  const turning = Object.keys(turns).map(Number).sort((a, b) => a - b);
  const ends = turning.flatMap((i) => [turns[i].start, turns[i].target]);
  const records = turning.flatMap((i) => {
    const t = turns[i];
    const negate = t.negate ?? (bits !== FLOAT_BITS && wireSign(t.start) !== wireSign(t.target));
    return turnRecord({ ...t, negate });
  });
  const segments = {
    componentBits: bits,
    maxErrorDeg: maxErrorDeg ?? (bits === FLOAT_BITS || (bits >= 4 && bits <= 16)
      ? segmentsBoundRad(bits) * DEG : 1),
    indexEntries: Object.entries(entries).map(([index, objectId]) => ({ index: Number(index), objectId })),
    removed: indexList([...removed].sort((a, b) => a - b)),
    rested: indexList(rested),
    restOrientations: segmentOrientations(rested.map((i) => rests[i]), bits),
    turning: indexList(turning),
    turns: Buffer.from(records),
    turnOrientations: segmentOrientations(ends, bits),
    ...raw,
  };
  return {
    objects: [],
    removedObjectIds: [],
    roomId: 'arena',
    tick,
    serverTime: serverTime(tick, tickNs),
    kind: `FRAME_KIND_${kind}`,
    compact: null,
    segments,
  };
}

module.exports = {
  FLOAT_BITS, wireSign, floats, segmentOrientations, turnRecord, planTurn, exactTurnAt,
  segmentsBoundRad, segmentsFrame, serverTime, unit, neg, dot4, TICK_NS, T0,
};
