'use strict';
// Fixture of the Node.js client tests: a real rotsyncd per test file,
// bounded waits, the C++ library's maths through the rotsync CLI, and
// quaternion helpers.
//
// Environment: ROTSYNCD (the server binary) and ROTSYNC_CLI (the rotsync
// command); ctest sets both. Relative paths are taken from the directory
// the tests were started in.

const assert = require('node:assert/strict');
const { spawn, execFile } = require('node:child_process');
const http = require('node:http');
const path = require('node:path');
const { before, after } = require('node:test');

const client = require('../../../client/node');

function binary(variable) {
  const value = process.env[variable];
  if (!value) {
    throw new Error(`set ${variable} (ctest does): ROTSYNCD=build/bin/rotsyncd `
      + 'ROTSYNC_CLI=build/bin/rotsync node --test tests/client/node/');
  }
  return path.resolve(value);
}

const ROTSYNCD = binary('ROTSYNCD');
const ROTSYNC_CLI = binary('ROTSYNC_CLI');

const READY_TIMEOUT_MS = 10000;
const STOP_TIMEOUT_MS = 15000;
// The machine is shared and slow: waits are generous, and each one ends
// the test with a message instead of hanging.
const WAIT_MS = 10000;

// Servers still running when the process exits (a crash, an assertion in a
// hook) are killed here, so no test leaves one behind.
const running = new Set();
process.on('exit', () => {
  for (const child of running) child.kill('SIGKILL');
});

/** Rejects with "timed out ... waiting for WHAT" unless promise settles within ms. */
function withDeadline(promise, ms, what) {
  let timer;
  const timeout = new Promise((_, reject) => {
    timer = setTimeout(() => reject(new Error(`timed out after ${ms} ms waiting for ${what}`)), ms);
  });
  return Promise.race([promise, timeout]).finally(() => clearTimeout(timer));
}

/** Polls check() (async allowed) until it returns a truthy value, within ms. */
async function waitFor(check, what, ms = WAIT_MS) {
  const deadline = Date.now() + ms;
  for (;;) {
    const value = await check();
    if (value) return value;
    if (Date.now() > deadline) throw new Error(`timed out after ${ms} ms waiting for ${what}`);
    // Polling interval of a condition the server exposes no event for.
    await new Promise((resolve) => setTimeout(resolve, 20));
  }
}

class Server {
  constructor(flags) {
    this.flags = flags;
    this.stderr = '';
    this.clients = [];
  }

  async start() {
    // Settings are also read from ROTSYNC_* variables: keep the server
    // hermetic (ROTSYNC_CLI is one of them).
    const env = Object.fromEntries(Object.entries(process.env)
      .filter(([name]) => !name.startsWith('ROTSYNC_')));
    const args = ['--listen', '127.0.0.1:0', '--metrics-listen', '127.0.0.1:0', ...this.flags];
    this.child = spawn(ROTSYNCD, args, { env, stdio: ['ignore', 'pipe', 'pipe'] });
    running.add(this.child);
    this.exited = new Promise((resolve) => {
      this.child.on('exit', (code, signal) => {
        running.delete(this.child);
        resolve({ code, signal });
      });
    });
    this.child.stderr.setEncoding('utf8');
    this.child.stderr.on('data', (chunk) => {
      this.stderr = (this.stderr + chunk).slice(-20000);
    });
    const ready = JSON.parse(await withDeadline(this._firstLine(), READY_TIMEOUT_MS,
      `rotsyncd's ready line\n${this.stderr}`).catch((err) => {
      this.child.kill('SIGKILL');
      throw err;
    }));
    assert.equal(ready.event, 'ready', JSON.stringify(ready));
    assert.equal(ready.pid, this.child.pid);
    assert.match(ready.listen, /^127\.0\.0\.1:\d+$/);
    this.address = ready.listen;
    this.metricsAddress = ready.metrics_listen;
    return this;
  }

