'use strict';
// The SEGMENTS decoder (client/node/src/segments.js) against frames built
// here by a test-side encoder (segments_encoder.js, from the proto's spec):
// every precision (4..16 bits and 32-bit floats) within its bound at every
// tick of random turns, 180-degree ones included, the negate bit, arrival
// exactly at the target, fractional ticks, every malformed payload (each a
// SegmentsFrameError naming the field, the state left as it was), the wire
// shape proto-loader gives, the stream options, FrameStream's decoding, and
// InterpolatedRoom evaluating motions at the render tick. No server.

const assert = require('node:assert/strict');
const { EventEmitter } = require('node:events');
const { describe, it } = require('node:test');
const {
  SegmentsDecoder, SegmentsFrameError, CompactDecoder, CompactFrameError, RoomState, FrameStream,
  SyncStream, FrameEncoding, RotsyncClient, InterpolatedRoom, InterpolationStatus, motionAt,
} = require('../../../client/node');
const { decodeSegmentOrientations, decodeTurnRecords } = require('../../../client/node/src/segments');
const { MAX_INDEX } = require('../../../client/node/src/compact');
const { subscribeRequest, resumeDecoder } = require('../../../client/node/src/streams');
const { loadServices } = require('../../../client/node/src/proto');
const {
  angleDeg, rng, randomQuat, yaw, pairs, varint, compactFrame,
} = require('./compact_encoder');
const seg = require('./segments_encoder');

const { segmentsFrame, planTurn, exactTurnAt } = seg;
const { INTERPOLATED, HELD, EXTRAPOLATED } = InterpolationStatus;
const DEG = 180 / Math.PI;

function throwsSegments(fn, pattern) {
  assert.throws(fn, (err) => {
    assert.ok(err instanceof SegmentsFrameError, `${err && err.stack}`);
    assert.ok(err instanceof CompactFrameError);
    assert.equal(err.name, 'SegmentsFrameError');
    assert.equal(err.code, 'ERR_ROTSYNC_SEGMENTS_FRAME');
    assert.match(err.message, pattern);
    return true;
  });
}

/** Everything a decoder holds, comparable with deepEqual. */
function held(d) {
  return {
    table: Object.fromEntries(d.table),
    motions: Object.fromEntries([...d.motions].map(([id, m]) => [id, JSON.stringify(m)])),
    componentBits: d.componentBits,
    maxErrorDeg: d.maxErrorDeg,
    tick: d.tick,
  };
}

/** The rotation by `deg` degrees about a unit axis [x, y, z], times q (q first). */
function turnedBy(q, axis, deg) {
  const h = (deg / DEG) / 2;
  const r = { x: axis[0] * Math.sin(h), y: axis[1] * Math.sin(h), z: axis[2] * Math.sin(h), w: Math.cos(h) };
  return {
    x: q.w * r.x + q.x * r.w + q.y * r.z - q.z * r.y,
    y: q.w * r.y - q.x * r.z + q.y * r.w + q.z * r.x,
    z: q.w * r.z + q.x * r.y - q.y * r.x + q.z * r.w,
    w: q.w * r.w - q.x * r.x - q.y * r.y - q.z * r.z,
  };
}

function randomAxis(random) {
  const q = randomQuat(random);
  const n = Math.hypot(q.x, q.y, q.z);
  return [q.x / n, q.y / n, q.z / n];
}

const BITS = [4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, seg.FLOAT_BITS];

describe('SEGMENTS orientations and turn records', () => {
  it('decodes floats with their sign, exactly as float32', () => {
    const qs = [seg.unit([0.1, -0.2, 0.3, -0.9]), { x: 0, y: 0, z: 0, w: -1 }, yaw(33)];
    const got = decodeSegmentOrientations(seg.floats(qs), 3, 32, 'restOrientations');
    got.forEach((q, i) => {
      const f = [qs[i].x, qs[i].y, qs[i].z, qs[i].w].map(Math.fround);
      const n = Math.hypot(...f);
      assert.deepEqual([q.x, q.y, q.z, q.w], f.map((c) => c / n));
    });
    assert.equal(got[1].w, -1);
    // Zero or non-finite floats (no encoder makes them): refused, naming the field.
    for (const q of [[0, 0, 0, 0], [NaN, 0, 0, 1], [Infinity, 0, 0, 0]]) {
      throwsSegments(() => decodeSegmentOrientations(seg.floats([yaw(1), q]), 2, 32, 'turnOrientations'),
        /^turnOrientations: orientation 1 is .*not a rotation/);
    }
  });

  it('wants exactly the bytes the count takes', () => {
    const f = seg.floats([yaw(1), yaw(2)]);
    throwsSegments(() => decodeSegmentOrientations(f.subarray(0, 31), 2, 32, 'turnOrientations'),
      /^turnOrientations: 31 bytes, too short for 2 orientations of 32-bit float/);
    throwsSegments(() => decodeSegmentOrientations(Buffer.concat([f, Buffer.alloc(1)]), 2, 32, 'restOrientations'),
      /^restOrientations: 33 bytes, 1 more than/);
  });

  it('reads turn records', () => {
    const bytes = Buffer.from([
      ...seg.turnRecord({ k0: 0, steps: 1, fraction: 1 }),
      ...seg.turnRecord({ k0: 300, steps: 2 ** 31 - 1, negate: true, fraction: 2 ** -31 }),
      ...seg.turnRecord({ k0: 2 ** 40, steps: 7, fraction: Math.fround(0.15) }),
    ]);
    assert.deepEqual(decodeTurnRecords(bytes, 3), [
      { stepNow: 0, steps: 1, negate: false, fraction: 1 },
      { stepNow: 300, steps: 2 ** 31 - 1, negate: true, fraction: 2 ** -31 },
      { stepNow: 2 ** 40, steps: 7, negate: false, fraction: Math.fround(0.15) },
    ]);
    assert.deepEqual(decodeTurnRecords(Buffer.alloc(0), 0), []);
  });
});

