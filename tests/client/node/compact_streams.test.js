'use strict';
// COMPACT subscriptions of the Node client against a real rotsyncd: the
// same turning room as PROTO (the reference: the server's orientations
// exactly) and as COMPACT agree at every tick both have, within the frame's
// maxErrorDeg; Sync takes the new options (frameIntervalTicks); a PROTO
// stream resumed from its lastFrame continues its state, and so does a
// COMPACT one given the previous stream's decoder (an index given again
// between the two included); a COMPACT resume without it is refused locally.
// Frames are keyed by tick; every loop is bounded by a count and a deadline.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const {
  client: { Target, RoomState, FrameKind },
  serverForFile, unique, nextFrame, multiply, WAIT_MS,
} = require('./fixture');
const { angleDeg, rng, randomQuat } = require('./compact_encoder');

// Objects turn every tick: no stream is idle, so no heartbeats.
const ctx = serverForFile(['--idle-frame-interval-ms', '600000']);

const TICK_HZ = 30;

/** A room of `count` objects each turning 120 to 180 degrees at 0.15 to 0.5 rad/s (4 s or more). */
async function turningRoom(count, seed) {
  const roomId = unique('compact');
  await ctx.client.createRoom({ roomId, tickHz: TICK_HZ });
  const random = rng(seed);
  const targets = [];
  for (let i = 0; i < count; i += 1) {
    const objectId = `obj-${String(i).padStart(3, '0')}`;
    const orientation = randomQuat(random);
    await ctx.client.createObject(roomId, {
      objectId, orientation, maxSpeedRadPerS: 0.15 + 0.35 * random(),
    });
    const axis = randomQuat(random);
    const half = ((120 + 60 * random()) * Math.PI) / 360;
    const n = Math.hypot(axis.x, axis.y, axis.z);
    const s = Math.sin(half) / n;
    const turn = { x: axis.x * s, y: axis.y * s, z: axis.z * s, w: Math.cos(half) };
    targets.push({ objectId, target: Target.quaternion(multiply(orientation, turn)) });
  }
  assert.equal(await ctx.client.batchSetTargets(roomId, targets), count);
  return roomId;
}

/** Reads frames into a RoomState; byTick: tick -> {state: Map id -> orientation, frame}. */
class Recorder {
  constructor(stream) {
    this.stream = stream;
    this.state = new RoomState();
    this.frames = [];
    this.byTick = new Map();
    this.deadline = Date.now() + 4 * WAIT_MS;
  }

  async read(count) {
    for (let i = 0; i < count; i += 1) {
      const frame = await nextFrame(this.stream, Math.max(1, this.deadline - Date.now()));
      this.state.apply(frame);
      this.frames.push(frame);
      const state = new Map([...this.state.objects].map(([id, s]) => [id, s.orientation]));
      this.byTick.set(frame.tick, { state, frame });
    }
    return this;
  }

  async readUntilTick(tick, maxFrames) {
    for (let i = 0; i < maxFrames; i += 1) {
      if (this.frames.length && this.frames[this.frames.length - 1].tick >= tick) return this;
      await this.read(1);
    }
    throw new Error(`no frame at or after tick ${tick} within ${maxFrames} frames`);
  }

  get last() {
    return this.frames[this.frames.length - 1];
  }
}

/** Compares compact's state with reference's at every common tick; returns those ticks. */
function compare(reference, compact, where) {
  const common = [...compact.byTick.keys()].filter((t) => reference.byTick.has(t)).sort((a, b) => a - b);
  for (const tick of common) {
    const want = reference.byTick.get(tick).state;
    const { state: got, frame } = compact.byTick.get(tick);
    assert.equal(frame.componentBits, 10, `${where}, tick ${tick}`);
    assert.ok(frame.maxErrorDeg <= 0.3, `${where}, tick ${tick}: maxErrorDeg ${frame.maxErrorDeg}`);
    assert.deepEqual([...got.keys()].sort(), [...want.keys()].sort(), `${where}, tick ${tick}: ids`);
    for (const [id, q] of want) {
      const error = angleDeg(got.get(id), q);
      assert.ok(error <= frame.maxErrorDeg + 1e-9, `${where}, tick ${tick}: ${id} ${error} deg off`);
    }
  }
  return common;
}

