'use strict';
// The README's example scripts run as a user would against a real rotsyncd:
// client/node/examples/demo.js must finish, print frames and see both
// objects arrive; examples/interpolate.js must print its renders, with
// PROTO frames and with --encoding segments.

const assert = require('node:assert/strict');
const { execFile } = require('node:child_process');
const path = require('node:path');
const { it } = require('node:test');
const { serverForFile, WAIT_MS } = require('./fixture');

const DEMO = path.resolve(__dirname, '../../../client/node/examples/demo.js');
const ctx = serverForFile();

it('examples/demo.js creates a room, pushes targets and prints frames', async () => {
  const { code, stdout, stderr } = await new Promise((resolve) => {
    execFile(process.execPath, [DEMO, ctx.server.address], { timeout: 3 * WAIT_MS },
      (err, out, errOut) => resolve({ code: err ? err.code : 0, stdout: out, stderr: errOut }));
  });
  assert.equal(code, 0, `demo.js failed\n${stdout}\n${stderr}`);
  const lines = stdout.split('\n');
  assert.equal(lines[0], 'health: SERVING');
  assert.ok(lines.some((l) => /^tick \d+ SNAPSHOT turret /.test(l)), stdout);
  assert.ok(lines.filter((l) => /^tick \d+ DELTA (turret|camera) /.test(l)).length >= 10, stdout);
  // The turret ends at yaw 90 degrees.
  assert.ok(lines.some((l) => /DELTA turret .* yaw 90\.0 /.test(l)), stdout);
  assert.ok(lines.includes('both arrived'), stdout);
  assert.ok(lines.includes('pushed, accepted: 1'), stdout);
  // The demo deletes its room.
  assert.deepEqual((await ctx.client.listRoomsPage()).rooms, []);
});

const INTERPOLATE = path.resolve(__dirname, '../../../client/node/examples/interpolate.js');

it('examples/interpolate.js prints 144 Hz renders from 20 Hz frames', async () => {
  const { code, stdout, stderr } = await new Promise((resolve) => {
    execFile(process.execPath, [INTERPOLATE, ctx.server.address, '-', '1'], { timeout: 3 * WAIT_MS },
      (err, out, errOut) => resolve({ code: err ? err.code : 0, stdout: out, stderr: errOut }));
  });
  assert.equal(code, 0, `interpolate.js failed\n${stdout}\n${stderr}`);
  const lines = stdout.trim().split('\n');
  const renders = lines.filter((l) => / s {2}(interpolated|held) +spinner {2}yaw +[-+]\d+\.\d+ deg/.test(l));
  // 144 lines in a second; a loaded machine may print fewer, never as few
  // as the frames.
  assert.ok(renders.filter((l) => l.includes('interpolated')).length >= 40, stdout);
  const summary = /^(\d+) renders from (\d+) frames; delay 100\.0 ms/.exec(lines[lines.length - 1]);
  assert.ok(summary, stdout);
  assert.ok(Number(summary[2]) < renders.length / 3, stdout);
  // The example deletes the room it made.
  assert.deepEqual((await ctx.client.listRoomsPage()).rooms, []);
});

it('examples/interpolate.js --encoding segments evaluates motions two ticks behind', async () => {
  const { code, stdout, stderr } = await new Promise((resolve) => {
    execFile(process.execPath, [INTERPOLATE, '--encoding', 'segments', ctx.server.address, '-', '1'],
      { timeout: 3 * WAIT_MS },
      (err, out, errOut) => resolve({ code: err ? err.code : 0, stdout: out, stderr: errOut }));
  });
  assert.equal(code, 0, `interpolate.js failed\n${stdout}\n${stderr}`);
  const lines = stdout.trim().split('\n');
  const renders = lines.filter((l) => / s {2}(interpolated|extrapolated|held) +spinner {2}yaw +[-+]\d+\.\d+ deg/.test(l));
  // Evaluated from the motion (interpolated at or before the newest frame's
  // tick, extrapolated past it), on a loaded machine fewer than 144.
  assert.ok(renders.filter((l) => /interpolated|extrapolated/.test(l)).length >= 40, stdout);
  // Two ticks at 60 Hz.
  assert.match(lines[lines.length - 1], /^\d+ renders from \d+ frames; delay 33\.3 ms, .*; segments$/, stdout);
  assert.deepEqual((await ctx.client.listRoomsPage()).rooms, []);
});