  _firstLine() {
    return new Promise((resolve, reject) => {
      let data = '';
      this.child.stdout.setEncoding('utf8');
      const onData = (chunk) => {
        data += chunk;
        const end = data.indexOf('\n');
        if (end >= 0) {
          // Later output is read and dropped, so the pipe never fills.
          this.child.stdout.off('data', onData);
          this.child.stdout.resume();
          resolve(data.slice(0, end));
        }
      };
      this.child.stdout.on('data', onData);
      this.child.on('exit', (code) => reject(new Error(
        `rotsyncd exited (${code}) before its ready line\n${this.stderr}`)));
    });
  }

  /** A new client of this server (closed by stop()). */
  client(options) {
    const c = new client.RotsyncClient(this.address, options);
    this.clients.push(c);
    return c;
  }

  /** The /metrics page's value of one series, e.g. ('rotsync_open_streams', 'kind="subscribe"'). */
  async metric(name, labels) {
    const page = await new Promise((resolve, reject) => {
      // A new connection each time (agent: false): the metrics server may
      // close a kept-alive one between two requests.
      const options = { timeout: 5000, agent: false };
      const req = http.get(`http://${this.metricsAddress}/metrics`, options, (res) => {
        let body = '';
        res.setEncoding('utf8');
        res.on('data', (chunk) => { body += chunk; });
        res.on('end', () => resolve(body));
      });
      req.on('timeout', () => req.destroy(new Error('metrics request timed out')));
      req.on('error', reject);
    });
    const series = labels ? `${name}{${labels}}` : name;
    const line = page.split('\n').find((l) => l.startsWith(`${series} `));
    return line ? Number(line.slice(series.length + 1)) : 0;
  }

  /** SIGTERM; resolves with {code, signal}; SIGKILL if it does not exit in time. */
  async terminate() {
    this.child.kill('SIGTERM');
    return withDeadline(this.exited, STOP_TIMEOUT_MS, 'rotsyncd to exit after SIGTERM')
      .catch((err) => {
        this.child.kill('SIGKILL');
        throw err;
      });
  }

  /** Closes the clients, stops the server and checks it exited with 0. */
  async stop() {
    await Promise.all(this.clients.map((c) => c.close()));
    if (this.child.exitCode !== null || this.child.signalCode !== null) return;
    const { code, signal } = await this.terminate();
    assert.deepEqual({ code, signal }, { code: 0, signal: null }, `rotsyncd's exit\n${this.stderr}`);
  }
}

// A deep per-stream queue: on a loaded machine the test may lag a few ticks,
// which must not turn into coalesced frames; and an empty frame every tick,
// so that "nothing changed" is seen within a tick.
const BASE_FLAGS = ['--max-queued-frames', '64', '--idle-frame-interval-ms', '0'];

async function startServer(flags = []) {
  return new Server([...BASE_FLAGS, ...flags]).start();
}

/** One rotsyncd for the test file: ctx.server and ctx.client after `before`. */
function serverForFile(flags = []) {
  const ctx = {};
  before(async () => {
    ctx.server = await startServer(flags);
    ctx.client = ctx.server.client();
    await ctx.client.waitForReady(WAIT_MS);
  });
  after(async () => {
    if (ctx.server) await ctx.server.stop();
  });
  return ctx;
}

let counter = 0;
/** An id no other test of the process uses. */
function unique(prefix) {
  counter += 1;
  return `${prefix}-${counter}`;
}

// --- frames ---

/** The next frame of a stream, within ms; fails if the stream ends. */
async function nextFrame(stream, ms = WAIT_MS) {
  const { value, done } = await withDeadline(stream.next(), ms, 'a frame');
  assert.equal(done, false, 'the stream ended before the frame');
  return value;
}

/** The next frame carrying objectId (skipping others), within ms and maxFrames. */
async function nextFrameWith(stream, objectId, { ms = WAIT_MS, maxFrames = 1000 } = {}) {
  const deadline = Date.now() + ms;
  for (let i = 0; i < maxFrames; i += 1) {
    const frame = await nextFrame(stream, Math.max(1, deadline - Date.now()));
    const state = frame.objects.find((o) => o.objectId === objectId);
    if (state) return { frame, state };
  }
  throw new Error(`no frame with ${objectId} in ${maxFrames} frames`);
}

