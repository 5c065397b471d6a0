'use strict';
// SEGMENTS subscriptions of the Node client against a real rotsyncd: a room
// of 200 objects retargeted at random (a fixed seed) about once a second,
// with random speeds and now and then a snap, watched by a PROTO stream
// (the reference: the server's orientations) and two SEGMENTS streams (the
// default 0.3 degrees, and maxErrorDeg 0.001, which sends 32-bit floats).
// At every tick the PROTO stream reports (its state tracked with RoomState,
// as its frames carry only what changed), every object's orientation each
// SEGMENTS stream's decoder evaluates at that tick is within the frame's
// maxErrorDeg (+ 1e-9) of PROTO's, within 1e-5 rad for the floats. Also: a
// SEGMENTS stream resumed (Subscribe, then Sync) with the previous stream's
// decoder gets a COALESCED first frame and the right state; refused options
// are INVALID_ARGUMENT naming the field. Loops are bounded by frame counts
// and deadlines; retargets are paced by the ticks of the frames read.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const {
  client: { Target, RoomState, FrameKind, SegmentsDecoder },
  serverForFile, unique, nextFrame, streamError, assertRotsyncError, WAIT_MS,
} = require('./fixture');
const { angleDeg, rng, randomQuat } = require('./compact_encoder');

// Heartbeats every tick (the fixture's default): every stream has a frame
// at every tick, so a SEGMENTS stream is known to hold every tick's motions.
const ctx = serverForFile();

const TICK_HZ = 30;
const DEG = 180 / Math.PI;
const FLOAT_TOLERANCE_DEG = 1e-5 * DEG;

/** A room of `count` objects at random orientations and speeds (0.3 to 3 rad/s). */
async function room(count, random) {
  const roomId = unique('segments');
  await ctx.client.createRoom({ roomId, tickHz: TICK_HZ });
  const ids = [];
  for (let i = 0; i < count; i += 25) {
    const batch = [];
    for (let j = i; j < Math.min(count, i + 25); j += 1) {
      const objectId = `obj-${String(j).padStart(3, '0')}`;
      ids.push(objectId);
      batch.push(ctx.client.createObject(roomId, {
        objectId, orientation: randomQuat(random), maxSpeedRadPerS: 0.3 + 2.7 * random(),
      }));
    }
    await Promise.all(batch);
  }
  return { roomId, ids };
}

/**
 * Retargets objects at random, about once a second each (15 to 45 ticks
 * apart), paced by the ticks of a stream's frames: at(tick) sends what is
 * due. Half the retargets also change the speed; one in 20 is a snap.
 */
class Retargeter {
  constructor(roomId, ids, random) {
    this.roomId = roomId;
    this.random = random;
    this.due = new Map(ids.map((id) => [id, null]));
    this.pending = [];
    this.sent = 0;
    this.paused = false;
  }

  at(tick) {
    if (this.paused) return;
    const targets = [];
    for (const [id, due] of this.due) {
      if (due === null) this.due.set(id, tick + Math.floor(45 * this.random()));
      if (due === null || due > tick) continue;
      this.due.set(id, tick + 15 + Math.floor(30 * this.random()));
      const q = randomQuat(this.random);
      targets.push({ objectId: id, target: this.random() < 0.05 ? Target.snap(Target.quaternion(q)) : Target.quaternion(q) });
      if (this.random() < 0.5) {
        this.pending.push(ctx.client.setObjectSpeed(this.roomId, id, 0.3 + 2.7 * this.random()));
      }
    }
    if (targets.length > 0) {
      this.sent += targets.length;
      this.pending.push(ctx.client.batchSetTargets(this.roomId, targets));
    }
  }

  async settled() {
    await Promise.all(this.pending);
  }
}

/** Reads a stream until stop() says so (checked before each read); onFrame(frame) for each. */
async function readUntil(stream, onFrame, stop, { maxFrames, deadline }) {
  for (let i = 0; i < maxFrames; i += 1) {
    if (stop()) return;
    onFrame(await nextFrame(stream, Math.max(1, deadline - Date.now())));
  }
  throw new Error(`the stream did not reach its end within ${maxFrames} frames`);
}

/** A SEGMENTS stream's record: after each frame, its tick, kind and a copy of the decoder. */
class SegmentsRecord {
  constructor(stream) {
    this.stream = stream;
    this.frames = []; // [{tick, kind, decoder}]
  }

  add(frame) {
    this.frames.push({ tick: frame.tick, kind: frame.kind, decoder: this.stream.decoder.copy() });
  }

  get lastTick() {
    return this.frames.length ? this.frames[this.frames.length - 1].tick : -1;
  }

  /**
   * The decoder that holds tick T's motions: the one after the last frame
   * at or before T, when the stream's next frame after it (if any) is a
   * DELTA (nothing it watches changed in between); null when T is not
   * known (before the first frame, or inside a COALESCED frame's gap).
   */
  at(tick) {
    let lo = 0;
    let hi = this.frames.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.frames[mid].tick <= tick) lo = mid + 1;
      else hi = mid;
    }
    const i = lo - 1;
    if (i < 0) return null;
    const next = this.frames[i + 1];
    if (this.frames[i].tick !== tick && next && next.kind !== FrameKind.DELTA) return null;
    return this.frames[i].decoder;
  }
}

