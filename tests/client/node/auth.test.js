'use strict';
// The Node.js client's bearer tokens against real rotsyncd processes.
// Tokens are signed at test time by jose with a fresh Ed25519 key; rotsyncd
// reads its public JWK Set (--auth-keys). Covered: a token's role decides
// (a player is refused CreateRoom, a backend may); no token is
// UNAUTHENTICATED with the server's message; the token function is asked
// again for every call and stream start (strings and Promises); a token is
// refused, before anything connects, on plaintext to an address beyond
// loopback unless the caller opts in; a Sync stream outlives its first
// token by refreshToken() while one not refreshed ends UNAUTHENTICATED.

const assert = require('node:assert/strict');
const path = require('node:path');
const { createRequire } = require('node:module');
const { describe, it, before, after } = require('node:test');
const {
  client: { RotsyncClient, RotsyncError, PlaintextTokenError, Target, FrameKind, Status, isLoopbackTarget },
  startServer, unique, nextFrame, streamError, rejectsWith, assertRotsyncError, withDeadline, WAIT_MS,
} = require('./fixture');
const { tempDir, ed25519Key, writeJwks, CLIENT_DIR } = require('./trust');

const grpc = createRequire(path.join(CLIENT_DIR, 'package.json'))('@grpc/grpc-js');

/** Clients made by a test, closed after the file. */
const clients = [];
function client(address, options) {
  const c = new RotsyncClient(address, options);
  clients.push(c);
  return c;
}
after(async () => Promise.all(clients.map((c) => c.close())));

