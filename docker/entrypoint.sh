#!/bin/sh
# The container's entrypoint: makes sure rotsyncd has token keys, then execs
# it with the container's arguments (so rotsyncd is PID 1 and gets SIGTERM).
#
# rotsyncd verifies tokens with the JWK Set named by ROTSYNC_AUTH_KEYS (the
# image sets /var/lib/rotsync/keys.jwks). When that file does not exist, a
# development key pair is generated once:
#   /var/lib/rotsync/keys.jwks        the public key (what rotsyncd reads)
#   /var/lib/rotsync/dev-backend.jwk  the private key, to mint tokens with:
#     podman exec rotsync rotsync token mint --key /var/lib/rotsync/dev-backend.jwk \
#       --sub my-backend --role backend --ttl 1h
# For production, mount your own JWK Set (public keys only) at that path:
# the development key is never made when one is there.
set -eu
keys=${ROTSYNC_AUTH_KEYS:-}
if [ -n "$keys" ] && [ ! -e "$keys" ]; then
  dir=$(dirname "$keys")
  private="$dir/dev-backend.jwk"
  umask 077
  rotsync token keygen --alg EdDSA --kid "dev-$(date -u +%Y%m%d%H%M%S)" \
    --private "$private" --jwks "$keys" >/dev/null
  echo "rotsync-entrypoint: no key set at $keys: generated a development key pair;" \
       "mint tokens with: rotsync token mint --key $private --sub NAME --role backend --ttl 1h" >&2
fi
exec rotsyncd "$@"