/** Reads until the stream rejects; returns the error (fails if it ends without one). */
async function streamError(stream, ms = WAIT_MS, maxFrames = 1000) {
  const deadline = Date.now() + ms;
  for (let i = 0; i < maxFrames; i += 1) {
    let result;
    try {
      result = await withDeadline(stream.next(), Math.max(1, deadline - Date.now()),
        'the stream to fail');
    } catch (err) {
      if (err instanceof client.RotsyncError) return err;
      throw err;
    }
    assert.equal(result.done, false, 'the stream ended without an error');
  }
  throw new Error(`the stream did not fail within ${maxFrames} frames`);
}

/** Asserts a RotsyncError of codeName whose details contain every text. */
function assertRotsyncError(err, codeName, texts = []) {
  assert.ok(err instanceof client.RotsyncError, `not a RotsyncError: ${err && err.stack}`);
  assert.equal(err.codeName, codeName, err.message);
  assert.equal(err.code, client.Status[codeName]);
  assert.equal(typeof err.details, 'string');
  assert.ok(err.message.includes(err.details), err.message);
  for (const text of texts) {
    assert.ok(err.details.includes(text), `${JSON.stringify(text)} not in ${JSON.stringify(err.details)}`);
  }
  return err;
}

/** Awaits promise, which must reject with a RotsyncError (see assertRotsyncError). */
async function rejectsWith(promise, codeName, texts) {
  let err;
  await withDeadline(promise, WAIT_MS, `a ${codeName} answer`).then(
    (value) => assert.fail(`expected ${codeName}, got ${JSON.stringify(value)}`),
    (e) => { err = e; },
  );
  return assertRotsyncError(err, codeName, texts);
}

// --- the C++ library, through the rotsync CLI ---

/** Runs `rotsync ARGS --json` and returns its JSON. */
function cli(args) {
  return new Promise((resolve, reject) => {
    execFile(ROTSYNC_CLI, [...args.map(String), '--json'], { timeout: WAIT_MS },
      (err, stdout, stderr) => {
        if (err) reject(new Error(`rotsync ${args.join(' ')}: ${err.message}\n${stderr}`));
        else resolve(JSON.parse(stdout));
      });
  });
}

function quatArgs(q) {
  return [q.x, q.y, q.z, q.w];
}

// --- quaternions (double precision, {x, y, z, w}) ---

function normalize(q) {
  const n = Math.hypot(q.x, q.y, q.z, q.w);
  return { x: q.x / n, y: q.y / n, z: q.z / n, w: q.w / n };
}

function multiply(a, b) {
  return {
    x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
    y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
    z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
  };
}

function conjugate(q) {
  return { x: -q.x, y: -q.y, z: -q.z, w: q.w };
}

/**
 * The true 3D angle between two orientations (q and -q alike). Computed
 * from the relative rotation with atan2, as 2*acos(|dot|) loses all
 * precision near 0 for the single-precision quaternions the server sends.
 */
function angleBetween(a, b) {
  const r = multiply(conjugate(normalize(a)), normalize(b));
  return 2 * Math.atan2(Math.hypot(r.x, r.y, r.z), Math.abs(r.w));
}

function assertSameRotation(a, b, tolerance, message) {
  const angle = angleBetween(a, b);
  assert.ok(angle < tolerance,
    `${message || 'orientations differ'}: ${JSON.stringify(a)} vs ${JSON.stringify(b)}, `
    + `${angle} rad apart (tolerance ${tolerance})`);
}

module.exports = {
  client,
  WAIT_MS,
  withDeadline,
  waitFor,
  startServer,
  serverForFile,
  unique,
  nextFrame,
  nextFrameWith,
  streamError,
  assertRotsyncError,
  rejectsWith,
  cli,
  quatArgs,
  normalize,
  multiply,
  angleBetween,
  assertSameRotation,
};
