#!/usr/bin/python3
"""Verifies a token with PyJWT, for rotsync's interop test.

usage: pyjwt_decode.py PUBLIC_JWK_FILE TOKEN_FILE AUDIENCE ISSUER

Prints the verified claims as JSON (sorted keys) and exits 0, or prints
PyJWT's reason on stderr and exits 1. Only the JWK's "alg" is allowed;
exp, iat and sub are required; exp, iat, aud and iss are checked (exp
against the real clock, so the caller's token must expire far ahead).
"""
import json
import sys

import jwt


def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        jwk = json.load(f)
    with open(sys.argv[2], encoding="utf-8") as f:
        token = f.read().strip()
    try:
        claims = jwt.decode(
            token,
            jwt.PyJWK(jwk).key,
            algorithms=[jwk["alg"]],
            audience=sys.argv[3],
            issuer=sys.argv[4],
            options={"require": ["exp", "iat", "sub"]},
        )
    except jwt.PyJWTError as e:
        print(f"{type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
    print(json.dumps(claims, sort_keys=True))


if __name__ == "__main__":
    main()
