'use strict';
// client/node/examples/mint-token.js run as a game backend would: its
// tokens (jose, EdDSA, from a PEM or a private JWK key file) are accepted
// by a real rotsyncd holding the public JWK Set, with the role they claim:
// a player is refused CreateRoom, a backend may.

const assert = require('node:assert/strict');
const { execFile } = require('node:child_process');
const fs = require('node:fs');
const path = require('node:path');
const { describe, it, before, after } = require('node:test');
const {
  client: { RotsyncClient, Target }, startServer, unique, rejectsWith, WAIT_MS,
} = require('./fixture');
const { jose, tempDir, ed25519Key, writeJwks, CLIENT_DIR } = require('./trust');

const EXAMPLE = path.join(CLIENT_DIR, 'examples', 'mint-token.js');

/** Runs the example; resolves with its one line of output, the token. */
function mint(args) {
  return new Promise((resolve, reject) => {
    execFile(process.execPath, [EXAMPLE, ...args], { timeout: WAIT_MS }, (err, stdout, stderr) => {
      if (err) return reject(new Error(`mint-token.js ${args.join(' ')}: ${err.message}\n${stderr}`));
      const lines = stdout.split('\n').filter((l) => l !== '');
      assert.equal(lines.length, 1, `the token, and nothing else: ${stdout}`);
      return resolve(lines[0]);
    });
  });
}

describe('examples/mint-token.js', () => {
  const clients = [];
  let server;
  let key;
  let pemFile;
  let jwkFile;
  before(async () => {
    const dir = tempDir('rotsync-node-mint-');
    key = await ed25519Key('2026-12');
    pemFile = path.join(dir, 'backend.key');
    fs.writeFileSync(pemFile, key.privatePem, { mode: 0o600 });
    jwkFile = path.join(dir, 'backend.jwk');
    fs.writeFileSync(jwkFile, JSON.stringify(key.privateJwk), { mode: 0o600 });
    server = await startServer(['--auth-keys', writeJwks(path.join(dir, 'keys.jwks'), key)]);
  });
  after(async () => {
    await Promise.all(clients.map((c) => c.close()));
    if (server) await server.stop();
  });
  const client = (token) => {
    const c = new RotsyncClient(server.address, { token });
    clients.push(c);
    return c;
  };

  it('a backend token may create rooms; a player token is refused CreateRoom', async () => {
    const roomId = unique('minted');
    const backend = client(await mint(['--key', pemFile, '--kid', key.kid, '--sub', 'matchmaker',
      '--role', 'backend', '--iss', 'game-backend', '--ttl', '600']));
    assert.equal((await backend.createRoom({ roomId })).roomId, roomId);
    await backend.createObject(roomId, { objectId: 'ship', owner: 'team-red', maxSpeedRadPerS: 1 });

    const player = client(await mint(['--key', pemFile, '--kid', key.kid, '--sub', 'alice',
      '--role', 'player', '--rooms', roomId, '--own', 'team-red']));
    await rejectsWith(player.createRoom({ roomId: unique('minted') }), 'PERMISSION_DENIED',
      ["player 'alice' may not call CreateRoom"]);
    assert.equal((await player.getRoom(roomId)).roomId, roomId);
    await player.setTarget(roomId, 'ship', Target.axisAngle([0, 0, 1], 0.3)); // owns team-red
  });

  it('signs the claims rotsync reads, with the kid header; a JWK key file names its kid', async () => {
    const roomId = unique('minted');
    const token = await mint(['--key', jwkFile, '--sub', 'bob', '--role', 'spectator',
      '--rooms', `${roomId},other`, '--ttl', '120']);
    assert.deepEqual(jose.decodeProtectedHeader(token), { alg: 'EdDSA', kid: key.kid });
    const claims = jose.decodeJwt(token);
    assert.deepEqual({ iss: claims.iss, aud: claims.aud, sub: claims.sub, role: claims.role, rooms: claims.rooms },
      { iss: 'game-backend', aud: 'rotsync', sub: 'bob', role: 'spectator', rooms: [roomId, 'other'] });
    assert.equal(claims.exp - claims.iat, 120);
    assert.ok(!('own' in claims));
    // Verified by jose with the public key, and by rotsyncd: a spectator reads.
    await jose.jwtVerify(token, await jose.importJWK(key.publicJwk, 'EdDSA'), { audience: 'rotsync' });
    const backend = client(await mint(['--key', jwkFile, '--sub', 'ops', '--role', 'backend']));
    await backend.createRoom({ roomId });
    const spectator = client(token);
    assert.equal((await spectator.getRoom(roomId)).roomId, roomId);
    await rejectsWith(spectator.createRoom({ roomId: unique('minted') }), 'PERMISSION_DENIED');
  });
});
