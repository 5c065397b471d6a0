'use strict';
// Every target form, pushed by the Node.js client and followed through the
// frames of a subscription: the object turns at most max_speed / tick_hz a
// tick, arrives at the tick the C++ library predicts, and each tick's
// orientation is the library's (`rotsync math towards`) to 1e-6 rad.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const {
  client: { Target, FrameKind },
  serverForFile, unique, cli, quatArgs, nextFrame, nextFrameWith, normalize,
  angleBetween, assertSameRotation,
} = require('./fixture');

const TICK_HZ = 60;
const SPEED = 3; // rad/s: 0.05 rad a tick, so a turn of ~1.5 rad takes ~30 ticks
const MATCH = 1e-6; // rad: server frames vs the C++ library
// A step may exceed the limit by float rounding only (the server computes
// in single precision).
const STEP_SLACK = 1e-6;

const ctx = serverForFile();

async function newRoom() {
  const roomId = unique('room');
  await ctx.client.createRoom({ roomId, tickHz: TICK_HZ });
  return roomId;
}

async function newObject(roomId, fields = {}) {
  const objectId = unique('obj');
  await ctx.client.createObject(roomId, { objectId, maxSpeedRadPerS: SPEED, ...fields });
  return objectId;
}

async function libraryQuat(args) {
  return (await cli(['math', ...args])).quaternion;
}

/**
 * Subscribes to the object, sets target and follows the frames until the
 * object arrives. expectTarget(object) computes, with the C++ library, the
 * orientation the object must end at (object: its state before the push).
 * Returns {resolved, frames, object}.
 */
async function followTurn(roomId, objectId, target, expectTarget) {
  const c = ctx.client;
  const stream = c.subscribe(roomId, { objectIds: [objectId] });
  try {
    const snapshot = await nextFrame(stream);
    assert.equal(snapshot.kind, FrameKind.SNAPSHOT);
    assert.deepEqual(snapshot.objects.map((o) => o.objectId), [objectId]);
    const start = snapshot.objects[0].orientation;

    const before = await c.getObject(roomId, objectId);
    assertSameRotation(before.orientation, start, MATCH, 'snapshot vs GetObject');
    const room = await c.getRoom(roomId);
    const step = before.maxSpeedRadPerS / room.tickHz;
    const goal = await expectTarget(before);

    const resolved = await c.setTarget(roomId, objectId, target);
    const turn = await cli(['math', 'towards', '--from', ...quatArgs(start),
      '--to', ...quatArgs(goal), '--max-angle', step, '--radians']);
    assert.ok(turn.arrived && turn.steps_to_arrive >= 5,
      `a turn of ${turn.angle} rad at ${step} rad a tick is too short to test`);

    const frames = [];
    let previous = start;
    for (let i = 1; i <= turn.steps_to_arrive; i += 1) {
      const { frame, state } = await nextFrameWith(stream, objectId, { maxFrames: 30 });
      assert.equal(frame.kind, FrameKind.DELTA, `frame at tick ${frame.tick}`);
      const moved = angleBetween(previous, state.orientation);
      assert.ok(moved <= step + STEP_SLACK,
        `tick ${frame.tick} (step ${i}) turned ${moved} rad, limit ${step}`);
      assertSameRotation(state.orientation, turn.trajectory[i].quaternion, MATCH,
        `step ${i} of ${turn.steps_to_arrive} (tick ${frame.tick}) vs rotsync math towards`);
      frames.push(frame);
      previous = state.orientation;
    }
    assertSameRotation(previous, goal, MATCH, 'arrival vs the expected target');

    // Consecutive ticks, but for ticks the server reports it skipped.
    const skipped = frames.slice(1).reduce((n, f, i) => n + (f.tick - frames[i].tick - 1), 0);
    const missed = (await c.getRoom(roomId)).missedTicks - room.missedTicks;
    assert.ok(skipped <= missed, `ticks ${frames.map((f) => f.tick)} skip ${skipped}, missed ${missed}`);

    // Arrived: it does not move again (a frame every tick, none with it).
    for (let i = 0; i < 3; i += 1) {
      const frame = await nextFrame(stream);
      assert.deepEqual(frame.objects, [], `tick ${frame.tick} after arrival`);
    }
    const after = await c.getObject(roomId, objectId);
    assert.equal(after.atTarget, true);
    assert.equal(after.lastChangedTick, frames[frames.length - 1].tick);
    assertSameRotation(after.orientation, goal, MATCH, 'GetObject after arrival');
    assertSameRotation(after.target, goal, MATCH, 'GetObject target');
    return { resolved, frames, object: before };
  } finally {
    stream.cancel();
  }
}

