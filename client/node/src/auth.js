'use strict';
// Credentials: bearer tokens (call metadata), TLS material, and the rule
// that a token is never sent in clear beyond this machine.
//
// A token is a string (a compact JWS) or a function returning one, or a
// Promise of one; the function is called for every call and every stream
// start, so it can hand out a fresh token when the old one nears its exp.
// Nothing here logs, prints or puts a token into an error message.

const fs = require('node:fs');
const net = require('node:net');
const grpc = require('@grpc/grpc-js');

/**
 * A token would go in clear (no TLS) to an address beyond loopback. Thrown
 * by the RotsyncClient constructor, before anything connects. Use TLS
 * (rootCert, or tls: true for the system's roots), or pass
 * allowPlaintextToken: true when the path is private anyway (a
 * TLS-terminating proxy on the same host, a sidecar).
 */
class PlaintextTokenError extends Error {
  constructor(address) {
    super(`refusing to send a bearer token without TLS to ${JSON.stringify(address)}, which is `
      + 'not a loopback address: give rootCert (or tls: true) for TLS, or allowPlaintextToken: '
      + 'true if the connection is private all the same (a TLS-terminating proxy on this host)');
    this.name = 'PlaintextTokenError';
    this.code = 'ERR_ROTSYNC_PLAINTEXT_TOKEN';
  }
}

/** The token as a string, whitespace around it removed; throws (never showing it) otherwise. */
function checkToken(value) {
  if (Buffer.isBuffer(value)) value = value.toString('latin1');
  if (typeof value !== 'string') {
    throw new TypeError(`a token must be a string, not ${value === null ? 'null' : typeof value}`);
  }
  const token = value.trim();
  if (token === '') throw new TypeError('the token is empty');
  if (token.slice(0, 7).toLowerCase() === 'bearer ') {
    throw new TypeError("pass the token without the 'Bearer ' prefix (the client adds it)");
  }
  if (!/^[\x21-\x7e]+$/.test(token)) {
    throw new TypeError('the token holds a character that is not visible ASCII '
      + '(a compact JWS is base64url and dots)');
  }
  return token;
}

/** undefined, or a function returning the token (or a Promise of it) for the next call. */
function tokenSource(token) {
  if (token === undefined || token === null) return undefined;
  if (typeof token === 'function') return token;
  const fixed = checkToken(token);
  return () => fixed;
}

function isThenable(value) {
  return value !== null && (typeof value === 'object' || typeof value === 'function')
    && typeof value.then === 'function';
}

function bearerMetadata(token) {
  const metadata = new grpc.Metadata();
  metadata.set('authorization', `Bearer ${checkToken(token)}`);
  return metadata;
}

/**
 * The metadata of one call: a grpc.Metadata (empty without a token), or a
 * Promise of one when the token function returns a Promise. Throws what the
 * token function throws.
 */
function callMetadata(source) {
  if (!source) return new grpc.Metadata();
  const value = source();
  return isThenable(value) ? Promise.resolve(value).then(bearerMetadata) : bearerMetadata(value);
}

/**
 * A call interceptor that starts the call once `metadataPromise` resolves,
 * with its metadata added (messages and the half-close wait; grpc-js
 * buffers them). If it rejects, the call ends without being sent, with
 * UNAUTHENTICATED, "the token function failed: ..." and the error as
 * status.cause.
 */
function awaitingMetadata(metadataPromise) {
  return (options, nextCall) => {
    const call = nextCall(options);
    let waiting = true;
    let startListener = null;
    const end = (status) => {
      waiting = false;
      call.cancelWithStatus(status.code, status.details); // releases the unstarted call
      if (startListener) startListener.onReceiveStatus(status);
    };
    return new grpc.InterceptingCall(call, {
      start(metadata, listener, next) {
        startListener = listener;
        metadataPromise.then((extra) => {
          if (!waiting) return;
          waiting = false;
          metadata.merge(extra);
          next(metadata, listener);
        }, (err) => {
          if (!waiting) return;
          const status = {
            code: grpc.status.UNAUTHENTICATED,
            details: `the token function failed: ${err && err.message}`,
            metadata: new grpc.Metadata(),
          };
          Object.defineProperty(status, 'cause', { value: err, enumerable: false });
          end(status);
        });
      },
      cancel(next) {
        if (waiting) {
          end({ code: grpc.status.CANCELLED, details: 'Cancelled on client', metadata: new grpc.Metadata() });
          return;
        }
        next();
      },
    });
  };
}

