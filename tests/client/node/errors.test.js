'use strict';
// Rejected requests reach the caller as RotsyncErrors with the server's
// status code and message, and change nothing.

const assert = require('node:assert/strict');
const { describe, it, before } = require('node:test');
const {
  client: { Target, RotsyncError, Status },
  serverForFile, unique, nextFrame, streamError, rejectsWith, assertRotsyncError,
  assertSameRotation, angleBetween, waitFor, withDeadline, WAIT_MS,
} = require('./fixture');

const ctx = serverForFile();
const IDENTITY = Target.quaternion(0, 0, 0, 1);
const TURN = { x: 0, y: Math.sin(0.35), z: 0, w: Math.cos(0.35) }; // 0.7 rad about +Y

let roomId; // a shared room with objects 'a' (no position) and 'b' (one)

/** Waits two ticks of the room, so that anything a request changed shows. */
async function afterTwoTicks() {
  const start = (await ctx.client.getRoom(roomId)).lastTick;
  await waitFor(async () => (await ctx.client.getRoom(roomId)).lastTick >= start + 2,
    'two ticks');
}

/** Runs fn, which must be rejected as codeName naming texts; then checks a's and b's targets stayed. */
async function rejectedAndUnchanged(fn, codeName, texts) {
  const targets = async () => Promise.all(['a', 'b'].map(
    async (id) => (await ctx.client.getObject(roomId, id)).target));
  const before = await targets();
  const err = await rejectsWith(fn(), codeName, texts);
  await afterTwoTicks();
  const after = await targets();
  after.forEach((t, i) => assertSameRotation(t, before[i], 1e-9, `target of ${'ab'[i]} changed`));
  return err;
}

