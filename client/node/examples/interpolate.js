#!/usr/bin/env node
'use strict';
// Prints an object's interpolated orientation at 144 Hz from 20 Hz frames.
//
//   node examples/interpolate.js [--encoding proto|compact|segments]
//                                [HOST:PORT] [ROOM] [SECONDS] [OBJECT]
//
// Defaults: PROTO, 127.0.0.1:50051, a new room, 3 seconds, the first object
// by id. Subscribes to ROOM with frameIntervalTicks 3 (20 frames a second
// at 60 Hz), feeds every frame to an InterpolatedRoom and prints, 144 times
// a second, the object's orientation 100 ms (two frame intervals) in the
// past, slerped between the frames around that time, and the status
// (interpolated, held). With --encoding segments it subscribes to SEGMENTS
// frames instead (every tick: a frame carries only motions that changed),
// and the view evaluates each object's motion at the render time's tick,
// two ticks (33 ms at 60 Hz) in the past; past the newest frame the motion
// goes on ('extrapolated'). Without ROOM (or with '-'), or when it does not
// exist, it makes the room with an object 'spinner' turning about +Y at
// 1 rad/s, and deletes it at the end.

const { RotsyncClient, Target, Status, InterpolatedRoom } = require('..');

/** [--encoding value, the positional arguments]. */
function parseArgs(argv) {
  let encoding = 'proto';
  const positional = [];
  for (let i = 0; i < argv.length; i += 1) {
    const arg = argv[i];
    if (arg === '--encoding') {
      encoding = argv[i + 1];
      i += 1;
    } else if (arg.startsWith('--encoding=')) {
      encoding = arg.slice('--encoding='.length);
    } else {
      positional.push(arg);
    }
  }
  if (!['proto', 'compact', 'segments'].includes(encoding)) {
    throw new TypeError(`--encoding must be proto, compact or segments, not ${encoding}`);
  }
  return [encoding, positional];
}

const [encoding, args] = parseArgs(process.argv.slice(2));
const address = args[0] || '127.0.0.1:50051';
const roomArg = args[1] && args[1] !== '-' ? args[1] : '';
const seconds = Number(args[2] || 3);
const objectArg = args[3] || '';
const segments = encoding === 'segments';
const HZ = 144;
const SPEED = 1; // rad/s, the spinner's
const LEAD = 1; // rad: its target stays this far ahead, less than pi (the short way)

/** The yaw (about +Y, intrinsic YXZ's first angle) of {x, y, z, w}, in degrees. */
function yawDeg(q) {
  return (Math.atan2(2 * (q.x * q.z + q.w * q.y), 1 - 2 * (q.x * q.x + q.y * q.y)) * 180) / Math.PI;
}

const sign = (v, digits) => (v < 0 ? '' : '+') + v.toFixed(digits);
const sleep = (ms) => new Promise((resolve) => { setTimeout(resolve, Math.max(0, ms)); });

async function main() {
  if (!(seconds > 0)) throw new TypeError(`SECONDS must be a positive number, not ${args[2]}`);
  const client = new RotsyncClient(address);
  const roomId = roomArg || `interp-${process.pid}`;
  try {
    await client.waitForReady(5000);
    let spinner = null;
    let room;
    try {
      room = await client.getRoom(roomId);
    } catch (err) {
      if (err.code !== Status.NOT_FOUND) throw err;
      room = await client.createRoom({ roomId, tickHz: 60 });
      await client.createObject(roomId, { objectId: 'spinner', maxSpeedRadPerS: SPEED });
      spinner = 'spinner';
    }

    // Receive times from localClockNs(). SEGMENTS: the tick period known
    // from the room, so the two-tick delay holds from the first frame.
    const view = new InterpolatedRoom(segments ? { tickPeriodNs: 1e9 / room.tickHz } : {});
    const stream = client.subscribe(roomId, segments ? { encoding } : { encoding, frameIntervalTicks: 3 });
    let frames = 0;
    let failure = null;
    const reading = (async () => {
      for await (const frame of stream) {
        view.addFrame(frame);
        frames += 1;
      }
    })().catch((err) => { failure = err; });

    const start = performance.now();
    let steered = -Infinity;
    const count = Math.round(seconds * HZ);
    let renders = 0;
    for (let i = 0; i < count && failure === null; i += 1) {
      const now = performance.now();
      if (spinner && now - steered >= 500) {
        steered = now;
        const angle = (SPEED * (now - start)) / 1000 + LEAD;
        client.setTarget(roomId, spinner, Target.axisAngle([0, 1, 0], angle))
          .catch((err) => { failure = err; });
      }
      const s = view.sample();
      const objectId = objectArg || [...s.orientations.keys()].sort()[0];
      const q = s.orientations.get(objectId);
      const time = `${((now - start) / 1000).toFixed(4).padStart(7)} s`;
      if (q === undefined) {
        console.log(`${time}  ${s.status.padEnd(12)}  (no object yet)`);
      } else {
        console.log(`${time}  ${s.statuses.get(objectId).padEnd(12)}  ${objectId}  `
          + `yaw ${sign(yawDeg(q), 3).padStart(8)} deg  `
          + `q=(${[q.x, q.y, q.z, q.w].map((c) => sign(c, 5)).join(', ')})  frames ${frames}`);
      }
      renders += 1;
      // The next render time (a display's vsync, in a game).
      await sleep(start + ((i + 1) * 1000) / HZ - performance.now());
    }
    stream.cancel();
    await reading;
    if (failure) throw failure;
    const offset = view.clockOffsetNs;
    console.log(`${renders} renders from ${frames} frames; delay ${(view.delayNs / 1e6).toFixed(1)} ms, `
      + `clock offset ${offset === null ? 'NaN' : (Number(offset) / 1e6).toFixed(3)} ms; ${encoding}`);
    if (spinner) await client.deleteRoom(roomId);
  } finally {
    await client.close();
  }
}

main().catch((err) => {
  console.error(err);
  process.exitCode = 1;
});