describe('bearer tokens', () => {
  let server;
  let key;
  let backendToken;
  before(async () => {
    const dir = tempDir('rotsync-node-auth-');
    key = await ed25519Key('node-test-1');
    server = await startServer(['--auth-keys', writeJwks(path.join(dir, 'keys.jwks'), key)]);
    backendToken = await key.mint({ sub: 'match-server', role: 'backend' });
  });
  after(async () => { if (server) await server.stop(); });

  it('a backend token may create rooms; a player is refused CreateRoom and reads its rooms', async () => {
    const backend = client(server.address, { token: backendToken });
    const roomId = unique('room');
    assert.equal((await backend.createRoom({ roomId })).roomId, roomId);
    await backend.createObject(roomId, { objectId: 'mine', owner: 'alice', maxSpeedRadPerS: 1 });
    await backend.createObject(roomId, { objectId: 'theirs', owner: 'bob', maxSpeedRadPerS: 1 });
    const stream = backend.subscribe(roomId);
    assert.equal((await nextFrame(stream)).kind, FrameKind.SNAPSHOT);
    stream.cancel();

    const player = client(server.address, { token: await key.mint({ sub: 'alice', rooms: [roomId] }) });
    await rejectsWith(player.createRoom({ roomId: unique('room') }), 'PERMISSION_DENIED',
      ["player 'alice' may not call CreateRoom"]);
    assert.equal((await player.getRoom(roomId)).roomId, roomId);
    await player.setTarget(roomId, 'mine', Target.axisAngle([1, 0, 0], 0.2));
    await rejectsWith(player.setTarget(roomId, 'theirs', Target.axisAngle([1, 0, 0], 0.2)),
      'PERMISSION_DENIED', ["'theirs'"]);
    await rejectsWith(player.getRoom(unique('elsewhere')), 'PERMISSION_DENIED',
      ["not in its token's rooms"]);
  });

  it('no token is UNAUTHENTICATED with the server\'s message', async () => {
    const anonymous = client(server.address);
    const err = await rejectsWith(anonymous.listRoomsPage(), 'UNAUTHENTICATED',
      ['the call carries no credentials', 'authorization: Bearer']);
    assert.equal(err.code, Status.UNAUTHENTICATED);
    assertRotsyncError(await streamError(anonymous.subscribe('any')), 'UNAUTHENTICATED',
      ['no credentials']);
    assert.equal(await anonymous.health(), 'SERVING'); // health needs no credentials
  });

  it('a forged token is UNAUTHENTICATED, and not echoed', async () => {
    const forger = await ed25519Key(key.kid); // the same kid, another key
    const forged = await forger.mint({ sub: 'match-server', role: 'backend' });
    const err = await rejectsWith(client(server.address, { token: forged }).createRoom(unique('room')),
      'UNAUTHENTICATED', ['signature']);
    assert.ok(!err.message.includes(forged.split('.')[2]), err.message);
  });

  it('the token function is asked again for every call and stream start', async () => {
    const roomId = unique('room');
    const now = Math.floor(Date.now() / 1000);
    const tokens = [
      await key.mint({ sub: 'match-server', role: 'player' }), // refused CreateRoom
      await key.mint({ sub: 'match-server', role: 'backend', iat: now - 120, ttl: 60 }), // expired
      backendToken,
    ];
    let asked = 0;
    const c = client(server.address, { token: () => tokens[Math.min(asked++, tokens.length - 1)] });
    assert.equal(asked, 0); // not at construction
    await rejectsWith(c.createRoom({ roomId }), 'PERMISSION_DENIED');
    await rejectsWith(c.createRoom({ roomId }), 'UNAUTHENTICATED', ['expired']);
    assert.equal((await c.createRoom({ roomId })).roomId, roomId); // the fresh token
    assert.equal(asked, 3);
    const frames = c.subscribe(roomId);
    assert.equal(asked, 4); // a stream asks once, at its start
    assert.equal((await nextFrame(frames)).kind, FrameKind.SNAPSHOT);
    frames.cancel();
    const sync = c.sync(roomId);
    assert.equal(asked, 5);
    assert.equal((await nextFrame(sync)).kind, FrameKind.SNAPSHOT);
    await sync.close();
    const pusher = c.pushTargets(roomId);
    assert.equal(asked, 6);
    assert.equal(await pusher.close(), 0);
  });

  it('an async token function: awaited for unary calls and streams alike', async () => {
    const roomId = unique('room');
    let asked = 0;
    const c = client(server.address, {
      token: async () => { asked += 1; await new Promise((r) => setImmediate(r)); return backendToken; },
    });
    assert.equal((await c.createRoom({ roomId })).roomId, roomId);
    await c.createObject(roomId, { objectId: 'o', maxSpeedRadPerS: 3 });
    // The stream is returned at once; its call starts when the token comes,
    // with the messages written before then.
    const sync = c.sync(roomId);
    const sent = sync.send([{ objectId: 'o', target: Target.axisAngle([0, 1, 0], 0.5) }]);
    assert.equal((await nextFrame(sync)).kind, FrameKind.SNAPSHOT);
    await sent;
    const pusher = c.pushTargets(roomId);
    await pusher.send([{ objectId: 'o', target: Target.axisAngle([0, 1, 0], 0.6) }]);
    assert.equal(await pusher.close(), 1);
    await sync.close();
    assert.equal(asked, 4);
    // Cancelled while its token is on the way: ends, never started.
    let release;
    const slow = client(server.address, { token: () => new Promise((r) => { release = r; }) });
    const pending = slow.subscribe(roomId);
    pending.cancel();
    assert.deepEqual(await withDeadline(pending.next(), WAIT_MS, 'the end'), { value: undefined, done: true });
    assert.equal((await withDeadline(pending.status(), WAIT_MS, 'the status')).code, Status.CANCELLED);
    release(backendToken);
  });

  it('a failing token function fails the call with its error, never sending it', async () => {
    const oops = new Error('vault unreachable');
    const throwing = client(server.address, { token: () => { throw oops; } });
    await assert.rejects(throwing.getRoom('r'), (e) => e === oops);
    assert.throws(() => throwing.subscribe('r'), (e) => e === oops);
    const rejecting = client(server.address, { token: async () => { throw oops; } });
    await assert.rejects(rejecting.getRoom('r'), (e) => e === oops);
    const err = assertRotsyncError(await streamError(rejecting.subscribe('r')), 'UNAUTHENTICATED',
      ['the token function failed: vault unreachable']);
    assert.equal(err.cause, oops);
    const pusher = rejecting.pushTargets('r');
    await assert.rejects(pusher.close(), (e) => e instanceof RotsyncError && e.cause === oops
      && e.codeName === 'UNAUTHENTICATED');
    for (const bad of ['', 'Bearer abc', 42, 'a b']) {
      await assert.rejects(client(server.address, { token: () => bad }).getRoom('r'), TypeError);
    }
    assert.throws(() => new RotsyncClient(server.address, { token: '' }), TypeError);
  });

  it('plaintext beyond loopback only when opted in', async () => {
    // The channel reaches the test's server on loopback; the address the
    // client is given decides. Nothing goes anywhere else.
    const channel = () => new grpc.Channel(server.address, grpc.credentials.createInsecure(), {});
    const elsewhere = 'rotsync.example:50051';
    assert.throws(() => new RotsyncClient(elsewhere, {
      token: backendToken, channelOptions: { channelOverride: channel() },
    }), PlaintextTokenError);
    assert.throws(() => RotsyncClient.fromCredentials(elsewhere, grpc.credentials.createInsecure(), {
      token: backendToken,
    }), PlaintextTokenError);
    const c = client(elsewhere, {
      token: backendToken, allowPlaintextToken: true, channelOptions: { channelOverride: channel() },
    });
    const roomId = unique('room');
    assert.equal((await c.createRoom({ roomId })).roomId, roomId);
    // Credentials of your own over loopback take a token.
    const own = RotsyncClient.fromCredentials(server.address, grpc.credentials.createInsecure(),
      { token: backendToken });
    clients.push(own);
    assert.equal(own.tls, false);
    assert.equal((await own.getRoom(roomId)).roomId, roomId);
  });
});