describe('COMPACT streams', () => {
  it('agree with PROTO at every common tick', async () => {
    const roomId = await turningRoom(60, 1);
    const proto = new Recorder(ctx.client.subscribe(roomId));
    const compact = new Recorder(ctx.client.subscribe(roomId, { encoding: 'compact' }));
    try {
      await proto.read(30);
      await compact.readUntilTick(proto.last.tick, 60);
    } finally {
      proto.stream.cancel();
      compact.stream.cancel();
    }
    assert.equal(compact.frames[0].kind, FrameKind.SNAPSHOT);
    assert.equal(compact.frames[0].objects.length, 60);
    for (const f of proto.frames) assert.equal(f.componentBits, undefined);
    const common = compare(proto, compact, 'COMPACT vs PROTO');
    assert.ok(common.length >= 20, `${common.length} common ticks`);
  });

  it('Sync takes the new options: frameIntervalTicks with COMPACT', async () => {
    const roomId = await turningRoom(20, 2);
    const proto = new Recorder(ctx.client.subscribe(roomId));
    const every2 = new Recorder(ctx.client.sync(roomId, { encoding: 'compact', frameIntervalTicks: 2 }));
    try {
      await proto.read(30);
      await every2.readUntilTick(proto.last.tick, 40);
    } finally {
      proto.stream.cancel();
      every2.stream.cancel();
    }
    const later = every2.frames.slice(1);
    assert.ok(later.length >= 8);
    assert.deepEqual(later.filter((f) => f.tick % 2 !== 0).map((f) => f.tick), []);
    assert.deepEqual(later.filter((f) => f.kind === FrameKind.SNAPSHOT), []);
    assert.ok(compare(proto, every2, 'every 2 ticks').length >= 5);
  });

  it('resumes a PROTO stream from lastFrame, against a COMPACT reference', async () => {
    const roomId = await turningRoom(30, 3);
    const reference = new Recorder(ctx.client.subscribe(roomId, { encoding: 'compact' }));
    try {
      const first = ctx.client.subscribe(roomId);
      const proto = new Recorder(first);
      await proto.read(8);
      first.cancel();
      const last = first.lastFrame;
      assert.equal(last, proto.last);
      await ctx.client.deleteObject(roomId, 'obj-004');
      await ctx.client.createObject(roomId, { objectId: 'late', maxSpeedRadPerS: 0.3 });
      await ctx.client.setTarget(roomId, 'late', Target.axisAngle([0, 1, 0], 2));
      const resumed = ctx.client.subscribe(roomId, {
        resumeFromTick: last.tick, resumeTickTime: last.serverTime,
      });
      proto.stream = resumed;
      try {
        await proto.read(4);
      } finally {
        resumed.cancel();
      }
      const head = proto.frames[8];
      assert.ok([FrameKind.COALESCED, FrameKind.SNAPSHOT].includes(head.kind), head.kind);
      assert.ok(head.tick > last.tick);
      if (head.kind === FrameKind.COALESCED) assert.ok(head.removedObjectIds.includes('obj-004'));
      assert.equal(proto.state.has('obj-004'), false);
      assert.equal(proto.state.has('late'), true);
      await reference.readUntilTick(proto.last.tick, 300);
      const resumedTicks = new Set(proto.frames.slice(8).map((f) => f.tick));
      const common = compare(proto, reference, 'resumed').filter((t) => resumedTicks.has(t));
      assert.ok(common.length >= 2, `${common.length} common ticks after the resume`);
    } finally {
      reference.stream.cancel();
    }
  });

  it('resumes a COMPACT stream with the previous stream\'s decoder, against a PROTO reference', async () => {
    const roomId = await turningRoom(40, 4);
    const reference = new Recorder(ctx.client.subscribe(roomId)); // PROTO, alongside throughout
    try {
      const first = ctx.client.subscribe(roomId, { encoding: 'compact' });
      const compact = new Recorder(first);
      try {
        await compact.read(8);
      } finally {
        first.cancel();
      }
      const last = first.lastFrame;
      assert.equal(last, compact.last);
      await reference.readUntilTick(last.tick, 100);
      const table = new Map(first.decoder.table);
      const indexOf = new Map([...table].map(([i, id]) => [id, i]));
      assert.equal(table.size, 40);
      // While no stream is open: one deletion, one creation, which is given
      // the deleted object's index (the smallest free one).
      await ctx.client.deleteObject(roomId, 'obj-005');
      await ctx.client.createObject(roomId, { objectId: 'late', maxSpeedRadPerS: 0.3 });
      await ctx.client.setTarget(roomId, 'late', Target.axisAngle([0, 1, 0], 2));
      const resumed = ctx.client.subscribe(roomId, {
        encoding: 'compact', resumeFromTick: last.tick, resumeTickTime: last.serverTime, decoder: first.decoder,
      });
      assert.notEqual(resumed.decoder, first.decoder);
      compact.stream = resumed;
      try {
        await compact.read(4);
      } finally {
        resumed.cancel();
      }
      // Once more, through Sync, from the resumed stream's last frame.
      const again = resumed.lastFrame;
      const synced = ctx.client.sync(roomId, {
        encoding: 'compact', resumeFromTick: again.tick, resumeTickTime: again.serverTime, decoder: resumed.decoder,
      });
      compact.stream = synced;
      try {
        await compact.read(3);
      } finally {
        synced.cancel();
      }
      await reference.readUntilTick(compact.last.tick, 300);

      const head = compact.frames[8];
      assert.equal(head.kind, FrameKind.COALESCED);
      assert.ok(head.tick > last.tick);
      assert.deepEqual(head.removedObjectIds, ['obj-005']);
      assert.ok(head.objects.some((o) => o.objectId === 'late'));
      assert.equal(resumed.decoder.table.get(indexOf.get('obj-005')), 'late');
      assert.equal(compact.frames[12].kind, FrameKind.COALESCED, 'the Sync resume');
      assert.deepEqual(compact.frames.slice(9).filter((f) => f.kind === FrameKind.SNAPSHOT), []);
      // The old stream's decoder is as it was: the new one has a copy.
      assert.deepEqual(new Map(first.decoder.table), table);
      // The continued RoomState: exactly the PROTO stream's ids, orientations
      // within maxErrorDeg, at every tick both have after the resume (the
      // first frames' included).
      const resumedTicks = new Set(compact.frames.slice(8).map((f) => f.tick));
      const common = compare(reference, compact, 'resumed COMPACT').filter((t) => resumedTicks.has(t));
      assert.ok(common.includes(head.tick), `tick ${head.tick} not compared`);
      assert.ok(common.includes(compact.frames[12].tick), `tick ${compact.frames[12].tick} not compared`);
      assert.ok(common.length >= 4, `${common.length} common ticks after the resume`);
      assert.equal(compact.state.has('obj-005'), false);
      assert.equal(compact.state.objects.size, 40);
    } finally {
      reference.stream.cancel();
    }
  });

  it('refuses a COMPACT resume without a decoder before any call', () => {
    const options = {
      encoding: 'compact', resumeFromTick: 1, resumeTickTime: { seconds: 1700000000, nanos: 0 },
    };
    assert.throws(() => ctx.client.subscribe('any', options), (err) => err instanceof TypeError && /decoder/.test(err.message));
    assert.throws(() => ctx.client.sync('any', options), (err) => err instanceof TypeError && /decoder/.test(err.message));
  });

  it('refuses an unknown encoding before any call', () => {
    assert.throws(() => ctx.client.subscribe('any', { encoding: 'gzip' }), TypeError);
    assert.throws(() => ctx.client.sync('any', { encoding: 'gzip' }), TypeError);
  });
});
