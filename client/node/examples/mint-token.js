#!/usr/bin/env node
'use strict';
// Mints a rotsync bearer token with jose, as a game backend would.
//
//   node client/node/examples/mint-token.js --key backend.key --kid 2026-12 \
//       --sub alice --role player --rooms match-1 --own team-red --ttl 3600
//
// Prints the token (a compact JWS, EdDSA) on one line and nothing else.
// --key is the backend's Ed25519 private key: PEM, PKCS#8 (openssl genpkey
// -algorithm ed25519 -out backend.key) or a private JWK (rotsync token
// keygen --private); rotsyncd holds only the public key, in its JWK Set
// (--auth-keys), under the same kid. Needs jose (client/node's
// devDependency, 5.x: it runs on Node 18 and 20), not the rotsync client.
//
// The claims rotsyncd reads (docs/SECURITY.md, "Tokens"): iss, aud
// ('rotsync' unless the server's --auth-audience says otherwise), sub (the
// principal), role (backend, player or spectator), rooms (room ids, or
// '*'), own (owner labels besides sub), iat and exp (exp - iat at most the
// server's --auth-max-ttl, 24 h by default), and the kid header.

const fs = require('node:fs');
const { parseArgs } = require('node:util');
const jose = require('jose');

const USAGE = 'usage: mint-token.js --key FILE [--kid KID] --sub SUB [--role backend|player|spectator] '
  + '[--rooms A,B|*] [--own L1,L2] [--ttl SECONDS] [--iss ISS] [--aud AUD]';

function fail(message) {
  process.stderr.write(`mint-token.js: ${message}\n${USAGE}\n`);
  process.exit(2);
}

/** {key, kid} from a PEM (PKCS#8) or a private JWK file. */
async function loadPrivateKey(file) {
  const text = fs.readFileSync(file, 'utf8');
  if (text.trimStart().startsWith('{')) {
    const jwk = JSON.parse(text);
    if (jwk.kty !== 'OKP' || jwk.crv !== 'Ed25519' || !jwk.d) {
      fail(`${file}: not a private Ed25519 JWK (kty OKP, crv Ed25519, d)`);
    }
    return { key: await jose.importJWK(jwk, 'EdDSA'), kid: jwk.kid };
  }
  return { key: await jose.importPKCS8(text, 'EdDSA'), kid: undefined };
}

async function main() {
  let values;
  try {
    ({ values } = parseArgs({
      options: {
        key: { type: 'string' },
        kid: { type: 'string' },
        iss: { type: 'string', default: 'game-backend' },
        aud: { type: 'string', default: 'rotsync' },
        sub: { type: 'string' },
        role: { type: 'string', default: 'player' },
        rooms: { type: 'string', default: '' },
        own: { type: 'string', default: '' },
        ttl: { type: 'string', default: '3600' },
      },
    }));
  } catch (err) {
    fail(err.message);
  }
  if (!values.key || !values.sub) fail('--key and --sub are required');
  if (!['backend', 'player', 'spectator'].includes(values.role)) fail(`--role ${values.role}?`);
  const ttl = Number(values.ttl);
  if (!Number.isInteger(ttl) || ttl <= 0) fail('--ttl must be a whole number of seconds');

  const { key, kid: jwkKid } = await loadPrivateKey(values.key);
  const kid = values.kid || jwkKid;
  if (!kid) fail('--kid is needed (the key file names none)');

  const claims = { role: values.role };
  if (values.rooms) claims.rooms = values.rooms === '*' ? '*' : values.rooms.split(',');
  if (values.own) claims.own = values.own.split(',');
  const now = Math.floor(Date.now() / 1000);
  const token = await new jose.SignJWT(claims)
    .setProtectedHeader({ alg: 'EdDSA', kid })
    .setIssuer(values.iss)
    .setAudience(values.aud)
    .setSubject(values.sub)
    .setIssuedAt(now)
    .setExpirationTime(now + ttl)
    .sign(key);
  process.stdout.write(`${token}\n`);
}

main().catch((err) => {
  process.stderr.write(`mint-token.js: ${err.message}\n`);
  process.exit(1);
});
