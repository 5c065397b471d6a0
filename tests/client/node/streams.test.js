'use strict';
// Subscribe, Sync and PushTargets through the client's async iterators and
// handles: frame contents, filters, Euler angles, cancellation by `break`,
// half-close, batches, and the end of streams at server shutdown.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const {
  client: { Target, FrameKind },
  serverForFile, startServer, unique, cli, quatArgs, nextFrame, nextFrameWith, streamError,
  assertRotsyncError, withDeadline, waitFor, angleBetween, assertSameRotation, WAIT_MS,
} = require('./fixture');

const ctx = serverForFile();

const YAW = (angle) => ({ x: 0, y: Math.sin(angle / 2), z: 0, w: Math.cos(angle / 2) });

async function roomWith(objects) {
  const roomId = unique('room');
  await ctx.client.createRoom({ roomId, tickHz: 50 });
  for (const [objectId, fields] of Object.entries(objects)) {
    await ctx.client.createObject(roomId, { objectId, maxSpeedRadPerS: 2, ...fields });
  }
  return roomId;
}

function ids(frame) {
  return frame.objects.map((o) => o.objectId).sort();
}

/** Reads until the stream is done (not failed), within bounds. */
async function readToEnd(stream, maxFrames = 500) {
  const deadline = Date.now() + WAIT_MS;
  for (let i = 0; i < maxFrames; i += 1) {
    const { done } = await withDeadline(stream.next(), Math.max(1, deadline - Date.now()),
      'the stream to end');
    if (done) return;
  }
  throw new Error(`the stream did not end within ${maxFrames} frames`);
}