describe('error statuses', () => {
  // In the suite, not at the top level: Node 20 runs top-level before hooks
  // concurrently, and this one needs the fixture's server.
  before(async () => {
    roomId = unique('room');
    await ctx.client.createRoom({ roomId });
    await ctx.client.createObject(roomId, { objectId: 'a', maxSpeedRadPerS: 2 });
    await ctx.client.createObject(roomId, { objectId: 'b', maxSpeedRadPerS: 2, position: [1, 2, 3] });
  });

  it('carry code, codeName, details and a message', async () => {
    const err = await rejectsWith(ctx.client.getRoom('ghost'), 'NOT_FOUND', ['ghost']);
    assert.ok(err instanceof Error && err instanceof RotsyncError);
    assert.equal(err.code, Status.NOT_FOUND);
    assert.equal(err.code, 5);
    assert.equal(err.message, `NOT_FOUND: ${err.details}`);
  });

  it('NOT_FOUND names the unknown room or object', async () => {
    const c = ctx.client;
    await rejectsWith(c.createObject('ghost', { objectId: 'x' }), 'NOT_FOUND', ['ghost']);
    await rejectsWith(c.setTarget('ghost', 'a', IDENTITY), 'NOT_FOUND', ['ghost']);
    await rejectsWith(c.deleteRoom('ghost'), 'NOT_FOUND', ['ghost']);
    await rejectsWith(c.setTarget(roomId, 'nobody', IDENTITY), 'NOT_FOUND', ['nobody', roomId]);
    await rejectsWith(c.getObject(roomId, 'nobody'), 'NOT_FOUND', ['nobody']);
    await rejectsWith(c.setObjectSpeed(roomId, 'nobody', 1), 'NOT_FOUND', ['nobody']);
    await rejectsWith(c.deleteObject(roomId, 'nobody'), 'NOT_FOUND', ['nobody']);
  });

  it('INVALID_ARGUMENT names the field of a NaN, zero or far-from-unit quaternion', async () => {
    const cases = [
      [Target.quaternion(NaN, 0, 0, 1), ['target.quaternion', 'NaN']],
      [Target.quaternion(0, 0, 0, 0), ['target.quaternion']],
      [Target.quaternion(0, 0, 0, 2), ['target.quaternion', '2']],
      [Target.quaternion(0, 0, Infinity, 1), ['target.quaternion', 'inf']],
    ];
    for (const [target, texts] of cases) {
      await rejectedAndUnchanged(() => ctx.client.setTarget(roomId, 'a', target),
        'INVALID_ARGUMENT', texts);
    }
  });

  it('INVALID_ARGUMENT for other bad target fields', async () => {
    const cases = [
      [Target.axisAngle([0, 0, 0], 1), ['target.axis_angle.axis']],
      [Target.euler('XXY', 0, 0, 0), ['target.euler.sequence', 'XXY']],
      [Target.euler('xyz', 0, NaN, 0), ['target.euler.second', 'NaN']],
      // The helpers always set a unit; a raw message can leave it out.
      [{ euler: { sequence: 'YXZ', first: 1 } }, ['target.euler.unit', 'ANGLE_UNIT_UNSPECIFIED']],
      [{ relative: { quaternion: { w: 1 } } }, ['target.relative.frame']],
      [Target.lookAtDirection([0, 0, 0]), ['target.look_at_direction.direction']],
      [{}, ['target']],
    ];
    for (const [target, texts] of cases) {
      await rejectsWith(ctx.client.setTarget(roomId, 'a', target), 'INVALID_ARGUMENT', texts);
    }
    await rejectsWith(ctx.client.setObjectSpeed(roomId, 'a', -1), 'INVALID_ARGUMENT',
      ['max_speed_rad_per_s', '-1']);
    await rejectsWith(ctx.client.createObject(roomId, { objectId: 'n', orientation: [0, 0, 0, 0] }),
      'INVALID_ARGUMENT', ['orientation']);
    await rejectsWith(ctx.client.createRoom({ roomId: unique('hz'), tickHz: NaN }),
      'INVALID_ARGUMENT', ['tick_hz', 'NaN']);
    await rejectsWith(ctx.client.createRoom({ roomId: '' }), 'INVALID_ARGUMENT', ['room_id']);
  });

  it('FAILED_PRECONDITION for look_at_point without a position', async () => {
    await rejectedAndUnchanged(() => ctx.client.setTarget(roomId, 'a',
      Target.lookAtPoint([1, 2, 3])), 'FAILED_PRECONDITION', ['look_at_point', 'a', 'position']);
  });

  it('ALREADY_EXISTS for a room or object id in use', async () => {
    await rejectsWith(ctx.client.createRoom({ roomId }), 'ALREADY_EXISTS', [roomId]);
    await rejectsWith(ctx.client.createObject(roomId, { objectId: 'a' }), 'ALREADY_EXISTS', ["'a'"]);
  });

  it('a batch with a bad entry is refused whole, naming the entry', async () => {
    const good = Target.quaternion(TURN);
    await rejectedAndUnchanged(() => ctx.client.batchSetTargets(roomId, [
      { objectId: 'a', target: good },
      { objectId: 'b', target: good },
      { objectId: 'b', target: Target.quaternion(0, 0, 0, 3) },
    ]), 'INVALID_ARGUMENT', ['targets[2].target.quaternion']);
    await rejectedAndUnchanged(() => ctx.client.batchSetTargets(roomId, [
      { objectId: 'a', target: good },
      { objectId: 'nobody', target: good },
    ]), 'NOT_FOUND', ['targets[1].object_id', 'nobody']);
  });

  it('PushTargets: a bad message ends the stream naming it; earlier targets stay', async () => {
    const c = ctx.client;
    const room = unique('push');
    await c.createRoom({ roomId: room });
    await c.createObject(room, { objectId: 'p', maxSpeedRadPerS: 1 });
    const push = c.pushTargets(room);
    await push.send([{ objectId: 'p', target: Target.quaternion(TURN) }]);
    await push.send([{ objectId: 'p', target: Target.quaternion(NaN, 0, 0, 1) }]);
    const err = await rejectsWith(push.close(), 'INVALID_ARGUMENT',
      ['message 1', 'targets[0].target.quaternion']);
    // Sending on the failed stream rejects with the same status.
    const late = await push.send([]).then(() => null, (e) => e);
    assertRotsyncError(late, 'INVALID_ARGUMENT');
    assert.equal(late.details, err.details);
    await waitFor(async () => angleBetween((await c.getObject(room, 'p')).target, TURN) < 1e-6,
      'the target accepted before the bad message');
  });

  it('PushTargets to an unknown room: NOT_FOUND naming message 0', async () => {
    const push = ctx.client.pushTargets('ghost');
    await push.send([{ objectId: 'a', target: IDENTITY }]).catch(() => {});
    await rejectsWith(push.close(), 'NOT_FOUND', ['message 0', 'ghost']);
  });

  it('Subscribe: an unknown room or object ends the stream with NOT_FOUND', async () => {
    assertRotsyncError(await streamError(ctx.client.subscribe('ghost')), 'NOT_FOUND', ['ghost']);
    assertRotsyncError(await streamError(ctx.client.subscribe(roomId, { objectIds: ['a', 'nobody'] })),
      'NOT_FOUND', ['nobody', 'object_ids']);
    assertRotsyncError(await streamError(ctx.client.subscribe(roomId, { eulerSequence: 'XYX1' })),
      'INVALID_ARGUMENT', ['euler_sequence']);
  });

  it('Subscribe: deleting the room ends the stream with NOT_FOUND', async () => {
    const c = ctx.client;
    const room = unique('doomed');
    await c.createRoom({ roomId: room });
    const stream = c.subscribe(room);
    await nextFrame(stream);
    await c.deleteRoom(room);
    assertRotsyncError(await streamError(stream), 'NOT_FOUND', [room]);
    // After the error, the iterator is done.
    assert.deepEqual(await stream.next(), { value: undefined, done: true });
  });

  it('frames that arrived before the error are read before it', async () => {
    const c = ctx.client;
    const room = unique('unread');
    await c.createRoom({ roomId: room });
    const stream = c.subscribe(room);
    // Unread frames pile up in the client (a frame every tick) ...
    const start = (await c.getRoom(room)).lastTick;
    await waitFor(async () => (await c.getRoom(room)).lastTick >= start + 5, 'five ticks');
    const { lastTick, missedTicks } = await c.getRoom(room);
    await c.deleteRoom(room);
    // ... until the stream has ended; then they are all still there.
    const status = await withDeadline(stream.status(), WAIT_MS, 'the end of the stream');
    assert.equal(status.code, Status.NOT_FOUND);
    const ticks = [];
    for (let i = 0; i < 1000; i += 1) {
      const result = await withDeadline(stream.next(), WAIT_MS, 'a frame').catch((err) => err);
      if (result instanceof Error) {
        assertRotsyncError(result, 'NOT_FOUND', [room]);
        break;
      }
      assert.equal(result.done, false, 'the stream ended without its error');
      ticks.push(result.value.tick);
    }
    // A frame for every tick run up to the deletion (ticks the server ran
    // too late for are skipped, and counted as missed).
    assert.ok(ticks.length >= 2, `ticks ${ticks}`);
    assert.ok(ticks[ticks.length - 1] >= lastTick, `ticks ${ticks}, deleted after ${lastTick}`);
    const skipped = ticks.slice(1).reduce((n, t, i) => {
      assert.ok(t > ticks[i], `ticks ${ticks}`);
      return n + (t - ticks[i] - 1);
    }, 0);
    assert.ok(skipped <= missedTicks, `ticks ${ticks} skip ${skipped}, missed ${missedTicks}`);
  });

  it('Sync: the first message must subscribe', async () => {
    const stream = ctx.client.sync();
    await stream.send([{ objectId: 'a', target: IDENTITY }]).catch(() => {});
    assertRotsyncError(await streamError(stream), 'INVALID_ARGUMENT', ['message 0', 'subscribe']);
  });

  it('Sync: a bad message ends the stream naming it; earlier targets stay', async () => {
    const c = ctx.client;
    const room = unique('sync');
    await c.createRoom({ roomId: room });
    await c.createObject(room, { objectId: 's', maxSpeedRadPerS: 30 });
    const stream = c.sync(room);
    await nextFrame(stream);
    await stream.send([{ objectId: 's', target: Target.quaternion(TURN) }]);
    await stream.send([{ objectId: 's', target: Target.quaternion(0, 0, 0, 0) }]);
    const err = assertRotsyncError(await streamError(stream), 'INVALID_ARGUMENT',
      ['message 2', 'targets.targets[0].target.quaternion']);
    await assert.rejects(stream.close(), (e) => e.details === err.details);
    await waitFor(async () => angleBetween((await c.getObject(room, 's')).target, TURN) < 1e-6,
      'the target accepted before the bad message');
  });

  it('Sync: a second subscribe is refused', async () => {
    const stream = ctx.client.sync(roomId);
    await nextFrame(stream);
    await stream.subscribe(roomId).catch(() => {});
    assertRotsyncError(await streamError(stream), 'INVALID_ARGUMENT', ['message 1']);
  });
});
