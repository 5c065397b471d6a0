"""Test-time keys and tokens, made with Debian's python3-jwt and
python3-cryptography (an ordinary JWT library, not rotsync's own code), and
the JWK Set file rotsyncd reads (--auth-keys).

Keys are generated at test time; nothing secret is checked in.
"""
import base64
import json
import os
import secrets
import time

import jwt
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey


def b64url(data):
    return base64.urlsafe_b64encode(data).rstrip(b"=").decode()


class Ed25519Key:
    """An EdDSA signing key; rotsyncd holds only its public half."""

    alg = "EdDSA"

    def __init__(self, kid):
        self.kid = kid
        self.private = Ed25519PrivateKey.generate()
        self.public_raw = self.private.public_key().public_bytes(
            serialization.Encoding.Raw, serialization.PublicFormat.Raw)

    def public_jwk(self):
        return {"kty": "OKP", "crv": "Ed25519", "x": b64url(self.public_raw),
                "kid": self.kid, "alg": "EdDSA", "use": "sig"}

    def sign(self, claims, headers=None):
        h = {"kid": self.kid}
        h.update(headers or {})
        return jwt.encode(claims, self.private, algorithm="EdDSA", headers=h)


class HmacKey:
    """An HS256 shared secret (rotsyncd holds the secret too)."""

    alg = "HS256"

    def __init__(self, kid, secret=None):
        self.kid = kid
        self.secret = secret or secrets.token_bytes(32)

    def public_jwk(self):
        return {"kty": "oct", "k": b64url(self.secret), "kid": self.kid, "alg": "HS256"}

    def sign(self, claims, headers=None):
        h = {"kid": self.kid}
        h.update(headers or {})
        return jwt.encode(claims, self.secret, algorithm="HS256", headers=h)


def write_jwks(path, *keys, mode=0o600):
    """Writes the key set rotsyncd reads, atomically (rename), with `mode`."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump({"keys": [k.public_jwk() for k in keys]}, f)
    os.chmod(tmp, mode)
    os.replace(tmp, path)


def claims(sub="alice", role="player", rooms=None, own=None, ttl=600, iat=None, nbf=None,
           iss="test-backend", aud="rotsync", **extra):
    """The claims rotsyncd reads; `rooms` a list or "*"; times in unix seconds."""
    now = int(time.time())
    c = {"iss": iss, "aud": aud, "sub": sub, "iat": now if iat is None else iat}
    c["exp"] = c["iat"] + ttl
    if role is not None:
        c["role"] = role
    if rooms is not None:
        c["rooms"] = rooms
    if own is not None:
        c["own"] = own
    if nbf is not None:
        c["nbf"] = nbf
    c.update(extra)
    return c


def mint(key, **kw):
    """A compact JWS signed by `key` with claims(**kw)."""
    return key.sign(claims(**kw))


def unsigned(claims_dict, headers):
    """header.payload. with no signature (for alg "none" attacks)."""
    h = b64url(json.dumps(headers).encode())
    p = b64url(json.dumps(claims_dict).encode())
    return f"{h}.{p}."


def tamper_payload(token, **changes):
    """The same header and signature over a payload with `changes`."""
    h, p, s = token.split(".")
    body = json.loads(base64.urlsafe_b64decode(p + "=" * (-len(p) % 4)))
    body.update(changes)
    return f"{h}.{b64url(json.dumps(body).encode())}.{s}"


def tamper_signature(token):
    """One bit of the signature flipped."""
    h, p, s = token.split(".")
    raw = bytearray(base64.urlsafe_b64decode(s + "=" * (-len(s) % 4)))
    raw[len(raw) // 2] ^= 0x01
    return f"{h}.{p}.{b64url(bytes(raw))}"


# --- forgeries (test_auth.py) ---

def public_pem(key):
    """The PEM (SubjectPublicKeyInfo) of an Ed25519Key's public half."""
    return key.private.public_key().public_bytes(
        serialization.Encoding.PEM, serialization.PublicFormat.SubjectPublicKeyInfo)


def hs256_by_hand(claims_dict, secret, headers):
    """An HS256 JWS computed here with hmac, for secrets python3-jwt refuses
    to use as HMAC keys (a PEM public key: the algorithm-confusion attack)."""
    import hashlib
    import hmac
    h = b64url(json.dumps(headers).encode())
    p = b64url(json.dumps(claims_dict).encode())
    mac = hmac.new(secret, f"{h}.{p}".encode(), hashlib.sha256).digest()
    return f"{h}.{p}.{b64url(mac)}"


def signed_by(unsigned_token, key):
    """`header.payload.` (e.g. from unsigned()) with a real Ed25519 signature
    of `header.payload` by `key`, whatever its header says."""
    h, p, _ = unsigned_token.split(".")
    return f"{h}.{p}.{b64url(key.private.sign(f'{h}.{p}'.encode()))}"


def secret_parts(token):
    """The token and its payload and signature segments (those of at least
    16 characters): what a log must never show."""
    parts = [token] + token.split(".")[1:]
    return [s for s in parts if len(s) >= 16]


def stop_without_leaks(server, sent, who):
    """Stops `server` (a rotsyncd.Rotsyncd) with SIGTERM and checks that it
    exited 0 and that its stderr shows no part of the tokens in `sent`
    (AssertionError naming `who` otherwise); kills it whatever happens."""
    try:
        code = server.terminate()
        log = server.stderr()
        if code != 0:
            raise AssertionError(f"{who}: rotsyncd exited {code}\n{log}")
        leaked = [s for t in sent for s in secret_parts(t) if s in log]
        if leaked:
            raise AssertionError(f"{who}: rotsyncd's stderr shows token material: {leaked}")
    finally:
        server.kill()