describe('Subscribe', () => {
  it('starts with a snapshot, then a frame per tick with the changed objects', async () => {
    const roomId = await roomWith({ a: { orientation: YAW(0.3) }, b: {}, c: {} });
    const stream = ctx.client.subscribe(roomId);
    try {
      const snapshot = await nextFrame(stream);
      assert.equal(snapshot.kind, FrameKind.SNAPSHOT);
      assert.equal(snapshot.roomId, roomId);
      assert.deepEqual(ids(snapshot), ['a', 'b', 'c']);
      assertSameRotation(snapshot.objects.find((o) => o.objectId === 'a').orientation, YAW(0.3),
        1e-6, 'a in the snapshot');
      assert.equal(typeof snapshot.tick, 'number');
      assert.equal(typeof snapshot.serverTime.seconds, 'number');

      await ctx.client.setTarget(roomId, 'b', Target.quaternion(YAW(1)));
      const frames = [snapshot];
      for (let i = 0; i < 15; i += 1) frames.push(await nextFrame(stream));
      const moving = frames.slice(1).filter((f) => f.objects.length > 0);
      assert.ok(moving.length >= 10, `${moving.length} frames moved b`); // 1 rad at 2 rad/s: 25 ticks
      for (const f of frames.slice(1)) {
        assert.equal(f.kind, FrameKind.DELTA);
        assert.deepEqual(ids(f), f.objects.length ? ['b'] : []);
        assert.ok(f.tick > frames[0].tick);
      }
    } finally {
      stream.cancel();
    }
  });

  it('objectIds filters; deletions show as removedObjectIds', async () => {
    const roomId = await roomWith({ a: {}, b: {}, c: {} });
    const stream = ctx.client.subscribe(roomId, { objectIds: ['c', 'a'] });
    const all = ctx.client.subscribe(roomId);
    try {
      assert.deepEqual(ids(await nextFrame(stream)), ['a', 'c']);
      assert.deepEqual(ids(await nextFrame(all)), ['a', 'b', 'c']);
      await ctx.client.batchSetTargets(roomId, ['a', 'b', 'c'].map((objectId) => ({
        objectId, target: Target.quaternion(YAW(0.5)),
      })));
      await ctx.client.createObject(roomId, { objectId: 'd' });
      const seen = new Set();
      for (let i = 0; i < 5; i += 1) {
        for (const id of ids(await nextFrame(stream))) seen.add(id);
      }
      assert.deepEqual([...seen].sort(), ['a', 'c']);
      // Without a filter, objects created later are part of the stream.
      await nextFrameWith(all, 'd');

      await ctx.client.deleteObject(roomId, 'c');
      let frame = await nextFrame(stream);
      for (let i = 0; i < 30 && frame.removedObjectIds.length === 0; i += 1) {
        frame = await nextFrame(stream);
      }
      assert.deepEqual(frame.removedObjectIds, ['c']);
    } finally {
      stream.cancel();
      all.cancel();
    }
  });

  it('eulerSequence adds Euler angles in degrees, as the C++ library converts them', async () => {
    const roomId = await roomWith({ a: { orientation: [0.1, 0.2, 0.3, Math.sqrt(0.86)] } });
    for (const sequence of ['YXZ', 'xyz']) {
      const stream = ctx.client.subscribe(roomId, { eulerSequence: sequence });
      try {
        const [state] = (await nextFrame(stream)).objects;
        const want = await cli(['math', 'convert', '--quat', ...quatArgs(state.orientation),
          '--to', `euler:${sequence}`, '--degrees']);
        assert.equal(state.euler.sequence, sequence);
        assert.equal(state.euler.unit, 'ANGLE_UNIT_DEGREES');
        assert.equal(state.euler.gimbalLock, false);
        const got = [state.euler.first, state.euler.second, state.euler.third];
        got.forEach((angle, i) => assert.ok(Math.abs(angle - want.euler.angles[i]) < 1e-3,
          `${sequence}: ${got} vs ${want.euler.angles}`));
      } finally {
        stream.cancel();
      }
    }
    const plain = ctx.client.subscribe(roomId);
    try {
      assert.equal((await nextFrame(plain)).objects[0].euler, null);
    } finally {
      plain.cancel();
    }
  });

  it('a reader behind by more than highWaterMark frames resumes and loses none', async () => {
    const roomId = await roomWith({ a: {} });
    const stream = ctx.client.subscribe(roomId, { highWaterMark: 2 });
    try {
      // Ten ticks unread: the client stops reading after two frames.
      const start = (await ctx.client.getRoom(roomId)).lastTick;
      await waitFor(async () => (await ctx.client.getRoom(roomId)).lastTick >= start + 10,
        'ten ticks');
      const frames = [];
      for (let i = 0; i < 20; i += 1) frames.push(await nextFrame(stream));
      assert.equal(frames[0].kind, FrameKind.SNAPSHOT);
      for (let i = 1; i < frames.length; i += 1) {
        assert.equal(frames[i].kind, FrameKind.DELTA, `frame ${i}`);
        assert.ok(frames[i].tick > frames[i - 1].tick, `ticks ${frames.map((f) => f.tick)}`);
      }
    } finally {
      stream.cancel();
    }
  });

  // for await has no deadline of its own: the test's timeout bounds it.
  it('breaking out of for await cancels the call on the server', { timeout: 3 * WAIT_MS }, async () => {
    const roomId = await roomWith({ a: {} });
    const open = () => ctx.server.metric('rotsync_open_streams', 'kind="subscribe"');
    const cancelled = () => ctx.server.metric('rotsync_rpcs_total',
      'code="CANCELLED",method="Subscribe"');
    const base = await open();
    const cancelledBefore = await cancelled();
    let frames = 0;
    for await (const frame of ctx.client.subscribe(roomId)) {
      frames += 1;
      if (frames === 1) {
        assert.equal(frame.kind, FrameKind.SNAPSHOT);
        assert.equal(await open(), base + 1);
      }
      if (frames === 3) break;
    }
    assert.equal(frames, 3);
    await waitFor(async () => (await open()) === base, 'the server to close the stream');
    await waitFor(async () => (await cancelled()) === cancelledBefore + 1,
      'a CANCELLED Subscribe in the metrics');
  });
});

