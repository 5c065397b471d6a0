#!/usr/bin/python3
"""Signs a claims set with PyJWT, for rotsync's interop test.

usage: pyjwt_encode.py PRIVATE_JWK_FILE CLAIMS_FILE

Prints the compact token. The key is read by PyJWT's own JWK reader
(jwt.PyJWK, with python3-cryptography for Ed25519); the header gets the
JWK's "kid". Debian 12: python3-jwt 2.6, python3-cryptography 38.
"""
import json
import sys

import jwt


def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        jwk = json.load(f)
    with open(sys.argv[2], encoding="utf-8") as f:
        claims = json.load(f)
    key = jwt.PyJWK(jwk).key
    print(jwt.encode(claims, key, algorithm=jwk["alg"], headers={"kid": jwk["kid"]}))


if __name__ == "__main__":
    main()
