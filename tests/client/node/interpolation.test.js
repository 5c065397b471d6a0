'use strict';
// InterpolatedRoom and slerp, no server: slerp against the closed form of
// a rotation about a fixed axis (the angle interpolates linearly), a
// constant-speed turn sampled at 144 Hz from 20 Hz frames exact to 1e-9
// rad, held before and after the stream, sign flips taken the short way,
// objects absent from a DELTA held, removals, creations, snapshots, idle
// gaps, extrapolation, the clock offset from jittered arrivals, bounded
// history.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const {
  InterpolatedRoom, InterpolationStatus, slerp, localClockNs, FrameKind,
} = require('../../../client/node');

const { INTERPOLATED, HELD, EXTRAPOLATED } = InterpolationStatus;
const MS = 1000000;
const T0 = 1700000000000000000n; // a server time (ns since the epoch)
const STEP = 50 * MS; // 20 frames a second
const TOL = 1e-9;
const AXIS = (() => {
  const n = Math.sqrt(14);
  return [1 / n, 2 / n, -3 / n];
})();

/** The rotation by angle (radians) about a unit axis. */
function turned(angle, axis = AXIS) {
  const s = Math.sin(angle / 2);
  return { x: axis[0] * s, y: axis[1] * s, z: axis[2] * s, w: Math.cos(angle / 2) };
}

function negated(q) {
  return { x: -q.x, y: -q.y, z: -q.z, w: -q.w };
}

/** The 3D angle between two orientations (q and -q alike), by atan2. */
function angleBetween(a, b) {
  const x = a.w * b.x - a.x * b.w - a.y * b.z + a.z * b.y;
  const y = a.w * b.y + a.x * b.z - a.y * b.w - a.z * b.x;
  const z = a.w * b.z - a.x * b.y + a.y * b.x - a.z * b.w;
  const w = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
  return 2 * Math.atan2(Math.hypot(x, y, z), Math.abs(w));
}

function assertNear(q, expected, message) {
  const angle = angleBetween(q, expected);
  assert.ok(angle < TOL, `${message || 'orientation'}: ${JSON.stringify(q)} vs `
    + `${JSON.stringify(expected)}, ${angle} rad apart`);
}

/** Components equal up to sign (q and -q), within TOL. */
function assertSameQuat(q, e, message) {
  const minus = Math.hypot(q.x - e.x, q.y - e.y, q.z - e.z, q.w - e.w);
  const plus = Math.hypot(q.x + e.x, q.y + e.y, q.z + e.z, q.w + e.w);
  assert.ok(Math.min(minus, plus) < TOL, `${message || 'quaternion'}: ${JSON.stringify(q)} vs `
    + `${JSON.stringify(e)}`);
}

function frame(kind, ns, objects = {}, removedObjectIds = [], tick = 0) {
  return {
    roomId: 'arena',
    tick,
    serverTime: { seconds: Number(ns / 1000000000n), nanos: Number(ns % 1000000000n) },
    kind,
    objects: Object.entries(objects).map(([objectId, q]) => ({ objectId, orientation: q, euler: null })),
    removedObjectIds,
  };
}

const at = (k) => T0 + BigInt(k * STEP); // the server time of frame k
const { SNAPSHOT, DELTA, COALESCED } = FrameKind;