describe('Sync', () => {
  it('pushes targets, streams frames, and ends with OK after close()', async () => {
    const roomId = await roomWith({ a: { maxSpeedRadPerS: 30 } });
    const stream = ctx.client.sync(roomId);
    const snapshot = await nextFrame(stream);
    assert.equal(snapshot.kind, FrameKind.SNAPSHOT);
    const target = YAW(0.25); // 30 rad/s at 50 Hz: one tick
    await stream.send([{ objectId: 'a', target: Target.quaternion(target) }]);
    const { state } = await nextFrameWith(stream, 'a');
    assertSameRotation(state.orientation, target, 1e-6, 'a after one tick');
    const closed = stream.close();
    await readToEnd(stream);
    await withDeadline(closed, WAIT_MS, 'close() to resolve');
    assert.equal((await stream.status()).code, 0);
  });

  it('subscribe() after sync() without a room, with a filter', async () => {
    const roomId = await roomWith({ a: {}, b: {} });
    const stream = ctx.client.sync();
    try {
      await stream.subscribe(roomId, { objectIds: ['b'], eulerSequence: 'YXZ' });
      const [state] = (await nextFrame(stream)).objects;
      assert.equal(state.objectId, 'b');
      assert.equal(state.euler.sequence, 'YXZ');
    } finally {
      stream.cancel();
    }
  });
});

describe('PushTargets and BatchSetTargets', () => {
  it('PushTargets counts every target; the last one wins', async () => {
    const roomId = await roomWith({ a: {}, b: {} });
    const push = ctx.client.pushTargets(roomId);
    const last = YAW(0.5);
    for (let i = 1; i <= 5; i += 1) {
      await push.send(['a', 'b'].map((objectId) => ({
        objectId, target: Target.quaternion(YAW(0.1 * i)),
      })));
    }
    assert.equal(await withDeadline(push.close(), WAIT_MS, 'the accepted count'), 10);
    await waitFor(async () => angleBetween((await ctx.client.getObject(roomId, 'b')).target, last)
      < 1e-6, "b's target to be the last pushed");
  });

  it('BatchSetTargets applies in order and returns the count', async () => {
    const roomId = await roomWith({ a: {}, b: {} });
    const count = await ctx.client.batchSetTargets(roomId, [
      { objectId: 'a', target: Target.quaternion(YAW(1)) },
      { objectId: 'a', target: Target.relative(Target.axisAngle([0, 1, 0], 0.5), 'world') },
      { objectId: 'b', target: Target.euler('YXZ', 30, 0, 0, { degrees: true }) },
    ]);
    assert.equal(count, 3);
    await waitFor(async () => angleBetween((await ctx.client.getObject(roomId, 'a')).target,
      YAW(1.5)) < 1e-6, "a's target: 1 rad then 0.5 rad more");
    assertSameRotation((await ctx.client.getObject(roomId, 'b')).target, YAW(Math.PI / 6), 1e-6,
      "b's target");
  });
});

describe('ends of streams', () => {
  it('client.close() ends open streams', async () => {
    const roomId = await roomWith({ a: {} });
    const own = ctx.server.client();
    const stream = own.subscribe(roomId);
    await nextFrame(stream);
    await own.close();
    await readToEnd(stream);
    await assert.rejects(own.getRoom(roomId), /closed/);
  });

  it('server shutdown ends a subscription with UNAVAILABLE, and the server exits 0', async () => {
    const server = await startServer(['--shutdown-grace-ms', '2000']);
    try {
      const c = server.client();
      await c.createRoom({ roomId: 'last' });
      const stream = c.subscribe('last');
      await nextFrame(stream);
      const exited = server.terminate();
      assertRotsyncError(await streamError(stream), 'UNAVAILABLE');
      assert.deepEqual(await exited, { code: 0, signal: null });
    } finally {
      await server.stop();
    }
  });
});
