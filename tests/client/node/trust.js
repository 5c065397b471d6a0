'use strict';
// Test-time credentials for the Node.js client's tests: Ed25519 keys and
// tokens from jose (client/node's devDependency, an ordinary JWT library),
// the JWK Set rotsyncd reads, and certificates from the openssl command
// line. Everything is made at test time in a temporary directory; nothing
// secret is checked in.

const { execFileSync } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { createRequire } = require('node:module');

const CLIENT_DIR = path.resolve(__dirname, '../../../client/node');
const jose = createRequire(path.join(CLIENT_DIR, 'package.json'))('jose');

/** A temporary directory, removed when the process exits. */
function tempDir(prefix) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  process.on('exit', () => fs.rmSync(dir, { recursive: true, force: true }));
  return dir;
}

/** A game backend's Ed25519 signing key; rotsyncd gets only publicJwk. */
async function ed25519Key(kid) {
  const { publicKey, privateKey } = await jose.generateKeyPair('EdDSA', { crv: 'Ed25519', extractable: true });
  const publicJwk = { ...(await jose.exportJWK(publicKey)), kid, alg: 'EdDSA' };
  return {
    kid,
    privateKey,
    publicJwk,
    privatePem: await jose.exportPKCS8(privateKey),
    privateJwk: { ...(await jose.exportJWK(privateKey)), kid, alg: 'EdDSA' },
    /** A token with rotsync's claims; iat and ttl in seconds. */
    mint({ sub = 'alice', role = 'player', rooms, own, ttl = 600, iat, iss = 'test-backend', aud = 'rotsync' } = {}) {
      const now = iat ?? Math.floor(Date.now() / 1000);
      const claims = { role };
      if (rooms !== undefined) claims.rooms = rooms;
      if (own !== undefined) claims.own = own;
      return new jose.SignJWT(claims)
        .setProtectedHeader({ alg: 'EdDSA', kid })
        .setIssuer(iss).setAudience(aud).setSubject(sub)
        .setIssuedAt(now).setExpirationTime(now + ttl)
        .sign(privateKey);
    },
  };
}

/** Writes the key file rotsyncd reads (--auth-keys): public keys only. */
function writeJwks(file, ...keys) {
  fs.writeFileSync(file, JSON.stringify({ keys: keys.map((k) => k.publicJwk) }), { mode: 0o644 });
  return file;
}

function openssl(args, cwd) {
  execFileSync('openssl', args, { cwd, stdio: ['ignore', 'ignore', 'pipe'], timeout: 60000 });
}

/**
 * A test CA (P-256, two days) and the certificates it issues: server()
 * for localhost and 127.0.0.1, client(name) with CN and SAN name. Paths of
 * PEM files in dir.
 */
class Pki {
  constructor(dir, name = 'test-ca') {
    this.dir = dir;
    this.caCert = path.join(dir, `${name}.pem`);
    this.caKey = path.join(dir, `${name}.key`);
    openssl(['req', '-x509', '-newkey', 'ec', '-pkeyopt', 'ec_paramgen_curve:P-256', '-nodes',
      '-days', '2', '-subj', `/CN=${name}`, '-keyout', this.caKey, '-out', this.caCert], dir);
  }

  _issue(stem, cn, san, usage) {
    const [key, csr, cert, ext] = ['key', 'csr', 'pem', 'ext'].map((e) => path.join(this.dir, `${stem}.${e}`));
    fs.writeFileSync(ext, `subjectAltName=${san}\nextendedKeyUsage=${usage}\n`
      + 'basicConstraints=critical,CA:FALSE\n');
    openssl(['req', '-new', '-newkey', 'ec', '-pkeyopt', 'ec_paramgen_curve:P-256', '-nodes',
      '-subj', `/CN=${cn}`, '-keyout', key, '-out', csr], this.dir);
    openssl(['x509', '-req', '-in', csr, '-CA', this.caCert, '-CAkey', this.caKey, '-CAcreateserial',
      '-days', '2', '-extfile', ext, '-out', cert], this.dir);
    return { cert, key };
  }

  /** {cert, key} for localhost and 127.0.0.1. */
  server() {
    return this._issue('server', 'localhost', 'DNS:localhost,IP:127.0.0.1', 'serverAuth');
  }

  /** {cert, key} of a client named name (CN and SAN). */
  client(name) {
    return this._issue(`client-${name}`, name, `DNS:${name}`, 'clientAuth');
  }
}

module.exports = { jose, tempDir, ed25519Key, writeJwks, Pki, CLIENT_DIR };