/** A seeded PRNG (mulberry32): [0, 1). */
function random(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6D2B79F5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function randomAxis(rand) {
  for (;;) {
    const v = [rand() * 2 - 1, rand() * 2 - 1, rand() * 2 - 1];
    const n = Math.hypot(...v);
    if (n > 0.1 && n <= 1) return v.map((c) => c / n);
  }
}

describe('slerp', () => {
  it('follows the closed form of a rotation about a fixed axis', () => {
    const rand = random(20240611);
    for (let i = 0; i < 500; i += 1) {
      const axis = randomAxis(rand);
      const a = (rand() * 2 - 1) * 2 * Math.PI;
      // Up to just under pi apart: the short way is b - a itself.
      const d = (rand() * 2 - 1) * (Math.PI - 1e-6);
      const u = rand();
      const expected = turned(a + u * d, axis);
      assertSameQuat(slerp(turned(a, axis), turned(a + d, axis), u), expected, `pair ${i}`);
      // The other sign of the same end: the same rotation, the same path.
      assertSameQuat(slerp(turned(a, axis), negated(turned(a + d, axis)), u), expected, `pair ${i}, -b`);
      // More than pi apart: the short way goes the other way round.
      const far = d + (d > 0 ? -2 * Math.PI : 2 * Math.PI);
      assertSameQuat(slerp(turned(a, axis), turned(a + far, axis), u), expected, `pair ${i}, far`);
    }
  });

  it('is exact at the ends, for nearly equal inputs, and extrapolates', () => {
    const rand = random(7);
    for (let i = 0; i < 100; i += 1) {
      const axis = randomAxis(rand);
      const a = rand() * 6;
      const d = (rand() * 2 - 1) * 1e-8; // the nlerp branch
      const u = rand();
      assertSameQuat(slerp(turned(a, axis), turned(a + 1, axis), 0), turned(a, axis));
      assertSameQuat(slerp(turned(a, axis), turned(a + 1, axis), 1), turned(a + 1, axis));
      assertSameQuat(slerp(turned(a, axis), turned(a + d, axis), u), turned(a + u * d, axis));
      assertSameQuat(slerp(turned(a, axis), turned(a + 0.1, axis), 2.5), turned(a + 0.25, axis));
      const q = slerp(turned(a, axis), turned(a + 0.7, axis), u);
      assert.ok(Math.abs(Math.hypot(q.x, q.y, q.z, q.w) - 1) < 1e-15);
    }
    const q = turned(0.7);
    assertSameQuat(slerp(q, q, 0.3), q);
    assertSameQuat(slerp(q, negated(q), 0.5), q);
  });
});

describe('InterpolatedRoom: a constant-speed turn', () => {
  const OMEGA = 2; // rad/s: 0.1 rad per frame, past pi in 1.6 s (sign flips)
  const FRAMES = 40; // 2 s
  const OFFSET = -2500000000n + BigInt(12 * MS); // the local clock 2.5 s behind, 12 ms latency
  const angleAt = (ns) => (OMEGA * Number(ns - T0)) / 1e9;

  it('is exact at 144 Hz between the frames, held before and after them', () => {
    const view = new InterpolatedRoom();
    const pending = [];
    for (let k = 0; k < FRAMES; k += 1) {
      pending.push(frame(k === 0 ? SNAPSHOT : DELTA, at(k), { o: turned(angleAt(at(k))) }, [], 3 * k));
    }
    const last = at(FRAMES - 1);
    const start = T0 + OFFSET - BigInt(100 * MS);
    const n = Math.round((Number(last + OFFSET - start) + 400 * MS) * 144 / 1e9);
    const phases = [];
    let interpolated = 0;
    for (let i = 0; i < n; i += 1) {
      const render = start + BigInt(Math.round((i * 1e9) / 144));
      while (pending.length > 0 && at(pending[0].tick / 3) + OFFSET <= render) {
        const f = pending.shift();
        view.addFrame(f, at(f.tick / 3) + OFFSET);
      }
      const s = view.sample(render);
      if (phases[phases.length - 1] !== s.status) phases.push(s.status);
      if (view.newestServerNs === null) {
        assert.equal(s.status, HELD);
        assert.equal(s.orientations.size, 0);
        continue;
      }
      assert.equal(view.clockOffsetNs, OFFSET);
      const server = render - OFFSET - BigInt(view.delayNs);
      assert.equal(s.renderServerNs, server);
      assert.equal(s.statuses.get('o'), s.status);
      const q = s.orientations.get('o');
      if (s.status === INTERPOLATED) {
        assert.equal(view.delayNs, 2 * STEP);
        assertNear(q, turned(angleAt(server)), `render ${i}`);
        interpolated += 1;
      } else if (server < T0) { // before the first frame: the first orientation
        assertNear(q, turned(0));
      } else { // past the newest frame: its orientation, not beyond
        const newest = view.newestServerNs;
        assert.ok(server > newest);
        assertNear(q, turned(angleAt(newest)));
        if (interpolated > 0) assert.equal(newest, last); // only once the stream stopped
      }
    }
    assert.deepEqual(phases, [HELD, INTERPOLATED, HELD]);
    // Every render time of the 1.95 s between the first and last frames.
    assert.ok(interpolated >= Math.floor((Number(last - T0) * 144) / 1e9), `${interpolated}`);
  });

  it('takes a fixed delay', () => {
    const view = new InterpolatedRoom({ delayNs: 30 * MS });
    for (let k = 0; k < 4; k += 1) {
      view.addFrame(frame(DELTA, at(k), { o: turned(0.1 * k) }), at(k) + 5000000n);
    }
    assert.equal(view.delayNs, 30 * MS);
    assert.equal(view.frameIntervalNs, STEP);
    const s = view.sample(at(3) + 5000000n);
    assert.equal(s.renderServerNs, at(3) - 30000000n);
    assertNear(s.orientations.get('o'), turned(0.3 - 0.06));
  });
});

describe('InterpolatedRoom: signs', () => {
  it('interpolates q and -q in consecutive frames the short way', () => {
    const view = new InterpolatedRoom();
    [turned(0.2), negated(turned(0.4)), turned(0.6), negated(turned(0.8))]
      .forEach((q, k) => view.addFrame(frame(DELTA, at(k), { o: q }), 0n));
    let previous = null;
    for (let j = 0; j <= 30; j += 1) {
      const s = view.sampleAtServer(T0 + BigInt((j * STEP) / 10));
      const q = s.orientations.get('o');
      assert.equal(s.statuses.get('o'), INTERPOLATED);
      assertNear(q, turned(0.2 + (0.2 * j) / 10), `at ${j}`);
      if (previous) { // the output's sign is continuous
        assert.ok(previous.x * q.x + previous.y * q.y + previous.z * q.z + previous.w * q.w > 0.99);
      }
      previous = q;
    }
  });

  it('turns past a full turn', () => {
    const view = new InterpolatedRoom();
    [6.0, 6.2, 6.4, 6.6].forEach((a, k) => view.addFrame(frame(DELTA, at(k), { o: turned(a) }), 0n));
    assertNear(view.sampleAtServer(at(2) + BigInt(STEP / 2)).orientations.get('o'), turned(6.5));
  });
});

describe('InterpolatedRoom: frames', () => {
  it('holds an object absent from a DELTA', () => {
    const view = new InterpolatedRoom();
    view.addFrame(frame(SNAPSHOT, at(0), { a: turned(0), b: turned(0) }), 0n);
    view.addFrame(frame(DELTA, at(1), { a: turned(0.1) }), 0n);
    view.addFrame(frame(DELTA, at(2), { b: turned(0.5) }), 0n);
    view.addFrame(frame(DELTA, at(3)), 0n); // a heartbeat
    const mid = (k) => view.sampleAtServer(at(k) + BigInt(STEP / 2));
    let s = mid(0);
    assertNear(s.orientations.get('a'), turned(0.05));
    assertNear(s.orientations.get('b'), turned(0));
    s = mid(1);
    assertNear(s.orientations.get('a'), turned(0.1));
    // b did not change until frame 1: from there to frame 2, not from frame 0.
    assertNear(s.orientations.get('b'), turned(0.25));
    s = mid(2);
    assert.equal(s.status, INTERPOLATED);
    assert.deepEqual([...s.statuses], [['a', INTERPOLATED], ['b', INTERPOLATED]]);
    assertNear(s.orientations.get('a'), turned(0.1));
    assertNear(s.orientations.get('b'), turned(0.5));
    s = mid(3);
    assert.deepEqual([s.status, s.statuses.get('a'), s.statuses.get('b')], [HELD, HELD, HELD]);
    assertNear(s.orientations.get('b'), turned(0.5));
  });

  it('removes, creates and replaces at a snapshot', () => {
    const view = new InterpolatedRoom();
    view.addFrame(frame(SNAPSHOT, at(0), { a: turned(0), b: turned(0) }), 0n);
    view.addFrame(frame(DELTA, at(1), { a: turned(0.1), b: turned(0.1) }), 0n);
    view.addFrame(frame(DELTA, at(2), {}, ['a']), 0n);
    assert.equal(view.has('a'), false);
    assert.deepEqual([...view.sampleAtServer(at(0)).orientations.keys()], ['b']);
    view.addFrame(frame(DELTA, at(3), { c: turned(1) }), 0n);
    let s = view.sampleAtServer(at(2));
    assert.deepEqual(Object.fromEntries(s.statuses), { b: INTERPOLATED, c: HELD }); // c not created yet
    assertNear(s.orientations.get('c'), turned(1));
    // In both lists: deleted and created again, its history restarts.
    view.addFrame(frame(DELTA, at(4), { b: turned(2) }, ['b']), 0n);
    s = view.sampleAtServer(at(3) + BigInt(STEP / 2));
    assert.equal(s.statuses.get('b'), HELD);
    assertNear(s.orientations.get('b'), turned(2));
    assert.equal(view.size, 2);
    // A snapshot replaces everything, history included.
    view.addFrame(frame(SNAPSHOT, at(5), { d: turned(0.3) }, [], 99), 0n);
    assert.deepEqual([view.size, view.tick], [1, 99]);
    s = view.sampleAtServer(at(4));
    assert.deepEqual([s.status, Object.fromEntries(s.statuses)], [HELD, { d: HELD }]);
    assert.equal(view.sampleAtServer(at(5)).status, INTERPOLATED);
  });

  it('holds through an idle gap until the slot before the change', () => {
    for (const [kind, expected, late] of [[DELTA, 0.2, 0.25], [COALESCED, 0.25, 0.3 - 0.1 / 36]]) {
      const view = new InterpolatedRoom();
      for (let k = 0; k < 3; k += 1) view.addFrame(frame(DELTA, at(k), { a: turned(0.1 * k) }), 0n);
      const t = T0 + BigInt(1000 * MS); // nothing for 900 ms, then a change
      view.addFrame(frame(kind, t, { a: turned(0.3) }), 0n);
      // DELTA: unchanged until the slot before (950 ms); COALESCED (frames
      // were skipped): spread over the gap.
      assertNear(view.sampleAtServer(T0 + BigInt(550 * MS)).orientations.get('a'), turned(expected), kind);
      assertNear(view.sampleAtServer(t - BigInt(STEP / 2)).orientations.get('a'), turned(late), kind);
    }
  });

  it('refuses frames out of order, but a snapshot', () => {
    const view = new InterpolatedRoom();
    view.addFrame(frame(DELTA, at(1)), 0n);
    assert.throws(() => view.addFrame(frame(DELTA, at(0)), 0n), RangeError);
    view.addFrame(frame(SNAPSHOT, at(0)), 0n); // a new stream may start anywhere
  });

  it('keeps a bounded history', () => {
    const view = new InterpolatedRoom({ history: 8 });
    for (let k = 0; k < 200; k += 1) {
      const objects = { a: turned(0.01 * k) };
      if (k % 3 === 0) objects.b = turned(0.02 * k);
      view.addFrame(frame(DELTA, at(k), objects), 0n);
    }
    for (const track of view._tracks.values()) assert.ok(track.times.length <= 2 * 8 + 1);
    assert.equal(view.sampleAtServer(at(150)).status, HELD);
    const s = view.sampleAtServer(at(195) + BigInt(STEP / 2));
    assert.equal(s.status, INTERPOLATED);
    assertNear(s.orientations.get('a'), turned(1.955));
  });
});

describe('InterpolatedRoom: extrapolation', () => {
  function feed(view) {
    for (let k = 0; k < 5; k += 1) {
      const objects = { a: turned(0.1 * k) };
      if (k < 3) objects.still = turned(0.1 * k);
      view.addFrame(frame(DELTA, at(k), objects), 0n);
    }
    return at(4);
  }

  it('holds by default', () => {
    const view = new InterpolatedRoom();
    const s = view.sampleAtServer(feed(view) + 10000000n);
    assert.deepEqual([s.status, s.statuses.get('a')], [HELD, HELD]);
    assertNear(s.orientations.get('a'), turned(0.4));
  });

  it('continues the last step up to the cap', () => {
    const view = new InterpolatedRoom({ maxExtrapolationNs: 30 * MS });
    const newest = feed(view);
    let s = view.sampleAtServer(newest + 10000000n);
    assert.deepEqual([s.status, s.statuses.get('a')], [EXTRAPOLATED, EXTRAPOLATED]);
    assertNear(s.orientations.get('a'), turned(0.42));
    s = view.sampleAtServer(newest + 500000000n);
    assertNear(s.orientations.get('a'), turned(0.46)); // capped
    assertNear(s.orientations.get('still'), turned(0.2)); // unchanged lately: no step
    assert.equal(view.sampleAtServer(newest).status, INTERPOLATED);
  });
});

describe('InterpolatedRoom: clock offset', () => {
  const BASE = BigInt(40 * MS); // the least delay: same clocks, 40 ms latency

  function arrivals(n, exactAt = 17) {
    const rand = random(5);
    const out = [];
    for (let k = 0; k < n; k += 1) {
      const jitter = k === exactAt ? 0n : BigInt(1 + Math.floor(rand() * (20 * MS - 1)));
      out.push([frame(DELTA, at(k), { o: turned(0.1 * k) }), at(k) + BASE + jitter]);
    }
    return out;
  }

  it('is the least delay of jittered arrivals', () => {
    const view = new InterpolatedRoom();
    assert.equal(view.clockOffsetNs, null);
    assert.equal(view.sample(T0).renderServerNs, null);
    arrivals(40).forEach(([f, received], k) => {
      view.addFrame(f, received);
      if (k >= 17) assert.equal(view.clockOffsetNs, BASE);
    });
    // Jitter did not move the view: still exact.
    const render = at(30) + BASE + 7000000n;
    const s = view.sample(render);
    const server = render - BASE - BigInt(2 * STEP);
    assert.equal(s.renderServerNs, server);
    assertNear(s.orientations.get('o'), turned((2 * Number(server - T0)) / 1e9));
  });

  it('is the minimum over a sliding window', () => {
    const view = new InterpolatedRoom({ offsetWindow: 8 });
    const delays = [];
    arrivals(40).forEach(([f, received], k) => {
      view.addFrame(f, received);
      delays.push(received - at(k));
      const recent = delays.slice(-8);
      assert.equal(view.clockOffsetNs, recent.reduce((a, b) => (b < a ? b : a)));
    });
  });

  it('can be set, and unset', () => {
    const view = new InterpolatedRoom();
    for (const [f, received] of arrivals(20)) view.addFrame(f, received);
    view.setClockOffset(-3 * MS);
    assert.equal(view.clockOffsetNs, BigInt(-3 * MS));
    assert.equal(view.sample(T0).renderServerNs, T0 + BigInt(3 * MS) - BigInt(2 * STEP));
    view.setClockOffset(null);
    assert.equal(view.clockOffsetNs, BASE);
  });

  it('reads the clock by default', () => {
    let now = T0 + BigInt(55 * MS);
    const view = new InterpolatedRoom({ clock: () => now });
    view.addFrame(frame(DELTA, at(0), { o: turned(0) }));
    view.addFrame(frame(DELTA, at(1), { o: turned(0.1) }), at(1) + BigInt(5 * MS));
    assert.equal(view.clockOffsetNs, BigInt(5 * MS));
    now = at(1) + BigInt(80 * MS);
    const s = view.sample();
    assert.equal(s.renderServerNs, T0 + BigInt(25 * MS));
    assertNear(s.orientations.get('o'), turned(0.05));
    // Numbers are accepted too (rounded), and the default clock is epoch ns.
    assert.equal(view.sample(Number(now)).status, INTERPOLATED);
    const wall = BigInt(Date.now()) * 1000000n;
    const clock = localClockNs();
    assert.ok(clock - wall < 50000000n && wall - clock < 50000000n, `${clock} vs ${wall}`);
  });
});