describe('the plaintext refusal (no server)', () => {
  const TOKEN = 'eyJhbGciOiJFZERTQSJ9.eyJzdWIiOiJhbGljZSJ9.c2lnbmF0dXJl';

  it('a token in clear beyond loopback is refused before connecting', () => {
    let asked = 0;
    for (const address of ['10.1.2.3:50051', 'rotsync.example:50051', '[2001:db8::1]:50051',
      '0.0.0.0:50051', 'dns:///rotsync.example:443', 'dns://10.0.0.53/localhost:50051',
      'ipv4:127.0.0.1:1,10.1.2.3:1', '[::ffff:10.1.2.3]:50051', 'localhost.example:1']) {
      for (const token of [TOKEN, () => { asked += 1; return TOKEN; }, async () => TOKEN]) {
        assert.throws(() => new RotsyncClient(address, { token }), (e) => {
          assert.ok(e instanceof PlaintextTokenError && e instanceof Error, address);
          assert.equal(e.code, 'ERR_ROTSYNC_PLAINTEXT_TOKEN');
          assert.ok(e.message.includes('allowPlaintextToken'), e.message);
          assert.ok(!e.message.includes(TOKEN), e.message);
          return true;
        });
      }
    }
    assert.equal(asked, 0, 'the token function was asked before the refusal');
  });

  it('loopback and Unix sockets take a token in clear; TLS anywhere', async () => {
    for (const address of ['127.0.0.1:50051', '127.4.5.6:1', 'localhost:50051', '[::1]:50051',
      'ipv4:127.0.0.1:1,127.0.0.2:2', 'dns:///localhost:50051', 'unix:/tmp/rotsync.sock',
      '[::ffff:127.0.0.1]:1']) {
      assert.ok(isLoopbackTarget(address), address);
      await new RotsyncClient(address, { token: TOKEN }).close(); // connects to nothing
    }
    assert.ok(isLoopbackTarget('LOCALHOST.:1'));
    const tls = new RotsyncClient('rotsync.example:443', { tls: true, token: TOKEN });
    assert.equal(tls.tls, true);
    await tls.close(); // made no call: nothing resolved or connected
    const own = RotsyncClient.fromCredentials('rotsync.example:443', grpc.credentials.createSsl(),
      { token: TOKEN });
    assert.equal(own.tls, true);
    await own.close();
  });

  it('TLS options are checked', () => {
    assert.throws(() => new RotsyncClient('127.0.0.1:1', { privateKey: 'k' }), /both privateKey and certChain/);
    assert.throws(() => new RotsyncClient('127.0.0.1:1', { rootCert: 'x', tls: false }), TypeError);
    assert.throws(() => new RotsyncClient('127.0.0.1:1', {
      rootCert: 'x', credentials: grpc.credentials.createInsecure(),
    }), /not both/);
    assert.throws(() => new RotsyncClient('127.0.0.1:1', { rootCert: 42 }), TypeError);
  });
});

