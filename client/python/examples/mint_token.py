#!/usr/bin/python3
"""Mints a rotsync bearer token with python3-jwt, as a game backend would.

    client/python/examples/mint_token.py --key backend.key --kid 2026-12 \\
        --sub alice --role player --rooms match-1 --own team-red --ttl 3600

Prints the token (a compact JWS, EdDSA) on one line and nothing else.
--key is the backend's Ed25519 private key: PEM (openssl genpkey -algorithm
ed25519 -out backend.key) or a private JWK (rotsync token keygen
--private); rotsyncd holds only the public key, in its JWK Set
(--auth-keys), under the same kid. Needs only Debian's python3-jwt and
python3-cryptography; not the rotsync stubs.

The claims rotsyncd reads (docs/SECURITY.md, "Tokens"): iss, aud
("rotsync" unless the server's --auth-audience says otherwise), sub (the
principal), role (backend, player or spectator), rooms (room ids, or "*"),
own (owner labels besides sub), iat and exp (exp - iat at most the server's
--auth-max-ttl, 24 h by default), and the kid header.
"""
import argparse
import json
import sys
import time

import jwt
from cryptography.hazmat.primitives import serialization


def load_private_key(path):
    """(key, kid or None) from a PEM file or a private JWK file."""
    with open(path, "rb") as f:
        data = f.read()
    if data.lstrip().startswith(b"{"):
        jwk = json.loads(data)
        if jwk.get("kty") != "OKP" or jwk.get("crv") != "Ed25519" or "d" not in jwk:
            sys.exit(f"{path}: not a private Ed25519 JWK (kty OKP, crv Ed25519, d)")
        return jwt.algorithms.OKPAlgorithm.from_jwk(data.decode()), jwk.get("kid")
    return serialization.load_pem_private_key(data, password=None), None


def claims(args, now):
    c = {"iss": args.iss, "aud": args.aud, "sub": args.sub, "role": args.role,
         "iat": now, "exp": now + args.ttl}
    if args.rooms:
        c["rooms"] = "*" if args.rooms == "*" else args.rooms.split(",")
    if args.own:
        c["own"] = args.own.split(",")
    return c


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--key", required=True, help="Ed25519 private key: PEM or JWK file")
    parser.add_argument("--kid", help="key id in the header (default: the JWK's kid)")
    parser.add_argument("--iss", default="game-backend", help="issuer (default: game-backend)")
    parser.add_argument("--aud", default="rotsync", help="audience (default: rotsync)")
    parser.add_argument("--sub", required=True, help="the principal: a player or service id")
    parser.add_argument("--role", default="player", choices=("backend", "player", "spectator"))
    parser.add_argument("--rooms", default="", help="room ids, comma-separated, or '*'")
    parser.add_argument("--own", default="", help="owner labels, comma-separated")
    parser.add_argument("--ttl", type=int, default=3600, help="lifetime in seconds (3600)")
    args = parser.parse_args()

    key, jwk_kid = load_private_key(args.key)
    kid = args.kid or jwk_kid
    if not kid:
        sys.exit("--kid is needed (the key file names none)")
    token = jwt.encode(claims(args, int(time.time())), key, algorithm="EdDSA",
                       headers={"kid": kid})
    print(token)


if __name__ == "__main__":
    main()
