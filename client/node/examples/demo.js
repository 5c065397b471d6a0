#!/usr/bin/env node
'use strict';
// Creates a room with two objects, gives them targets in different forms
// and prints the frames until both have arrived, then deletes the room.
//
//   node examples/demo.js [HOST:PORT]      (default 127.0.0.1:50051)

const { RotsyncClient, Target, FrameKind } = require('..');

const address = process.argv[2] || '127.0.0.1:50051';
const MAX_FRAMES = 600; // 10 s at 60 Hz: the demo never runs unbounded

function show(q) {
  return `(${[q.x, q.y, q.z, q.w].map((c) => c.toFixed(4)).join(', ')})`;
}

// q and -q are the same rotation; frames carry single precision.
function sameRotation(a, b) {
  return Math.abs(a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w) > 1 - 1e-6;
}

async function main() {
  const client = new RotsyncClient(address);
  const roomId = `demo-${process.pid}`;
  try {
    await client.waitForReady(5000);
    console.log('health:', await client.health());

    const room = await client.createRoom({ roomId, tickHz: 60 });
    console.log(`room ${room.roomId} at ${room.tickHz} Hz`);
    await client.createObject(roomId, { objectId: 'turret', maxSpeedRadPerS: Math.PI });
    await client.createObject(roomId, {
      objectId: 'camera', maxSpeedRadPerS: 2, position: [0, 2, -5],
    });

    // Subscribe first, so the snapshot shows where everything starts.
    const frames = client.subscribe(roomId, { eulerSequence: 'YXZ' });
    const moving = new Set(['turret', 'camera']);
    // What each target resolves to: an object has arrived when a frame
    // shows it there. (Not GetObject: it tells the present, while this loop
    // may still be printing frames of the past.)
    const goals = {};
    let count = 0;
    for await (const frame of frames) {
      if (frame.kind === FrameKind.SNAPSHOT) {
        // Yaw the turret 90 degrees (intrinsic YXZ: Unity's and Godot's
        // order); point the camera at the origin.
        goals.turret = await client.setTarget(roomId, 'turret',
          Target.euler('YXZ', 90, 0, 0, { degrees: true }));
        console.log('turret target', show(goals.turret));
        goals.camera = await client.setTarget(roomId, 'camera',
          Target.lookAtPoint([0, 0, 0], [0, 1, 0]));
      }
      for (const o of frame.objects) {
        const e = o.euler;
        console.log(`tick ${frame.tick} ${frame.kind.replace('FRAME_KIND_', '')} ${o.objectId} `
          + `${show(o.orientation)} yaw ${e.first.toFixed(1)} pitch ${e.second.toFixed(1)}`);
        if (frame.kind !== FrameKind.SNAPSHOT && sameRotation(o.orientation, goals[o.objectId])) {
          moving.delete(o.objectId);
        }
      }
      if (moving.size === 0 || ++count >= MAX_FRAMES) break; // break cancels the stream
    }
    console.log(moving.size === 0 ? 'both arrived' : `still moving: ${[...moving]}`);

    // A batch, then a relative turn pushed on a PushTargets stream.
    await client.batchSetTargets(roomId, [
      { objectId: 'turret', target: Target.axisAngle([0, 1, 0], 0, { snap: true }) },
      { objectId: 'camera', target: Target.quaternion(0, 0, 0, 1) },
    ]);
    const push = client.pushTargets(roomId);
    await push.send([{
      objectId: 'turret',
      target: Target.relative(Target.axisAngle([0, 1, 0], 45, { degrees: true }), 'local'),
    }]);
    console.log('pushed, accepted:', await push.close());
  } finally {
    await client.deleteRoom(roomId).catch(() => {});
    await client.close();
  }
}

main().catch((err) => {
  console.error(err.codeName ? `${err.codeName} (${err.code}): ${err.details}` : err);
  process.exitCode = 1;
});