const LOOPBACK = new net.BlockList();
LOOPBACK.addSubnet('127.0.0.0', 8, 'ipv4');
LOOPBACK.addAddress('::1', 'ipv6'); // ::ffff:127.x.y.z is matched by the IPv4 rule

function loopbackHostPort(text, names = true) {
  let host;
  if (text.startsWith('[')) {
    const end = text.indexOf(']');
    if (end < 0) return false;
    host = text.slice(1, end);
  } else if (text.split(':').length === 2) {
    host = text.slice(0, text.lastIndexOf(':'));
  } else {
    host = text; // no port, or a bare IPv6 address
  }
  host = host.split('%')[0].replace(/\.$/, '').toLowerCase(); // zone id, a trailing dot
  if (host === 'localhost') return names;
  const family = net.isIP(host);
  if (family === 0) return false; // a name: not resolved here, so not known to be loopback
  return LOOPBACK.check(host, family === 4 ? 'ipv4' : 'ipv6');
}

/**
 * True when a gRPC target only reaches this machine: a loopback address
 * (127.0.0.0/8, ::1, ::ffff:127.x), localhost, or a Unix socket; in the
 * forms HOST:PORT, dns:[//AUTHORITY/]HOST:PORT, ipv4:/ipv6:ADDR:PORT[,...],
 * unix:PATH. Names are not resolved: any other name is not loopback.
 */
function isLoopbackTarget(target) {
  const t = String(target ?? '').trim();
  const lower = t.toLowerCase();
  if (lower.startsWith('unix:') || lower.startsWith('unix-abstract:')) return true;
  for (const scheme of ['ipv4:', 'ipv6:']) {
    if (lower.startsWith(scheme)) {
      const addresses = t.slice(scheme.length).split(',');
      return addresses.every((a) => loopbackHostPort(a));
    }
  }
  for (const scheme of ['dns:', 'passthrough:']) {
    if (lower.startsWith(scheme)) {
      let rest = t.slice(scheme.length);
      let authority = '';
      if (rest.startsWith('//')) { // dns://AUTHORITY/HOST:PORT
        const slash = rest.indexOf('/', 2);
        if (slash < 0) return false;
        authority = rest.slice(2, slash);
        rest = rest.slice(slash + 1);
      }
      // A DNS server of the caller's choosing may say what it likes of
      // "localhost": with one, only a literal address counts.
      return loopbackHostPort(rest, authority === '');
    }
  }
  if (t.includes('://')) return false; // a scheme not known here
  return loopbackHostPort(t);
}

/**
 * Reads PEM files into RotsyncClient options:
 *   new RotsyncClient(addr, { ...tlsFiles({ rootCert: 'ca.pem' }), token })
 *   new RotsyncClient(addr, tlsFiles({ rootCert: 'ca.pem', privateKey: 'backend.key', certChain: 'backend.pem' }))
 * Each path may be omitted; the result has Buffers and tls: true (so that
 * no rootCert means the system's roots).
 */
function tlsFiles({ rootCert, privateKey, certChain } = {}) {
  const read = (file) => (file === undefined || file === null ? undefined : fs.readFileSync(file));
  return {
    rootCert: read(rootCert), privateKey: read(privateKey), certChain: read(certChain), tls: true,
  };
}

module.exports = {
  PlaintextTokenError,
  checkToken,
  tokenSource,
  callMetadata,
  awaitingMetadata,
  isThenable,
  isLoopbackTarget,
  tlsFiles,
};
