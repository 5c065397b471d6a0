"""Test-time credentials for the Python client's tests: Ed25519 keys
(python3-cryptography), tokens signed by an ordinary JWT library
(python3-jwt), the JWK Set rotsyncd reads, and certificates from the
openssl command line. Everything is made at test time in a temporary
directory; nothing secret is checked in.
"""
import base64
import json
import os
import subprocess
import time

import jwt
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey


def b64url(data):
    return base64.urlsafe_b64encode(data).rstrip(b"=").decode()


class Ed25519Key:
    """A game backend's signing key; rotsyncd gets only public_jwk()."""

    def __init__(self, kid):
        self.kid = kid
        self.private = Ed25519PrivateKey.generate()

    def private_pem(self):
        return self.private.private_bytes(serialization.Encoding.PEM,
                                          serialization.PrivateFormat.PKCS8,
                                          serialization.NoEncryption())

    def private_jwk(self):
        """The private JWK (with d), as `rotsync token keygen --private` writes one."""
        raw = self.private.private_bytes(serialization.Encoding.Raw,
                                         serialization.PrivateFormat.Raw,
                                         serialization.NoEncryption())
        return {**self.public_jwk(), "d": b64url(raw)}

    def public_jwk(self):
        raw = self.private.public_key().public_bytes(serialization.Encoding.Raw,
                                                     serialization.PublicFormat.Raw)
        return {"kty": "OKP", "crv": "Ed25519", "x": b64url(raw), "kid": self.kid,
                "alg": "EdDSA"}

    def mint(self, sub="alice", role="player", rooms=None, own=None, ttl=600, iat=None,
             iss="test-backend", aud="rotsync"):
        now = int(time.time()) if iat is None else iat
        claims = {"iss": iss, "aud": aud, "sub": sub, "role": role, "iat": now,
                  "exp": now + ttl}
        if rooms is not None:
            claims["rooms"] = rooms
        if own is not None:
            claims["own"] = own
        return jwt.encode(claims, self.private, algorithm="EdDSA", headers={"kid": self.kid})


def write_jwks(path, *keys):
    """The key file rotsyncd reads (--auth-keys): public keys only."""
    with open(path, "w") as f:
        json.dump({"keys": [k.public_jwk() for k in keys]}, f)
    os.chmod(path, 0o644)
    return path


def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


class Pki:
    """A test CA (P-256, two days) and certificates it issues:
    server() for localhost and 127.0.0.1, client(name) with CN and SAN
    `name`. Paths of PEM files in `directory`."""

    def __init__(self, directory, name="test-ca"):
        self.dir = directory
        self.ca_cert = os.path.join(directory, f"{name}.pem")
        self.ca_key = os.path.join(directory, f"{name}.key")
        _openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256",
                 "-nodes", "-days", "2", "-subj", f"/CN={name}", "-keyout", self.ca_key,
                 "-out", self.ca_cert, cwd=directory)

    def _issue(self, stem, cn, san, usage):
        key, csr, cert = (os.path.join(self.dir, f"{stem}.{ext}") for ext in ("key", "csr", "pem"))
        ext = os.path.join(self.dir, f"{stem}.ext")
        with open(ext, "w") as f:
            f.write(f"subjectAltName={san}\nextendedKeyUsage={usage}\n"
                    "basicConstraints=critical,CA:FALSE\n")
        _openssl("req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
                 "-subj", f"/CN={cn}", "-keyout", key, "-out", csr, cwd=self.dir)
        _openssl("x509", "-req", "-in", csr, "-CA", self.ca_cert, "-CAkey", self.ca_key,
                 "-CAcreateserial", "-days", "2", "-extfile", ext, "-out", cert, cwd=self.dir)
        return cert, key

    def server(self):
        """(certificate, key) for localhost and 127.0.0.1."""
        return self._issue("server", "localhost", "DNS:localhost,IP:127.0.0.1", "serverAuth")

    def client(self, name):
        """(certificate, key) of a client named `name` (CN and SAN)."""
        return self._issue(f"client-{name}", name, f"DNS:{name}", "clientAuth")


def read(path):
    with open(path, "rb") as f:
        return f.read()