const START = normalize({ x: 0.1, y: -0.2, z: 0.3, w: 0.9 });

describe('target forms converge along the C++ library trajectory', () => {
  it('quaternion', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { orientation: START });
    const want = normalize({ x: -0.3, y: 0.6, z: 0.2, w: 0.7 });
    const expected = await libraryQuat(['convert', '--quat', ...quatArgs(want), '--to', 'quat']);
    const { resolved } = await followTurn(roomId, objectId,
      Target.quaternion(want.x, want.y, want.z, want.w), async () => expected);
    assertSameRotation(resolved, expected, MATCH, 'SetTarget resolved');
  });

  it('quaternion from an array, after setObjectSpeed', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId);
    await ctx.client.setObjectSpeed(roomId, objectId, 1.5);
    const want = normalize({ x: 0, y: 0.5, z: 0, w: 0.85 });
    const { object } = await followTurn(roomId, objectId,
      Target.quaternion([want.x, want.y, want.z, want.w]), async () => want);
    assert.ok(Math.abs(object.maxSpeedRadPerS - 1.5) < 1e-6, `speed ${object.maxSpeedRadPerS}`);
  });

  it('euler, intrinsic in degrees and extrinsic in radians', async () => {
    const roomId = await newRoom();
    for (const [sequence, angles, degrees] of [['YXZ', [60, 30, -20], true],
      ['zxy', [-0.9, 0.4, 1.1], false]]) {
      const objectId = await newObject(roomId, { orientation: START });
      const expected = await libraryQuat(['convert', '--euler', sequence, ...angles,
        degrees ? '--degrees' : '--radians', '--to', 'quat']);
      const { resolved } = await followTurn(roomId, objectId,
        Target.euler(sequence, ...angles, { degrees }), async () => expected);
      assertSameRotation(resolved, expected, MATCH, `${sequence} resolved`);
    }
  });

  it('axis_angle', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { orientation: START });
    const expected = await libraryQuat(['convert', '--axis-angle', 1, -2, 0.5, 100, '--degrees',
      '--to', 'quat']);
    const { resolved } = await followTurn(roomId, objectId,
      Target.axisAngle({ x: 1, y: -2, z: 0.5 }, 100, { degrees: true }), async () => expected);
    assertSameRotation(resolved, expected, MATCH, 'resolved');
  });

  it('relative in the world frame: rotation * current target', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { orientation: START });
    const rotation = await libraryQuat(['convert', '--axis-angle', 0, 0, 1, 1.2, '--radians',
      '--to', 'quat']);
    const { resolved } = await followTurn(roomId, objectId,
      Target.relative(Target.axisAngle([0, 0, 1], 1.2), 'world'),
      // compose A B is B * A: the current target first, then the rotation.
      async (o) => libraryQuat(['compose', ...quatArgs(o.target), ...quatArgs(rotation)]));
    assertSameRotation(resolved, rotation, MATCH, 'a relative target resolves to the rotation');
  });

  it('relative in the local frame: current target * rotation', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { orientation: START });
    const rotation = await libraryQuat(['convert', '--euler', 'YXZ', 40, -25, 10, '--degrees',
      '--to', 'quat']);
    const world = await libraryQuat(['compose', ...quatArgs(START), ...quatArgs(rotation)]);
    const { resolved } = await followTurn(roomId, objectId,
      Target.relative(Target.euler('YXZ', 40, -25, 10, { degrees: true }), 'local'),
      async (o) => {
        const local = await libraryQuat(['compose', ...quatArgs(rotation), ...quatArgs(o.target)]);
        // Local and world differ here, so the frame is really applied.
        assert.ok(angleBetween(local, world) > 0.1, 'world and local would agree');
        return local;
      });
    assertSameRotation(resolved, rotation, MATCH, 'resolved');
  });

  it('look_at_direction with up and forward -Z', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId);
    const expected = await libraryQuat(['look-at', '--dir', 1, 0.5, -2, '--up', 0, 1, 0.2,
      '--forward', '-z']);
    const { resolved } = await followTurn(roomId, objectId,
      Target.lookAtDirection([1, 0.5, -2], [0, 1, 0.2], { forward: '-z' }), async () => expected);
    assertSameRotation(resolved, expected, MATCH, 'resolved');
  });

  it('look_at_point from the position given at createObject', async () => {
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { position: [1, 2, -3] });
    const expected = await libraryQuat(['look-at', '--from', 1, 2, -3, '--to', 4, -1, 2.5]);
    const { resolved } = await followTurn(roomId, objectId,
      Target.lookAtPoint({ x: 4, y: -1, z: 2.5 }), async () => expected);
    assertSameRotation(resolved, expected, MATCH, 'resolved');
  });

  it('snap sets the orientation at the next tick', async () => {
    const c = ctx.client;
    const roomId = await newRoom();
    const objectId = await newObject(roomId, { maxSpeedRadPerS: 0.1 });
    const stream = c.subscribe(roomId, { objectIds: [objectId] });
    try {
      await nextFrame(stream);
      const expected = await libraryQuat(['convert', '--axis-angle', 0.2, 1, 0.4, 2.5,
        '--radians', '--to', 'quat']);
      await c.setTarget(roomId, objectId, Target.axisAngle([0.2, 1, 0.4], 2.5, { snap: true }));
      const { frame, state } = await nextFrameWith(stream, objectId, { maxFrames: 30 });
      // 2.5 rad at 0.1 rad/s would take 25 s: only a snap gets there at once.
      assertSameRotation(state.orientation, expected, MATCH, 'the first frame after the snap');
      for (let i = 0; i < 3; i += 1) {
        assert.deepEqual((await nextFrame(stream)).objects, []);
      }
      const o = await c.getObject(roomId, objectId);
      assert.equal(o.atTarget, true);
      assert.equal(o.lastChangedTick, frame.tick);
    } finally {
      stream.cancel();
    }
  });
});

describe('Target helpers', () => {
  it('build the proto messages the server expects', () => {
    assert.deepEqual(Target.euler('YXZ', 1, 2, 3), {
      euler: { sequence: 'YXZ', first: 1, second: 2, third: 3, unit: 'ANGLE_UNIT_RADIANS' },
      snap: false,
    });
    assert.deepEqual(Target.snap(Target.quaternion(0, 0, 0, 1)),
      { quaternion: { x: 0, y: 0, z: 0, w: 1 }, snap: true });
    assert.deepEqual(Target.lookAtDirection([0, 0, 1], { forward: '+z' }), {
      lookAtDirection: { direction: { x: 0, y: 0, z: 1 }, forward: 'FORWARD_AXIS_PLUS_Z' },
      snap: false,
    });
  });

  it('reject shapes the server could not be sent', () => {
    assert.throws(() => Target.relative(Target.axisAngle([0, 0, 1], 1)), /'world' or 'local'/);
    assert.throws(() => Target.relative(Target.lookAtDirection([0, 0, 1]), 'world'), /rotation/);
    assert.throws(() => Target.axisAngle([0, 1], 1), /axis/);
    assert.throws(() => Target.lookAtPoint([1, 2, 3], null, { forward: 'y' }), /forward/);
  });
});