describe('motionAt', () => {
  const s = yaw(0);
  const t = yaw(90);
  const turn = Object.freeze({ type: 'turn', origin: 100, start: s, target: t, fraction: 0.25, steps: 4 });

  it('is the start up to the origin and exactly the target from step n on', () => {
    for (const tick of [0, 99, 99.5, 100]) assert.equal(motionAt(turn, tick), s);
    for (const tick of [104, 104.001, 105, 1e15]) assert.equal(motionAt(turn, tick), t);
    const rest = Object.freeze({ type: 'rest', orientation: t });
    assert.equal(motionAt(rest, 0), t);
  });

  it('slerps in between, at whole and fractional ticks', () => {
    for (const k of [1, 2, 3, 0.5, 1.25, 3.999]) {
      assert.ok(angleDeg(motionAt(turn, 100 + k), yaw(90 * k * 0.25)) < 1e-9, `k ${k}`);
    }
  });

  it('caps a fractional step at the arc and keeps whole ticks the server\'s', () => {
    // fraction 0.3, steps 4: 4 * 0.3 >= 1, 3 * 0.3 < 1. At k 3.5 (3.5 * 0.3 > 1) the target.
    const m = { ...turn, fraction: 0.3 };
    assert.ok(angleDeg(motionAt(m, 103.5), t) < 1e-12);
    assert.ok(angleDeg(motionAt(m, 103), yaw(81)) < 1e-9);
  });

  it('uses nlerp for a tiny arc', () => {
    const tiny = { ...turn, target: yaw(1e-5) };
    const q = motionAt(tiny, 102);
    assert.ok(Math.abs(Math.hypot(q.x, q.y, q.z, q.w) - 1) < 1e-15);
    assert.ok(angleDeg(q, yaw(0.5e-5)) < 1e-9);
  });
});

describe('SegmentsDecoder: precision', () => {
  it('keeps every precision within its bound at every tick of random turns (180 degrees too)', () => {
    const random = rng(20240917);
    for (const bits of BITS) {
      const turns = {};
      const rests = {};
      const entries = {};
      const plans = {};
      const F = 1000;
      for (let i = 0; i < 48; i += 1) {
        const start = randomQuat(random);
        const deg = i % 4 === 0 ? 180 : i % 4 === 1 ? 179.5 + 0.5 * random() : 180 * random();
        const plan = planTurn(start, turnedBy(start, randomAxis(random), deg), (0.02 + 0.3 * random()));
        const k0 = Math.floor(random() * (plan.steps + 2));
        turns[i] = { ...plan, k0 };
        plans[`o${i}`] = { plan, origin: F - k0 };
        entries[i] = `o${i}`;
      }
      for (let i = 48; i < 64; i += 1) {
        rests[i] = randomQuat(random);
        entries[i] = `o${i}`;
      }
      const d = new SegmentsDecoder();
      const f = d.decode(segmentsFrame('SNAPSHOT', F, { turns, rests, entries, bits }));
      assert.equal(f.componentBits, bits);
      assert.equal(d.size, 64);
      const tolerance = f.maxErrorDeg + 1e-9;
      assert.ok(Math.abs(f.maxErrorDeg - seg.segmentsBoundRad(bits) * DEG) < 1e-12);
      let worst = 0;
      for (const [id, { plan, origin }] of Object.entries(plans)) {
        for (let tick = origin - 1; tick <= origin + plan.steps + 1; tick += 0.5) {
          const error = angleDeg(d.orientationAt(id, tick), exactTurnAt(plan, origin, tick));
          worst = Math.max(worst, error);
          assert.ok(error <= tolerance, `${bits} bits, ${id} at tick ${tick}: ${error} deg > ${tolerance}`);
        }
      }
      for (let i = 48; i < 64; i += 1) {
        const error = angleDeg(d.orientationAt(`o${i}`, F + 7), rests[i]);
        assert.ok(error <= tolerance, `${bits} bits, rest o${i}: ${error}`);
      }
      if (bits === seg.FLOAT_BITS) assert.ok(worst < 1e-5 * DEG, `floats: ${worst} deg`);
      // The frame's objects: the motions at the frame's tick.
      for (const o of f.objects) {
        assert.deepEqual(o.orientation, d.orientationAt(o.objectId, F));
        assert.equal(o.motion, d.motions.get(o.objectId));
        assert.equal(o.euler, null);
      }
    }
  });

  it('turns 180 degrees the way the negate bit says', () => {
    // start +w, target about -x by 179.9 degrees: t's largest component
    // (x) is negative, so smallest-three sends -t and the bit says negate.
    const s = { x: 0, y: 0, z: 0, w: 1 };
    const plan = planTurn(s, turnedBy(s, [-1, 0, 0], 179.9), 0.05);
    assert.equal(seg.wireSign(plan.target), -1);
    const mid = exactTurnAt(plan, 0, plan.steps / 2);
    for (const bits of [4, 10, 16]) {
      const frame = (negate) => segmentsFrame('SNAPSHOT', 10, {
        bits, entries: { 0: 'a' }, turns: { 0: { ...plan, k0: 10, negate } },
      });
      const d = new SegmentsDecoder();
      d.decode(frame(undefined)); // the encoder sets the bit, as the spec says
      assert.equal(d.motions.get('a').type, 'turn');
      for (let k = 0; k <= plan.steps; k += 1) {
        assert.ok(angleDeg(d.orientationAt('a', k), exactTurnAt(plan, 0, k)) <= d.maxErrorDeg, `${bits} bits, k ${k}`);
      }
      // Without the bit the decoded turn goes the other way round.
      const wrong = new SegmentsDecoder();
      wrong.decode(frame(false));
      assert.ok(angleDeg(wrong.orientationAt('a', plan.steps / 2), mid) > 90);
    }
    // Floats keep t's sign as sent, so no bit is needed (nor applied).
    for (const negate of [false, true]) {
      const d = new SegmentsDecoder();
      d.decode(segmentsFrame('SNAPSHOT', 10, { bits: 32, entries: { 0: 'a' }, turns: { 0: { ...plan, k0: 10, negate } } }));
      assert.ok(angleDeg(d.orientationAt('a', plan.steps / 2), mid) < 1e-5 * DEG);
    }
  });

  it('arrives exactly at the decoded target on step n, and stays', () => {
    for (const bits of [10, 32]) {
      const plan = planTurn(yaw(10), yaw(100), 0.04);
      const d = new SegmentsDecoder();
      d.decode(segmentsFrame('SNAPSHOT', 50, { bits, entries: { 3: 'a' }, turns: { 3: { ...plan, k0: 2 } } }));
      const m = d.motions.get('a');
      assert.equal(m.origin, 48);
      assert.equal(m.steps, plan.steps);
      assert.ok(Object.isFrozen(m));
      for (const tick of [48 + plan.steps, 48 + plan.steps + 1, 48 + plan.steps + 0.25, 10 ** 9]) {
        assert.equal(d.orientationAt('a', tick), m.target, `tick ${tick}`);
      }
      assert.notEqual(d.orientationAt('a', 48 + plan.steps - 1), m.target);
      assert.equal(d.orientationAt('a', 48), m.start);
      assert.equal(d.orientationAt('a', 0), m.start);
      assert.equal(d.orientationAt('nobody', 60), undefined);
    }
  });
});