describe('Sync refreshToken (--auth-leeway 0s: a stream ends at its token\'s exp)', () => {
  const TTL = 4; // seconds: the first token's life
  let server;
  let key;
  before(async () => {
    const dir = tempDir('rotsync-node-sync-');
    key = await ed25519Key('node-sync-1');
    server = await startServer(['--auth-keys', writeJwks(path.join(dir, 'keys.jwks'), key),
      '--auth-leeway', '0s']);
  });
  after(async () => { if (server) await server.stop(); });

  const serverSeconds = (frame) => frame.serverTime.seconds + frame.serverTime.nanos / 1e9;

  it('keeps a refreshed stream past exp; one not refreshed ends UNAUTHENTICATED', async () => {
    const backend = client(server.address, { token: await key.mint({ sub: 'match-server', role: 'backend' }) });
    const roomId = unique('sync');
    await backend.createRoom({ roomId, tickHz: 30 });
    await backend.createObject(roomId, { objectId: 'ship', owner: 'alice', maxSpeedRadPerS: 30 });
    const iat = Math.floor(Date.now() / 1000);
    const exp = iat + TTL;
    const short = await key.mint({ sub: 'alice', rooms: [roomId], iat, ttl: TTL });
    const fresh = await key.mint({ sub: 'alice', rooms: [roomId], iat, ttl: 600 });
    // a: refreshed with a string; c: by asking the client's (async) token
    // function again; b: not refreshed.
    let asked = 0;
    const a = client(server.address, { token: short }).sync(roomId);
    const b = client(server.address, { token: short }).sync(roomId);
    const c = client(server.address, { token: async () => (++asked === 1 ? short : fresh) }).sync(roomId);
    for (const s of [a, b, c]) assert.equal((await nextFrame(s)).kind, FrameKind.SNAPSHOT);
    await a.refreshToken(fresh);
    await c.refreshToken();
    assert.equal(asked, 2);

    const err = assertRotsyncError(await streamError(b, (TTL + 10) * 1000, 100000), 'UNAUTHENTICATED',
      ['expired', 'bearer_token']);
    assert.ok(Date.now() / 1000 >= exp - 1, 'ended by the expiry, not before');
    await assert.rejects(b.close(), (e) => e.details === err.details);

    for (const s of [a, c]) {
      // Frames stamped after exp: the stream outlived its first token...
      let frame;
      const deadline = Date.now() + (TTL + 10) * 1000;
      do {
        frame = await nextFrame(s, Math.max(1, deadline - Date.now()));
      } while (serverSeconds(frame) <= exp + 1);
    }
    // ...and still takes the player's targets.
    await a.send([{ objectId: 'ship', target: Target.axisAngle([0, 1, 0], 1) }]);
    let moved = false;
    for (let i = 0; i < 300 && !moved; i += 1) {
      moved = (await nextFrame(c)).objects.some((o) => o.objectId === 'ship');
    }
    assert.ok(moved, 'the target sent after exp did not move the ship');
    await withDeadline(a.close(), WAIT_MS, 'a to end with OK');
    await withDeadline(c.close(), WAIT_MS, 'c to end with OK');
  });

  it('a fresh token for another principal ends the stream', async () => {
    const backend = client(server.address, { token: await key.mint({ sub: 'match-server', role: 'backend' }) });
    const roomId = unique('sync');
    await backend.createRoom({ roomId });
    const s = client(server.address, { token: await key.mint({ sub: 'alice', rooms: [roomId] }) }).sync(roomId);
    assert.equal((await nextFrame(s)).kind, FrameKind.SNAPSHOT);
    await s.refreshToken(await key.mint({ sub: 'mallory', rooms: [roomId] }));
    assertRotsyncError(await streamError(s), 'PERMISSION_DENIED',
      ['message 1: bearer_token', 'must be for the principal that opened it']);
    await assert.rejects(s.refreshToken('a.b.c'), RotsyncError); // the stream has ended
    const noToken = client(server.address).sync(roomId);
    await assert.rejects(noToken.refreshToken(), /no token given/);
    await assert.rejects(noToken.refreshToken(() => ''), TypeError);
    noToken.cancel();
  });
});