/** Compares every object of `record`'s decoder at each of `ticks` with PROTO's `states`; returns the worst error (degrees). */
function compare(states, record, ticks, where, floats) {
  let worst = 0;
  for (const tick of ticks) {
    const decoder = record.at(tick);
    assert.ok(decoder, `${where}: no SEGMENTS state known at tick ${tick} (a COALESCED frame?)`);
    const want = states.get(tick);
    const got = decoder.orientationsAt(tick);
    assert.deepEqual([...got.keys()].sort(), [...want.keys()].sort(), `${where}, tick ${tick}: ids`);
    if (floats) assert.equal(decoder.componentBits, 32, `${where}: componentBits`);
    const tolerance = floats ? FLOAT_TOLERANCE_DEG : decoder.maxErrorDeg + 1e-9;
    for (const [id, q] of want) {
      const error = angleDeg(got.get(id), q);
      worst = Math.max(worst, error);
      assert.ok(error <= tolerance, `${where}, tick ${tick}: ${id} ${error} deg off (tolerance ${tolerance}); `
        + `motion ${JSON.stringify(decoder.motions.get(id))}, PROTO ${JSON.stringify(q)}`);
    }
  }
  return worst;
}

describe('SEGMENTS streams', () => {
  it('agree with PROTO at every tick, 200 objects retargeted at random', async (t) => {
    const random = rng(20250101);
    const { roomId, ids } = await room(200, random);
    const retarget = new Retargeter(roomId, ids, random);
    const proto = ctx.client.subscribe(roomId);
    const coarse = new SegmentsRecord(ctx.client.subscribe(roomId, { encoding: 'segments' }));
    const fine = new SegmentsRecord(ctx.client.subscribe(roomId, { encoding: 'segments', maxErrorDeg: 0.001 }));
    const state = new RoomState();
    const states = new Map(); // tick -> Map id -> orientation
    const TICKS = 10 * TICK_HZ;
    let first = null;
    let endTick = null;
    const deadline = Date.now() + 6 * WAIT_MS;
    try {
      await Promise.all([
        readUntil(proto, (frame) => {
          state.apply(frame);
          states.set(frame.tick, new Map([...state.objects].map(([id, s]) => [id, s.orientation])));
          if (first === null) first = frame.tick;
          retarget.at(frame.tick);
          if (frame.tick >= first + TICKS) endTick = frame.tick;
        }, () => endTick !== null, { maxFrames: 4 * TICKS, deadline }),
        ...[coarse, fine].map((r) => readUntil(r.stream, (frame) => r.add(frame),
          () => endTick !== null && r.lastTick >= endTick, { maxFrames: 5 * TICKS, deadline })),
      ]);
    } finally {
      proto.cancel();
      coarse.stream.cancel();
      fine.stream.cancel();
    }
    await retarget.settled();
    assert.ok(retarget.sent >= 1500, `${retarget.sent} retargets`);
    for (const r of [coarse, fine]) {
      assert.equal(r.frames[0].kind, FrameKind.SNAPSHOT);
      assert.equal(r.frames[0].decoder.size, 200);
    }
    // The fewest bits whose bound at every tick is at most 0.3 degrees.
    const bits = coarse.frames[0].decoder.componentBits;
    assert.ok(bits >= 4 && bits <= 16, `${bits} bits`);
    assert.ok(coarse.frames[0].decoder.maxErrorDeg <= 0.3, `${coarse.frames[0].decoder.maxErrorDeg}`);
    assert.equal(fine.frames[0].decoder.componentBits, 32);
    // Every tick PROTO reported from the later SEGMENTS snapshot on.
    const start = Math.max(coarse.frames[0].tick, fine.frames[0].tick);
    const ticks = [...states.keys()].filter((tick) => tick >= start && tick <= endTick);
    assert.ok(ticks.length >= TICKS - 30, `${ticks.length} ticks compared`);
    const worstCoarse = compare(states, coarse, ticks, 'SEGMENTS 0.3', false);
    const worstFine = compare(states, fine, ticks, 'SEGMENTS floats', true);
    t.diagnostic(`${ticks.length} ticks x 200 objects; ${retarget.sent} retargets; worst ${worstCoarse.toFixed(4)} deg `
      + `(bound ${coarse.frames[0].decoder.maxErrorDeg.toFixed(4)}), floats ${(worstFine / DEG).toExponential(2)} rad; `
      + `frames: PROTO ${states.size}, SEGMENTS ${coarse.frames.length} and ${fine.frames.length}`);
  });

  it('resumes with the previous stream\'s decoder (Subscribe, then Sync): COALESCED, the right state', async () => {
    const random = rng(7);
    const { roomId, ids } = await room(30, random);
    const retarget = new Retargeter(roomId, ids, random);
    const proto = ctx.client.subscribe(roomId);
    const state = new RoomState();
    const states = new Map();
    let protoDone = null;
    let protoTick = -1;
    const deadline = Date.now() + 4 * WAIT_MS;
    const reading = readUntil(proto, (frame) => {
      state.apply(frame);
      states.set(frame.tick, new Map([...state.objects].map(([id, s]) => [id, s.orientation])));
      protoTick = frame.tick;
      retarget.at(frame.tick);
    }, () => protoDone !== null && protoTick >= protoDone, { maxFrames: 2000, deadline });
    reading.catch(() => {}); // awaited below; a failure elsewhere cancels it
    try {
      const firstStream = ctx.client.subscribe(roomId, { encoding: 'segments' });
      const record = new SegmentsRecord(firstStream);
      const segState = new RoomState();
      const read = async (stream, n) => {
        record.stream = stream;
        for (let i = 0; i < n; i += 1) {
          const frame = await nextFrame(stream, Math.max(1, deadline - Date.now()));
          segState.apply(frame);
          record.add(frame);
        }
      };
      try {
        await read(firstStream, 10);
      } finally {
        firstStream.cancel();
      }
      const last = firstStream.lastFrame;
      const oldTable = new Map(firstStream.decoder.table);
      const oldMotions = new Map(firstStream.decoder.motions);
      const indexOf = new Map([...oldTable].map(([i, id]) => [id, i]));
      // While no SEGMENTS stream is open: a deletion, and a creation given
      // the freed index (the smallest free one), turning. (No retargets of
      // the deleted object meanwhile: a batch naming it would be refused.)
      retarget.paused = true;
      await retarget.settled();
      retarget.due.delete('obj-005');
      retarget.paused = false;
      await ctx.client.deleteObject(roomId, 'obj-005');
      await ctx.client.createObject(roomId, { objectId: 'late', maxSpeedRadPerS: 0.5 });
      await ctx.client.setTarget(roomId, 'late', Target.axisAngle([0, 1, 0], 2.5));
      const resumed = ctx.client.subscribe(roomId, {
        encoding: 'segments', resumeFromTick: last.tick, resumeTickTime: last.serverTime, decoder: firstStream.decoder,
      });
      assert.ok(resumed.decoder instanceof SegmentsDecoder);
      assert.notEqual(resumed.decoder, firstStream.decoder);
      try {
        await read(resumed, 6);
      } finally {
        resumed.cancel();
      }
      const head = record.frames[10];
      assert.equal(head.kind, FrameKind.COALESCED);
      assert.ok(head.tick > last.tick);
      assert.equal(resumed.decoder.table.get(indexOf.get('obj-005')), 'late');
      assert.equal(resumed.decoder.motions.get('late') !== undefined, true);
      // The old stream's decoder is as it was.
      assert.deepEqual(new Map(firstStream.decoder.table), oldTable);
      assert.deepEqual(new Map(firstStream.decoder.motions), oldMotions);
      // Once more through Sync, from the resumed stream's last frame.
      const again = resumed.lastFrame;
      const synced = ctx.client.sync(roomId, {
        encoding: 'segments', resumeFromTick: again.tick, resumeTickTime: again.serverTime, decoder: resumed.decoder,
      });
      try {
        await read(synced, 5);
      } finally {
        synced.cancel();
      }
      assert.equal(record.frames[16].kind, FrameKind.COALESCED, 'the Sync resume');
      assert.deepEqual(record.frames.slice(11).filter((f) => f.kind === FrameKind.SNAPSHOT), []);
      protoDone = record.lastTick;
      await reading;
      // The resumed state against PROTO's at every tick of the resumed streams' frames.
      const resumedTicks = record.frames.slice(10).map((f) => f.tick);
      assert.ok(resumedTicks.every((tick) => states.has(tick)), 'PROTO has every tick');
      compare(states, record, resumedTicks, 'resumed SEGMENTS', false);
      assert.equal(segState.has('obj-005'), false);
      assert.equal(segState.has('late'), true);
      assert.equal(segState.size, 30);
    } finally {
      proto.cancel();
      await retarget.settled();
    }
  });

  it('refuses options SEGMENTS does not take, naming the field', async () => {
    const { roomId } = await room(1, rng(3));
    const cases = [
      [{ encoding: 'segments', eulerSequence: 'YXZ' }, ['euler_sequence']],
      [{ encoding: 'segments', maxErrorDeg: 0.0001 }, ['max_error_deg']],
      [{ encoding: 'segments', maxErrorDeg: -1 }, ['max_error_deg']],
    ];
    for (const [options, texts] of cases) {
      for (const call of ['subscribe', 'sync']) {
        const stream = ctx.client[call](roomId, options);
        try {
          assertRotsyncError(await streamError(stream), 'INVALID_ARGUMENT', texts);
        } finally {
          stream.cancel();
        }
      }
    }
  });
});