describe('SegmentsDecoder: frames', () => {
  const plan = planTurn(yaw(0), yaw(60), 0.05);

  it('decodes a snapshot, then deltas, into RoomState', () => {
    const d = new SegmentsDecoder();
    const state = new RoomState();
    let f = d.decode(segmentsFrame('SNAPSHOT', 10, {
      rests: { 0: yaw(10), 2: yaw(30) }, turns: { 1: { ...plan, k0: 1 } }, entries: { 0: 'a', 1: 'b', 2: 'c' },
    }));
    assert.equal(f.kind, 'FRAME_KIND_SNAPSHOT');
    assert.equal(f.encoding, FrameEncoding.SEGMENTS);
    assert.equal(f.segments, null);
    assert.deepEqual(f.removedObjectIds, []);
    assert.deepEqual(f.objects.map((o) => o.objectId), ['a', 'b', 'c']);
    assert.deepEqual(f.objects.map((o) => o.motion.type), ['rest', 'turn', 'rest']);
    state.apply(f);
    assert.deepEqual([...state.objects.keys()].sort(), ['a', 'b', 'c']);
    assert.equal(d.tick, 10);
    // An empty DELTA (a heartbeat): nothing carried, every motion kept.
    f = d.decode(segmentsFrame('DELTA', 11));
    assert.deepEqual([f.objects, f.removedObjectIds], [[], []]);
    assert.ok(angleDeg(d.orientationAt('b', 12), exactTurnAt(plan, 9, 12)) < 0.4);
    // b arrives (a rest), a turns, c deleted and its index given to d.
    f = d.decode(segmentsFrame('DELTA', 40, {
      rests: { 1: yaw(60), 2: yaw(-5) }, turns: { 0: { ...planTurn(yaw(10), yaw(40), 3 / DEG), k0: 1 } },
      removed: [2], entries: { 2: 'd' },
    }));
    assert.deepEqual(f.removedObjectIds, ['c']);
    assert.deepEqual(f.objects.map((o) => o.objectId), ['a', 'b', 'd']);
    state.apply(f);
    assert.deepEqual([...state.objects.keys()].sort(), ['a', 'b', 'd']);
    assert.deepEqual(Object.fromEntries(d.table), { 0: 'a', 1: 'b', 2: 'd' });
    assert.deepEqual([...d.orientationsAt(41).keys()].sort(), ['a', 'b', 'd']);
    assert.ok(angleDeg(d.orientationAt('a', 41), yaw(10 + 3 * 2)) < 0.4);
    // A keyframe repeats a motion with its origin: the same motion.
    const before = JSON.stringify(d.motions.get('b'));
    d.decode(segmentsFrame('DELTA', 45, { rests: { 1: yaw(60) } }));
    assert.equal(JSON.stringify(d.motions.get('b')), before);
  });

  it('applies an object deleted and created again under both lists, and removals of unknown indexes', () => {
    const d = new SegmentsDecoder();
    d.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1), 1: yaw(2) }, entries: { 0: 'a', 1: 'b' } }));
    let f = d.decode(segmentsFrame('DELTA', 2, { rests: { 0: yaw(50) }, removed: [0], entries: { 0: 'a' } }));
    assert.deepEqual([f.removedObjectIds, f.objects.map((o) => o.objectId)], [['a'], ['a']]);
    assert.ok(angleDeg(d.orientationAt('a', 2), yaw(50)) < 0.4);
    // The same id, deleted and created again at another index.
    f = d.decode(segmentsFrame('DELTA', 3, { turns: { 5: { ...plan, k0: 1 } }, removed: [1], entries: { 5: 'b' } }));
    assert.deepEqual(Object.fromEntries(d.table), { 0: 'a', 5: 'b' });
    assert.equal(d.motions.get('b').type, 'turn');
    f = d.decode(segmentsFrame('DELTA', 4, { removed: [7, 9, 100] }));
    assert.deepEqual(f.removedObjectIds, []);
    const start = Date.now();
    f = d.decode(segmentsFrame('DELTA', 5, { raw: { removed: pairs([1, MAX_INDEX - 1]) } }));
    assert.ok(Date.now() - start < 1000);
    assert.deepEqual(f.removedObjectIds, ['b']);
    assert.deepEqual([...d.motions.keys()], ['a']);
  });

  it('replaces everything at a snapshot; copies are independent; reset forgets', () => {
    const d = new SegmentsDecoder();
    d.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1), 1: yaw(2) }, entries: { 0: 'a', 1: 'b' } }));
    const copy = d.copy();
    assert.deepEqual(held(copy), held(d));
    d.decode(segmentsFrame('SNAPSHOT', 2, { turns: { 0: { ...plan, k0: 0 } }, entries: { 0: 'z' } }));
    assert.deepEqual(Object.fromEntries(d.table), { 0: 'z' });
    assert.deepEqual([...d.motions.keys()], ['z']);
    assert.deepEqual(Object.fromEntries(copy.table), { 0: 'a', 1: 'b' });
    assert.deepEqual([...copy.motions.keys()], ['a', 'b']);
    assert.equal(copy.tick, 1);
    throwsSegments(() => d.decode(segmentsFrame('DELTA', 3, { rests: { 1: yaw(4) } })),
      /^rested: index 1 has no index table entry/);
    d.reset();
    assert.deepEqual(held(d), held(new SegmentsDecoder()));
  });

  it('passes PROTO frames through and refuses the other encoders\' frames', () => {
    const d = new SegmentsDecoder();
    d.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1) }, entries: { 0: 'a' } }));
    const proto = {
      roomId: 'arena', tick: 2, kind: 'FRAME_KIND_DELTA', compact: null, segments: null,
      objects: [{ objectId: 'a', orientation: { x: 0, y: 0, z: 0, w: 1 }, euler: null }], removedObjectIds: [],
    };
    assert.equal(d.decode(proto), proto);
    assert.equal(d.size, 1);
    d.decode({ ...proto, kind: 'FRAME_KIND_SNAPSHOT' });
    assert.equal(d.size, 0);
    throwsSegments(() => d.decode(compactFrame('DELTA', 3)), /CompactDecoder/);
    assert.throws(() => new CompactDecoder().decode(segmentsFrame('DELTA', 3)),
      (err) => err instanceof CompactFrameError && /SegmentsDecoder/.test(err.message));
  });

  it('refuses malformed frames, naming the field, leaving the state as it was', () => {
    const good = { ...plan, k0: 1 };
    const two = seg.segmentOrientations([yaw(1), yaw(2)], 10);
    const rec = (r) => Buffer.from(seg.turnRecord(r));
    // k0 300 (two bytes), the steps, and three of the fraction's four bytes.
    const cut = Buffer.from([...varint(300), ...varint(2 * good.steps), 0, 0, 0]);
    const cases = [
      [/^removed: truncated varint/, { raw: { removed: Buffer.from([0x80]) } }],
      [/^rested: run 0 has a gap but no extra/, { raw: { rested: Buffer.from([0x05]) } }],
      [/^turning: truncated varint/, { raw: { turning: Buffer.from([0x00, 0x81]) } }],
      [/^turning: .*not strictly increasing/, { raw: { turning: pairs([0, 0], [MAX_INDEX, 0]) } }],
      [/^rested: .*longer than 10 bytes/, { raw: { rested: Buffer.alloc(11, 0xff) } }],
      [/^restOrientations: .*too short/, { rests: { 0: yaw(1), 1: yaw(2) }, raw: { restOrientations: two.subarray(0, 7) } }],
      [/^restOrientations: .*more than/, { rests: { 0: yaw(1) }, raw: { restOrientations: two } }],
      [/^restOrientations: .*too short/, { raw: { rested: pairs([0, MAX_INDEX]), restOrientations: two } }],
      [/^turnOrientations: .*too short/, { turns: { 0: good }, raw: { turnOrientations: two.subarray(0, 5) } }],
      [/^turnOrientations: .*more than/, { turns: { 0: good }, raw: { turnOrientations: Buffer.concat([two, Buffer.alloc(1)]) } }],
      [/^turnOrientations: .*too short for 4 orientations of 32-bit/, { bits: 32, turns: { 0: good, 1: good }, raw: { turnOrientations: seg.floats([yaw(1), yaw(2), yaw(3)]) } }],
      [/^turns: 0 bytes, too short for 1 turn records/, { turns: { 0: good }, raw: { turns: Buffer.alloc(0) } }],
      [/^turns: record 0's k0: .*longer than 10 bytes/, { turns: { 0: good }, raw: { turns: Buffer.alloc(12, 0xff) } }],
      [/^turns: record 0's steps: truncated varint/, { turns: { 0: good }, raw: { turns: Buffer.from([1, 0x80, 0x80, 0x80, 0x80, 0x80]) } }],
      [/^turns: record 0's fraction is truncated/, { turns: { 0: good }, raw: { turns: cut } }],
      [/^turns: record 1's fraction is truncated/, { turns: { 0: good, 1: good }, raw: { turns: Buffer.concat([rec(good), cut]) } }],
      [/^turns: record 0's steps is 0, not within 1\.\.2147483647/, { turns: { 0: { ...good, steps: 0 } } }],
      [/^turns: record 0's steps is 0/, { turns: { 0: { ...good, steps: 0, negate: true } } }],
      [/^turns: record 0's steps is 2147483648/, { turns: { 0: { ...good, steps: 2 ** 31 } } }],
      [/^turns: record 0's fraction is 0, not finite and positive/, { turns: { 0: { ...good, fraction: 0 } } }],
      [/^turns: record 0's step 1000000000000 is past tick/, { turns: { 0: { ...good, k0: 1e12 } } }],
      [/^turns: record 0's fraction is -0\.5/, { turns: { 0: { ...good, fraction: -0.5 } } }],
      [/^turns: record 0's fraction is NaN/, { turns: { 0: { ...good, fraction: NaN } } }],
      [/^turns: record 0's fraction is Infinity/, { turns: { 0: { ...good, fraction: Infinity } } }],
      [/^turns: record 0's k0 \(\d+\) is past 2\^53/, { turns: { 0: { ...good, k0: 2n ** 60n } } }],
      [/^turns: 2 bytes left after 1 turn records/, { turns: { 0: good }, raw: { turns: Buffer.concat([rec(good), Buffer.from([0, 0])]) } }],
      [/^rested: index 5 has no index table entry/, { rests: { 5: yaw(1) } }],
      [/^turning: index 6 has no index table entry/, { turns: { 6: good } }],
      [/^turning: index 1 has no index table entry/, { turns: { 1: good }, removed: [1] }],
      [/^turning: index 0 is also in rested/, { rests: { 0: yaw(1) }, raw: { turning: pairs([0, 0]), turns: rec(good), turnOrientations: two } }],
      [/^componentBits is 3, not within 4\.\.16 or 32/, { bits: 3 }],
      [/^componentBits is 17/, { bits: 17 }],
      [/^componentBits is 31/, { bits: 31 }],
      [/^componentBits is 0/, { bits: 0 }],
      [/^maxErrorDeg is NaN/, { maxErrorDeg: NaN }],
      [/^maxErrorDeg is 0/, { maxErrorDeg: 0 }],
      [/^indexEntries: index 3 is given twice/, { raw: { indexEntries: [{ index: 3, objectId: 'p' }, { index: 3, objectId: 'q' }] } }],
      [/^indexEntries: index 7 has an empty objectId/, { entries: { 7: '' }, rests: { 7: yaw(1) } }],
      [/^indexEntries: index 7 \(object "n"\) comes without a motion/, { entries: { 7: 'n' } }],
      [/^indexEntries: index 1 \(object "n"\) comes without a motion/, { entries: { 1: 'n' }, removed: [1] }],
      [/^indexEntries: index 1 is given to "n" while "b" holds it/, { entries: { 1: 'n' }, rests: { 1: yaw(3) } }, 'delta'],
      [/^indexEntries: object "b" is given index 4 while it holds index 1/, { entries: { 4: 'b' }, rests: { 4: yaw(3) } }, 'delta'],
      [/^object "n" \(index 5\) has two motions/, { entries: { 4: 'n', 5: 'n' }, rests: { 4: yaw(3), 5: yaw(4) } }],
    ];
    for (const [pattern, options, deltaOnly] of cases) {
      const d = new SegmentsDecoder();
      d.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1) }, turns: { 1: good }, entries: { 0: 'a', 1: 'b' } }));
      const before = held(d);
      const motions = d.motions;
      throwsSegments(() => d.decode(segmentsFrame('DELTA', 2, options)), pattern);
      assert.deepEqual(held(d), before, String(pattern));
      assert.equal(d.motions, motions, String(pattern));
      // A SNAPSHOT that fails leaves it too.
      if (!options.removed && !deltaOnly) {
        throwsSegments(() => d.decode(segmentsFrame('SNAPSHOT', 2, options)), /./);
        assert.deepEqual(held(d), before, `${pattern} (SNAPSHOT)`);
      }
    }
    const d = new SegmentsDecoder();
    throwsSegments(() => d.decode({ ...segmentsFrame('DELTA', 2), removedObjectIds: ['a'] }), /must not also carry/);
    throwsSegments(() => d.decode({ ...segmentsFrame('DELTA', 2), tick: 2 ** 60 }), /^tick is/);
    throwsSegments(() => d.decode(segmentsFrame('DELTA', 2, { raw: { turns: 'AAE=' } })), /^turns is not bytes/);
    assert.deepEqual(held(d), held(new SegmentsDecoder()));
  });

  it('decodes the wire shape proto-loader gives, ticks as numbers or strings', () => {
    const frame = segmentsFrame('SNAPSHOT', 1234, {
      bits: 12, rests: { 2: yaw(40) }, turns: { 3: { ...plan, k0: 3 } }, entries: { 2: 'p', 3: 'q' },
    });
    const direct = new SegmentsDecoder();
    direct.decode(frame);
    for (const longs of ['number', 'string']) {
      const method = loadServices({ longs }).RotsyncService.service.Subscribe;
      const received = method.responseDeserialize(method.responseSerialize({ frame })).frame;
      assert.equal(received.tick, longs === 'string' ? '1234' : 1234);
      assert.ok(Buffer.isBuffer(received.segments.turns));
      assert.ok(Buffer.isBuffer(received.segments.turnOrientations));
      assert.equal(received.compact, null);
      const d = new SegmentsDecoder();
      const f = d.decode(received);
      assert.equal(f.tick, received.tick);
      assert.deepEqual(f.objects.map((o) => o.objectId), ['p', 'q']);
      assert.deepEqual(held(d), held(direct));
      assert.equal(d.motions.get('q').origin, 1231);
    }
    // A PROTO frame from the wire has segments null: passed through.
    const method = loadServices().RotsyncService.service.Subscribe;
    const proto = method.responseDeserialize(method.responseSerialize({ frame: { roomId: 'r', kind: 'FRAME_KIND_DELTA' } })).frame;
    assert.equal(proto.segments, null);
    assert.equal(new SegmentsDecoder().decode(proto), proto);
    assert.equal(new CompactDecoder().decode(proto), proto);
  });
});

// A Subscribe call's events, played by hand.
class FakeCall extends EventEmitter {
  constructor() {
    super();
    this.cancelled = false;
    this.paused = false;
    this.written = [];
  }

  cancel() { this.cancelled = true; }

  pause() { this.paused = true; }

  resume() { this.paused = false; }

  isPaused() { return this.paused; }

  write(message, done) {
    this.written.push(message);
    done();
  }

  end() {}
}

describe('SEGMENTS streams and options', () => {
  const resume = { encoding: 'segments', resumeFromTick: 1, resumeTickTime: { seconds: 1700000000, nanos: 1 } };

  it('builds the SubscribeRequest', () => {
    for (const value of ['segments', 'SEGMENTS', 'frame_encoding_segments', FrameEncoding.SEGMENTS, 3]) {
      assert.equal(subscribeRequest('r', { encoding: value }).encoding, 'FRAME_ENCODING_SEGMENTS');
    }
    const r = subscribeRequest('r', { encoding: 'segments', maxErrorDeg: 0.001 });
    const method = loadServices().RotsyncService.service.Subscribe;
    const back = method.requestDeserialize(method.requestSerialize(r));
    assert.equal(back.encoding, 'FRAME_ENCODING_SEGMENTS');
    assert.equal(back.maxErrorDeg, 0.001);
    assert.throws(() => subscribeRequest('r', { encoding: 4 }), /'segments'/);
  });

  it('checks the decoder option before the call', () => {
    const request = subscribeRequest('r', resume);
    assert.throws(() => resumeDecoder(request, undefined), (err) => err instanceof TypeError && /a SEGMENTS resume .*decoder/.test(err.message));
    assert.throws(() => resumeDecoder(request, new CompactDecoder()), (err) => err instanceof TypeError && /must be a SegmentsDecoder/.test(err.message));
    assert.throws(() => resumeDecoder(subscribeRequest('r', { ...resume, encoding: 'compact' }), new SegmentsDecoder()),
      (err) => err instanceof TypeError && /must be a CompactDecoder/.test(err.message));
    assert.throws(() => resumeDecoder(subscribeRequest('r', { encoding: 'proto' }), new SegmentsDecoder()), /decoder option is for COMPACT and SEGMENTS/);
    const d = new SegmentsDecoder();
    d.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1) }, entries: { 0: 'a' } }));
    const copy = resumeDecoder(request, d);
    assert.ok(copy instanceof SegmentsDecoder);
    assert.notEqual(copy, d);
    assert.deepEqual(held(copy), held(d));
    assert.equal(resumeDecoder(subscribeRequest('r', { encoding: 'segments' })), undefined);
  });

  it('the client gives a SEGMENTS stream a SegmentsDecoder, and refuses a resume without one', async () => {
    // Nothing listens there: a call that went out would fail UNAVAILABLE.
    const client = new RotsyncClient('127.0.0.1:1');
    try {
      const stream = client.subscribe('r', { encoding: 'segments' });
      assert.ok(stream.decoder instanceof SegmentsDecoder);
      stream.cancel();
      const compact = client.subscribe('r', { encoding: 'compact' });
      assert.ok(compact.decoder instanceof CompactDecoder);
      compact.cancel();
      const synced = client.sync('r', { encoding: 'segments' });
      assert.ok(synced.decoder instanceof SegmentsDecoder);
      synced.cancel();
      for (const call of ['subscribe', 'sync']) {
        assert.throws(() => client[call]('r', resume), (err) => err instanceof TypeError && /decoder/.test(err.message));
        assert.throws(() => client[call]('r', { ...resume, decoder: new CompactDecoder() }), /SegmentsDecoder/);
      }
    } finally {
      await client.close();
    }
  });

  it('SyncStream.subscribe takes the decoder option (a copy)', async () => {
    const given = new SegmentsDecoder();
    given.decode(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1) }, entries: { 0: 'a' } }));
    const call = new FakeCall();
    const stream = new SyncStream(call);
    await stream.subscribe('arena', { ...resume, decoder: given });
    assert.ok(stream.decoder instanceof SegmentsDecoder);
    assert.notEqual(stream.decoder, given);
    assert.deepEqual(held(stream.decoder), held(given));
    assert.equal(call.written[0].subscribe.decoder, undefined);
    assert.equal(call.written[0].subscribe.encoding, 'FRAME_ENCODING_SEGMENTS');
    stream.cancel();
  });

  it('FrameStream decodes SEGMENTS frames as they are read, and fails on a malformed one', async () => {
    const call = new FakeCall();
    const stream = new FrameStream(call, { decoder: new SegmentsDecoder() });
    call.emit('data', { frame: segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(1) }, entries: { 0: 'a' } }) });
    call.emit('data', { frame: segmentsFrame('DELTA', 2, { rests: { 7: yaw(2) } }) });
    assert.equal(stream.decoder.size, 0); // queued, not yet read
    const f = (await stream.next()).value;
    assert.deepEqual(f.objects.map((o) => o.objectId), ['a']);
    assert.equal(stream.decoder.size, 1);
    assert.equal(stream.lastFrame, f);
    await assert.rejects(stream.next(), (err) => err instanceof SegmentsFrameError && /rested: index 7/.test(err.message));
    assert.equal(call.cancelled, true);
    assert.deepEqual(await stream.next(), { value: undefined, done: true });
    assert.equal(stream.lastFrame.tick, 1);
  });
});

