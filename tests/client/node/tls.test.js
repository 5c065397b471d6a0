'use strict';
// The Node.js client over TLS and mTLS against real rotsyncd processes.
// Certificates come from the openssl command line at test time: a CA
// (P-256, two days) issuing the server's certificate (localhost,
// 127.0.0.1) and the clients' (CN and SAN their name). Covered: TLS
// checked against a root CA (another CA's client is refused), a token over
// TLS, tlsFiles(), credentials of your own, and mTLS with a backend client
// certificate (--tls-client-auth require --auth-backend-principals): its
// name makes it a backend; a certificate not listed is PERMISSION_DENIED;
// none at all fails the handshake.

const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { createRequire } = require('node:module');
const { describe, it, before, after } = require('node:test');
const {
  client: { RotsyncClient, RotsyncError, Target, FrameKind, Status, tlsFiles },
  startServer, unique, nextFrame, rejectsWith, withDeadline, WAIT_MS,
} = require('./fixture');
const { tempDir, ed25519Key, writeJwks, Pki, CLIENT_DIR } = require('./trust');

const grpc = createRequire(path.join(CLIENT_DIR, 'package.json'))('@grpc/grpc-js');

// A refused handshake is retried by gRPC until the deadline: keep it short.
const REFUSED_TIMEOUT_MS = 3000;

const dir = tempDir('rotsync-node-tls-');
const pki = new Pki(dir);
const serverCert = pki.server();
const ca = fs.readFileSync(pki.caCert);

const clients = [];
function client(address, options) {
  const c = new RotsyncClient(address, options);
  clients.push(c);
  return c;
}
after(async () => Promise.all(clients.map((c) => c.close())));

const localhost = (server) => `localhost:${server.address.split(':').pop()}`;

/** The call must fail (a refused handshake): UNAVAILABLE, or the short deadline. */
async function refused(promise) {
  const err = await withDeadline(promise.then(() => null, (e) => e), WAIT_MS, 'the refusal');
  assert.ok(err instanceof RotsyncError, `not refused: ${err}`);
  assert.ok([Status.UNAVAILABLE, Status.DEADLINE_EXCEEDED].includes(err.code), err.message);
}

describe('TLS', () => {
  let server;
  let backendToken;
  before(async () => {
    const key = await ed25519Key('tls-1');
    server = await startServer(['--tls-cert', serverCert.cert, '--tls-key', serverCert.key,
      '--auth-keys', writeJwks(path.join(dir, 'keys.jwks'), key)]);
    backendToken = await key.mint({ sub: 'match-server', role: 'backend' });
  });
  after(async () => { if (server) await server.stop(); });

  it('a token over TLS, checked against the root CA', async () => {
    for (const address of [localhost(server), server.address]) {
      const c = client(address, { rootCert: ca, token: backendToken });
      assert.equal(c.tls, true);
      const roomId = unique('tls');
      assert.equal((await c.createRoom({ roomId })).roomId, roomId);
      const sync = c.sync(roomId);
      assert.equal((await nextFrame(sync)).kind, FrameKind.SNAPSHOT);
      await sync.close();
    }
    // PEM as a string works too.
    assert.equal(await client(server.address, { rootCert: ca.toString(), token: backendToken }).health(),
      'SERVING');
  });

  it('tlsFiles() reads the PEM files', async () => {
    const c = client(localhost(server), { ...tlsFiles({ rootCert: pki.caCert }), token: backendToken });
    const roomId = unique('files');
    assert.equal((await c.createRoom({ roomId })).roomId, roomId);
  });

  it('a server certificate from another CA is refused', async () => {
    const other = new Pki(fs.mkdtempSync(path.join(dir, 'other-')), 'other-ca');
    const c = client(server.address, {
      rootCert: fs.readFileSync(other.caCert), token: backendToken, timeoutMs: REFUSED_TIMEOUT_MS,
    });
    await refused(c.getRoom('any'));
  });

  it('plaintext to a TLS server fails', async () => {
    await refused(client(server.address, { token: backendToken, timeoutMs: REFUSED_TIMEOUT_MS }).getRoom('any'));
  });

  it('credentials of your own: grpc-js says they are TLS, so a token may go anywhere', async () => {
    const credentials = grpc.credentials.createSsl(ca);
    const c = RotsyncClient.fromCredentials(localhost(server), credentials, { token: backendToken });
    clients.push(c);
    assert.equal(c.tls, true);
    const roomId = unique('own');
    assert.equal((await c.createRoom({ roomId })).roomId, roomId);
  });
});

describe('mTLS', () => {
  const BACKEND = 'match-server-1';
  let server;
  let backendCert;
  let otherCert;
  before(async () => {
    server = await startServer(['--tls-cert', serverCert.cert, '--tls-key', serverCert.key,
      '--tls-client-ca', pki.caCert, '--tls-client-auth', 'require',
      '--auth-backend-principals', BACKEND]);
    backendCert = pki.client(BACKEND);
    otherCert = pki.client('player-7');
  });
  after(async () => { if (server) await server.stop(); });

  it('a backend certificate is a backend', async () => {
    const c = client(localhost(server), {
      rootCert: ca, privateKey: fs.readFileSync(backendCert.key), certChain: fs.readFileSync(backendCert.cert),
    });
    const roomId = unique('mtls');
    assert.equal((await c.createRoom({ roomId })).roomId, roomId);
    await c.createObject(roomId, { objectId: 'turret', maxSpeedRadPerS: 2 });
    await c.setTarget(roomId, 'turret', Target.euler('YXZ', 45, 0, 0, { degrees: true }));
    const frames = c.subscribe(roomId);
    assert.equal((await nextFrame(frames)).kind, FrameKind.SNAPSHOT);
    frames.cancel();
    const files = client(server.address,
      tlsFiles({ rootCert: pki.caCert, privateKey: backendCert.key, certChain: backendCert.cert }));
    assert.ok((await files.listRoomsPage()).rooms.some((r) => r.roomId === roomId));
  });

  it('a certificate not listed is PERMISSION_DENIED', async () => {
    const c = client(server.address, {
      rootCert: ca, privateKey: fs.readFileSync(otherCert.key), certChain: fs.readFileSync(otherCert.cert),
    });
    await rejectsWith(c.createRoom({ roomId: unique('mtls') }), 'PERMISSION_DENIED', ['player-7']);
  });

  it('no client certificate fails the handshake', async () => {
    await refused(client(server.address, { rootCert: ca, timeoutMs: REFUSED_TIMEOUT_MS })
      .createRoom({ roomId: unique('mtls') }));
  });
});