describe('InterpolatedRoom with SEGMENTS frames', () => {
  const TICK = Number(seg.TICK_NS);
  const LATENCY = 3000000n; // 3 ms
  const OFFSET = -5000000000n; // the local clock 5 s behind the server's
  const local = (tick) => seg.T0 + BigInt(Math.round(tick * TICK)) + OFFSET; // a local time at a server tick
  const received = (tick) => seg.T0 + BigInt(tick) * seg.TICK_NS + OFFSET + LATENCY;

  /** Frames of one stream: decoded by a SegmentsDecoder, fed to view as they arrive. */
  function feeder(view) {
    const decoder = new SegmentsDecoder();
    return (frame, at = received(frame.tick)) => {
      const f = decoder.decode(frame);
      view.addFrame(f, at);
      return { f, decoder };
    };
  }

  it('evaluates each motion exactly at the render tick, two ticks behind', () => {
    const view = new InterpolatedRoom();
    const feed = feeder(view);
    const turn = planTurn(yaw(0), yaw(120), 0.02); // 105 ticks
    let { decoder } = feed(segmentsFrame('SNAPSHOT', 100, {
      bits: 32, turns: { 0: { ...turn, k0: 1 } }, rests: { 1: yaw(-30) }, entries: { 0: 'spin', 1: 'still' },
    }));
    // Before a second frame the tick period is unknown: held at the newest tick.
    let s = view.sample(received(100));
    assert.equal(view.segments, true);
    assert.equal(view.tickPeriodNs, null);
    assert.equal(view.delayNs, 0);
    assert.equal(s.renderTick, null);
    assert.equal(s.status, HELD);
    assert.equal(s.statuses.get('spin'), HELD);
    assert.deepEqual(s.orientations.get('spin'), decoder.orientationAt('spin', 100));
    let checked = 0;
    const phases = [];
    for (let tick = 101; tick <= 220; tick += 1) {
      ({ decoder } = feed(segmentsFrame('DELTA', tick, { bits: 32 }))); // heartbeats
      // Renders at 144 Hz until the next frame arrives.
      for (let r = 0; r < 3; r += 1) {
        const at = local(tick + r / 2.4) + LATENCY; // a local time
        s = view.sample(at);
        assert.equal(view.clockOffsetNs, OFFSET + LATENCY);
        assert.equal(view.tickPeriodNs, TICK);
        assert.equal(view.delayNs, 2 * TICK);
        const want = tick + r / 2.4 - 2;
        assert.ok(Math.abs(s.renderTick - want) < 1e-6, `${s.renderTick} vs ${want}`);
        if (phases[phases.length - 1] !== s.status) phases.push(s.status);
        const q = s.orientations.get('spin');
        // Before the frame it first came in: as it was there.
        const shown = Math.max(100, s.renderTick);
        assert.deepEqual(q, motionAt(decoder.motions.get('spin'), shown));
        assert.ok(angleDeg(q, exactTurnAt(turn, 99, shown)) < 1e-5 * DEG);
        assert.ok(angleDeg(s.orientations.get('still'), yaw(-30)) < 1e-5);
        if (s.renderTick >= 100) {
          assert.equal(s.statuses.get('spin'), INTERPOLATED);
          checked += 1;
        } else {
          assert.equal(s.statuses.get('spin'), HELD); // before its first frame
        }
      }
    }
    assert.deepEqual(phases, [HELD, INTERPOLATED]);
    assert.ok(checked > 300);
    // Past the newest frame: the motions continue, EXTRAPOLATED.
    s = view.sample(local(230));
    assert.equal(s.status, EXTRAPOLATED);
    assert.equal(s.statuses.get('spin'), EXTRAPOLATED);
    assert.deepEqual(s.orientations.get('spin'), decoder.motions.get('spin').target);
  });

  it('keeps the motion before a change that arrives late, and takes the tick period given', () => {
    const view = new InterpolatedRoom({ tickPeriodNs: TICK });
    const feed = feeder(view);
    const first = planTurn(yaw(0), yaw(90), 0.01);
    feed(segmentsFrame('SNAPSHOT', 99, { bits: 32, turns: { 0: { ...first, k0: 0 } }, entries: { 0: 'a' } }));
    assert.equal(view.delayNs, 2 * TICK);
    // At tick 120 the object is retargeted (origin 119, from where it was);
    // the frame carrying it is that of tick 123 (frameIntervalTicks 3).
    const at119 = exactTurnAt(first, 99, 119);
    const second = planTurn(at119, yaw(-40), 0.03);
    feed(segmentsFrame('DELTA', 123, { bits: 32, turns: { 0: { ...second, k0: 4 } } }));
    for (const tick of [110, 118.5, 119]) {
      const s = view.sampleAtServer(seg.T0 + BigInt(Math.round(tick * TICK)));
      assert.ok(angleDeg(s.orientations.get('a'), exactTurnAt(first, 99, tick)) < 1e-5, `tick ${tick}`);
      assert.equal(s.statuses.get('a'), INTERPOLATED);
    }
    for (const tick of [119.5, 121, 123]) {
      const s = view.sampleAtServer(seg.T0 + BigInt(Math.round(tick * TICK)));
      assert.ok(angleDeg(s.orientations.get('a'), exactTurnAt(second, 119, tick)) < 1e-5, `tick ${tick}`);
    }
    const s = view.sampleAtServer(seg.T0 + BigInt(130 * TICK));
    assert.equal(s.statuses.get('a'), EXTRAPOLATED);
    assert.ok(Math.abs(s.renderTick - 130) < 1e-9);
  });

  it('removes, creates, replaces at a snapshot, and stays sign-continuous', () => {
    const view = new InterpolatedRoom({ tickPeriodNs: TICK, delayNs: 0 });
    const feed = feeder(view);
    feed(segmentsFrame('SNAPSHOT', 10, { rests: { 0: yaw(10), 1: yaw(20) }, entries: { 0: 'a', 1: 'b' } }));
    // a comes to rest where smallest-three's sign (largest component x
    // positive) is against its last orientation's (w positive): the view
    // negates it.
    const flipped = { x: 0.8, y: 0, z: 0, w: -0.6 };
    const { f } = feed(segmentsFrame('DELTA', 11, { rests: { 0: flipped, 2: yaw(5) }, removed: [1], entries: { 2: 'c' } }));
    const sent = f.objects[0].orientation;
    assert.ok(sent.x > 0 && sent.w < 0);
    let s = view.sampleAtServer(seg.T0 + 11n * seg.TICK_NS);
    assert.equal(view.has('b'), false);
    assert.equal(view.size, 2);
    const q = s.orientations.get('a');
    const prev = view.sampleAtServer(seg.T0 + 10n * seg.TICK_NS).orientations.get('a');
    assert.ok(q.x * prev.x + q.y * prev.y + q.z * prev.z + q.w * prev.w > 0, 'sign-continuous');
    assert.ok(angleDeg(q, flipped) < 0.4);
    assert.equal(s.statuses.get('c'), INTERPOLATED);
    assert.equal(view.sampleAtServer(seg.T0 + 10n * seg.TICK_NS).statuses.get('c'), HELD);
    feed(segmentsFrame('SNAPSHOT', 50, { rests: { 0: yaw(1) }, entries: { 0: 'z' } }));
    s = view.sampleAtServer(seg.T0 + 50n * seg.TICK_NS);
    assert.deepEqual([...s.orientations.keys()], ['z']);
  });

  it('keeps a bounded history of motions', () => {
    const view = new InterpolatedRoom({ tickPeriodNs: TICK, history: 4 });
    const feed = feeder(view);
    feed(segmentsFrame('SNAPSHOT', 1, { rests: { 0: yaw(0) }, entries: { 0: 'a' } }));
    for (let tick = 2; tick < 200; tick += 1) feed(segmentsFrame('DELTA', tick, { rests: { 0: yaw(tick) } }));
    const track = view._motionTracks.get('a');
    assert.ok(track.froms.length <= 5, `${track.froms.length} motions kept`);
    const s = view.sampleAtServer(seg.T0 + 197n * seg.TICK_NS);
    assert.ok(angleDeg(s.orientations.get('a'), yaw(197)) < 0.4);
  });
});
