#!/usr/bin/python3
"""Tests of `rotsync token keygen|mint|inspect` and of the credential options
of the server subcommands (--token, --token-file, ROTSYNC_TOKEN, --tls-ca,
--tls-cert/--tls-key, --tls-server-name, --allow-plaintext-token,
ROTSYNC_SERVER), run as subprocesses against real rotsyncd processes.

Usage: cli_token_test.py PATH_TO_ROTSYNC PATH_TO_ROTSYNCD [unittest options]

Keys are made by the CLI under test; rotsyncd loads the JWK Set it wrote
(--auth-keys), so a call that succeeds with the expected role proves the
key, the set and the token together. Certificates come from the openssl
command-line tool, made for each test class in a temporary directory.
Servers listen on 127.0.0.1 port 0 and are awaited by their ready line, as
tests/support does.
"""

import base64
import datetime
import json
import os
import re
import stat
import subprocess
import sys
import tempfile
import time
import unittest

from rotsyncd_child import Rotsyncd

if len(sys.argv) < 3:
    sys.exit("usage: cli_token_test.py PATH_TO_ROTSYNC PATH_TO_ROTSYNCD "
             "[unittest options]")
ROTSYNC = sys.argv.pop(1)
ROTSYNCD = sys.argv.pop(1)
RFC3339 = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ$")


def b64(data):
    return base64.urlsafe_b64encode(data).rstrip(b"=").decode()


def unsigned_token(header, claims):
    """A JWS-shaped token with a fake signature (for inspect only)."""
    return ".".join([b64(json.dumps(header).encode()),
                     b64(json.dumps(claims).encode()), b64(b"x" * 64)])


def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def make_ca(directory, name):
    openssl("req", "-x509", "-newkey", "ec", "-pkeyopt",
            "ec_paramgen_curve:P-256", "-nodes", "-days", "2", "-subj",
            f"/CN={name}", "-keyout", f"{name}.key", "-out", f"{name}.pem",
            "-addext", "basicConstraints=critical,CA:TRUE", "-addext",
            "keyUsage=critical,keyCertSign,cRLSign", cwd=directory)
    return os.path.join(directory, f"{name}.pem")


def issue(directory, ca, name, cn, san, usage):
    """A certificate signed by CA (a make_ca name): (cert path, key path)."""
    with open(os.path.join(directory, f"{name}.ext"), "w") as f:
        f.write(f"basicConstraints=CA:FALSE\nextendedKeyUsage={usage}\n"
                f"subjectAltName={san}\n")
    openssl("req", "-new", "-newkey", "ec", "-pkeyopt",
            "ec_paramgen_curve:P-256", "-nodes", "-subj", f"/CN={cn}",
            "-keyout", f"{name}.key", "-out", f"{name}.csr", cwd=directory)
    openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem",
            "-CAkey", f"{ca}.key", "-CAcreateserial", "-days", "2",
            "-extfile", f"{name}.ext", "-out", f"{name}.pem", cwd=directory)
    return (os.path.join(directory, f"{name}.pem"),
            os.path.join(directory, f"{name}.key"))


class CliCase(unittest.TestCase):
    """Running the CLI, and the checks shared by the test classes."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.addCleanup(self.tmp.cleanup)

    def path(self, name):
        return os.path.join(self.dir, name)

    def run_cli(self, *args, env=None, stdin=None, timeout=30):
        full_env = dict(os.environ)
        for key in ("ROTSYNC_TOKEN", "ROTSYNC_SERVER"):
            full_env.pop(key, None)
        full_env.update(env or {})
        p = subprocess.run([ROTSYNC, *args], capture_output=True, text=True,
                           timeout=timeout, env=full_env,
                           input="" if stdin is None else stdin)
        return p.returncode, p.stdout, p.stderr

    def ok(self, *args, env=None, stdin=None):
        rc, out, err = self.run_cli(*args, env=env, stdin=stdin)
        self.assertEqual(rc, 0, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(err, "", args)
        return out

    def usage_error(self, *args, field, env=None):
        """Bad input: exit 2, nothing on stdout, one line naming the field."""
        rc, out, err = self.run_cli(*args, env=env)
        self.assertEqual(rc, 2, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith("rotsync "), err)
        self.assertIn(field, err)
        return err

    def failure(self, *args, text, env=None):
        """The work could not be done: exit 1, one line."""
        rc, out, err = self.run_cli(*args, env=env)
        self.assertEqual(rc, 1, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertIn(text, err)
        return err

    def server_error(self, *args, cmd, code, env=None, rc=1):
        got, out, err = self.run_cli(*args, env=env)
        self.assertEqual(got, rc, f"{args}: rc {got}, stderr {err!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith(f"rotsync {cmd}: {code}: "), err)
        return err

    def keygen(self, alg, kid, jwks="keys.jwks", private=None):
        private = private or f"{kid}.jwk"
        self.ok("token", "keygen", "--alg", alg, "--kid", kid, "--private",
                self.path(private), "--jwks", self.path(jwks))
        return self.path(private)

    def mint(self, key, *args):
        out = self.ok("token", "mint", "--key", key, *args)
        self.assertEqual(out.count("\n"), 1, out)
        token = out.strip()
        self.assertEqual(token.count("."), 2, token)
        return token

    def inspect(self, token):
        return json.loads(self.ok("token", "inspect", token))

    def mode(self, name):
        return stat.S_IMODE(os.stat(self.path(name)).st_mode)


class KeygenTest(CliCase):

    def test_eddsa_files_and_modes(self):
        out = self.ok("token", "keygen", "--alg", "EdDSA", "--kid", "2026-12",
                      "--private", self.path("backend.jwk"), "--jwks",
                      self.path("keys.jwks"))
        self.assertIn("backend.jwk", out)
        self.assertIn("keys.jwks", out)
        self.assertEqual(self.mode("backend.jwk"), 0o600)
        self.assertEqual(self.mode("keys.jwks"), 0o644)
        with open(self.path("backend.jwk")) as f:
            private = json.load(f)
        self.assertEqual((private["kty"], private["crv"], private["alg"],
                          private["kid"]), ("OKP", "Ed25519", "EdDSA", "2026-12"))
        self.assertIn("d", private)
        with open(self.path("keys.jwks")) as f:
            keys = json.load(f)["keys"]
        self.assertEqual(len(keys), 1)
        self.assertEqual(keys[0]["kid"], "2026-12")
        self.assertEqual(keys[0]["x"], private["x"])
        self.assertNotIn("d", keys[0])
        # The private key is never printed.
        self.assertNotIn(private["d"], out)

    def test_hs256_makes_the_set_private_and_it_stays_so(self):
        out = self.ok("token", "keygen", "--alg", "HS256", "--kid", "h1",
                      "--private", self.path("h1.jwk"), "--jwks",
                      self.path("keys.jwks"), "--json")
        doc = json.loads(out)
        self.assertEqual(doc, {"kid": "h1", "alg": "HS256",
                               "private": self.path("h1.jwk"),
                               "private_mode": "0600",
                               "jwks": self.path("keys.jwks"),
                               "jwks_mode": "0600", "jwks_keys": 1})
        self.assertEqual(self.mode("keys.jwks"), 0o600)
        with open(self.path("h1.jwk")) as f:
            secret = json.load(f)["k"]
        self.assertNotIn(secret, out)
        self.keygen("EdDSA", "e1")
        self.assertEqual(self.mode("keys.jwks"), 0o600)
        with open(self.path("keys.jwks")) as f:
            self.assertEqual(sorted(k["kid"] for k in json.load(f)["keys"]),
                             ["e1", "h1"])
        # A set of public keys only is world-readable.
        self.keygen("EdDSA", "e2", jwks="public.jwks")
        self.assertEqual(self.mode("public.jwks"), 0o644)

    def test_a_kid_already_there_is_an_error_and_nothing_is_written(self):
        self.keygen("EdDSA", "k1")
        with open(self.path("keys.jwks"), "rb") as f:
            before = f.read()
        err = self.failure("token", "keygen", "--alg", "HS256", "--kid", "k1",
                           "--private", self.path("other.jwk"), "--jwks",
                           self.path("keys.jwks"), text="already holds")
        self.assertTrue(err.startswith("rotsync token keygen: "), err)
        self.assertFalse(os.path.exists(self.path("other.jwk")))
        with open(self.path("keys.jwks"), "rb") as f:
            self.assertEqual(f.read(), before)

    def test_an_existing_private_file_is_never_overwritten(self):
        with open(self.path("taken.jwk"), "w") as f:
            f.write("mine\n")
        self.failure("token", "keygen", "--alg", "EdDSA", "--kid", "k1",
                     "--private", self.path("taken.jwk"), "--jwks",
                     self.path("keys.jwks"), text="exists")
        with open(self.path("taken.jwk")) as f:
            self.assertEqual(f.read(), "mine\n")
        self.assertFalse(os.path.exists(self.path("keys.jwks")))

    def test_a_jwks_that_is_not_one_is_an_error(self):
        with open(self.path("keys.jwks"), "w") as f:
            f.write("not json\n")
        self.failure("token", "keygen", "--alg", "EdDSA", "--kid", "k1",
                     "--private", self.path("k1.jwk"), "--jwks",
                     self.path("keys.jwks"), text="not a JWK Set")
        self.assertFalse(os.path.exists(self.path("k1.jwk")))

    def test_without_jwks_only_the_private_key(self):
        out = self.ok("token", "keygen", "--alg", "EdDSA", "--kid", "solo",
                      "--private", self.path("solo.jwk"))
        self.assertIn("--jwks", out)
        self.assertEqual(os.listdir(self.dir), ["solo.jwk"])

    def test_usage_errors(self):
        p = self.path("k.jwk")
        for args, field in (
                ((["--kid", "k", "--private", p]), "--alg"),
                ((["--alg", "EdDSA", "--private", p]), "--kid"),
                ((["--alg", "EdDSA", "--kid", "k"]), "--private"),
                ((["--alg", "RS256", "--kid", "k", "--private", p]), "--alg"),
                ((["--alg", "none", "--kid", "k", "--private", p]), "--alg"),
                ((["--alg", "EdDSA", "--kid", "x" * 129, "--private", p]), "--kid"),
                ((["--alg", "EdDSA", "--kid", "tab\there", "--private", p]), "--kid"),
                ((["--alg", "EdDSA", "--kid", "", "--private", p]), "--kid"),
                ((["--alg", "EdDSA", "--kid", "k", "--private", p, "--bogus"]), "--bogus")):
            with self.subTest(args=args):
                self.usage_error("token", "keygen", *args, field=field)
                self.assertFalse(os.path.exists(p))


class MintInspectTest(CliCase):

    def setUp(self):
        super().setUp()
        self.key = self.keygen("EdDSA", "k1")

    def test_claims(self):
        before = int(time.time())
        token = self.mint(self.key, "--sub", "alice", "--role", "player",
                          "--room", "r1", "--room", "r2", "--own", "red",
                          "--own", "blue", "--ttl", "1h30m", "--iss", "game",
                          "--aud", "rotsync-eu", "--not-before", "10s")
        after = int(time.time())
        doc = self.inspect(token)
        self.assertIs(doc["verified"], False)
        self.assertIn("NOT verified", doc["note"])
        self.assertEqual(doc["header"], {"alg": "EdDSA", "kid": "k1", "typ": "JWT"})
        c = doc["claims"]
        self.assertEqual((c["sub"], c["role"], c["rooms"], c["own"], c["iss"],
                          c["aud"]),
                         ("alice", "player", ["r1", "r2"], ["red", "blue"],
                          "game", "rotsync-eu"))
        self.assertTrue(before <= c["iat"] <= after)
        self.assertEqual(c["exp"] - c["iat"], 5400)
        self.assertEqual(c["nbf"] - c["iat"], 10)
        for name in ("iat", "nbf", "exp"):
            self.assertRegex(doc["dates"][name], RFC3339)
        self.assertEqual(
            doc["dates"]["exp"],
            datetime.datetime.fromtimestamp(c["exp"], datetime.timezone.utc)
            .strftime("%Y-%m-%dT%H:%M:%SZ"))
        self.assertIs(doc["expired"], False)
        self.assertEqual(doc["signature_bytes"], 64)

    def test_defaults_all_rooms_and_durations(self):
        c = self.inspect(self.mint(self.key, "--sub", "viewer", "--ttl", "90s"))["claims"]
        # The least privilege, as rotsyncd reads a token without a role.
        self.assertEqual((c["role"], c["iss"], c["aud"]),
                         ("spectator", "rotsync-cli", "rotsync"))
        self.assertNotIn("rooms", c)
        self.assertNotIn("nbf", c)
        self.assertEqual(c["exp"] - c["iat"], 90)
        c = self.inspect(self.mint(self.key, "--sub", "ops", "--role", "backend",
                                   "--all-rooms", "--ttl", "1d"))["claims"]
        self.assertEqual(c["rooms"], "*")
        self.assertEqual(c["exp"] - c["iat"], 86400)

    def test_kid_checks_the_key(self):
        self.mint(self.key, "--kid", "k1", "--sub", "a", "--ttl", "1m")
        self.usage_error("token", "mint", "--key", self.key, "--kid", "k2",
                         "--sub", "a", "--ttl", "1m", field="--kid")

    def test_a_key_others_may_read_is_refused(self):
        os.chmod(self.key, 0o644)
        err = self.usage_error("token", "mint", "--key", self.key, "--sub", "a",
                               "--ttl", "1m", field="--key")
        self.assertIn("chmod 600", err)

    def test_a_ttl_over_a_day_warns(self):
        rc, out, err = self.run_cli("token", "mint", "--key", self.key, "--sub",
                                    "a", "--ttl", "25h")
        self.assertEqual(rc, 0, err)
        self.assertEqual(out.count("\n"), 1)
        self.assertIn("warning", err)
        self.assertIn("--auth-max-ttl", err)

    def test_inspect_reads_stdin_and_the_environment(self):
        token = self.mint(self.key, "--sub", "a", "--ttl", "1m")

        # expires_in_s is read from the clock at each call, so it may drop by
        # a second between the three; everything else must be identical.
        def timeless(doc):
            self.assertGreaterEqual(doc["expires_in_s"], 0)
            self.assertLessEqual(doc["expires_in_s"], 60)
            return {k: v for k, v in doc.items() if k != "expires_in_s"}

        from_arg = timeless(self.inspect(token))
        self.assertEqual(timeless(json.loads(self.ok(
            "token", "inspect", "-", stdin=token + "\n"))), from_arg)
        self.assertEqual(timeless(json.loads(self.ok(
            "token", "inspect", env={"ROTSYNC_TOKEN": token}))), from_arg)

    def test_inspect_does_not_verify(self):
        now = int(time.time())
        token = unsigned_token({"alg": "HS256", "kid": "nobody"},
                               {"sub": "mallory", "role": "backend",
                                "iat": now - 7200, "exp": now - 3600})
        doc = self.inspect(token)
        self.assertIs(doc["verified"], False)
        self.assertEqual(doc["claims"]["sub"], "mallory")
        self.assertIs(doc["expired"], True)
        self.assertLess(doc["expires_in_s"], -3500)

    def test_usage_errors(self):
        k = self.key
        base = ["--key", k, "--sub", "a"]
        for args, field in (
                ((["--sub", "a", "--ttl", "1h"]), "--key"),
                ((["--key", k, "--ttl", "1h"]), "--sub"),
                ((base), "--ttl"),
                ((base + ["--ttl", "90"]), "--ttl"),
                ((base + ["--ttl", "1500ms"]), "--ttl"),
                ((base + ["--ttl", "0s"]), "--ttl"),
                ((base + ["--ttl", "1y"]), "--ttl"),
                ((base + ["--ttl", "h"]), "--ttl"),
                ((base + ["--ttl", "-1h"]), "--ttl"),
                ((base + ["--ttl", "1h", "--role", "admin"]), "--role"),
                ((base + ["--ttl", "1h", "--room", "x", "--all-rooms"]), "--all-rooms"),
                ((base + ["--ttl", "1h", "--room", "*"]), "--room"),
                ((base + ["--ttl", "1h", "--room", "bad\x01id"]), "--room"),
                ((base + ["--ttl", "1h", "--own", "x" * 200]), "--own"),
                ((base + ["--ttl", "1h", "--not-before", "2h"]), "--not-before"),
                ((base + ["--ttl", "1h", "--not-before", "5"]), "--not-before"),
                ((base + ["--ttl", "1h", "--iss", ""]), "--iss"),
                ((base + ["--ttl", "1h", "--aud", ""]), "--aud"),
                ((["--key", k, "--sub", "", "--ttl", "1h"]), "--sub"),
                ((["--key", k, "--sub", "a\nb", "--ttl", "1h"]), "--sub"),
                ((["--key", self.path("missing.jwk"), "--sub", "a", "--ttl", "1h"]), "--key"),
                ((["--key", self.path("keys.jwks"), "--sub", "a", "--ttl", "1h"]), "--key")):
            with self.subTest(args=args):
                self.usage_error("token", "mint", *args, field=field)

    def test_inspect_usage_errors(self):
        for args, field, env in (
                (([]), "TOKEN", None),
                ((["a.b"]), "3 segments", None),
                ((["a.b.c.d"]), "3 segments", None),
                ((["!!.e30.c2ln"]), "header", None),
                (([b64(b"not json") + ".e30.c2ln"]), "header", None),
                ((["e30." + b64(b"[1]") + ".c2ln"]), "claims", None),
                ((["e30.e30.!!"]), "signature", None),
                ((["-"]), "3 segments", None),
                (([]), "3 segments", {"ROTSYNC_TOKEN": "nonsense"})):
            with self.subTest(args=args, env=env):
                self.usage_error("token", "inspect", *args, field=field, env=env)

    def test_subcommand_errors_and_help(self):
        self.usage_error("token", field="a subcommand is required")
        self.usage_error("token", "frobnicate", field="frobnicate")
        for sub in ([], ["keygen"], ["mint"], ["inspect"]):
            with self.subTest(sub=sub):
                out = self.ok("token", *sub, "--help")
                self.assertIn("Exit status", out)
        self.assertIn("token", self.ok("--help"))


class WithServerTest(CliCase):
    """Keys and tokens from the CLI, accepted (or not) by a real rotsyncd."""

    def start(self, jwks, *args):
        server = Rotsyncd(ROTSYNCD, "--auth-keys", jwks, *args)
        self.addCleanup(server.stop)
        return server

    def check_roles(self, alg):
        key = self.keygen(alg, f"{alg}-1")
        server = self.start(self.path("keys.jwks"))
        s = ["--server", server.address]
        backend = self.mint(key, "--sub", "game-1", "--role", "backend", "--ttl", "10m")
        player = self.mint(key, "--sub", "alice", "--role", "player",
                           "--room", "match-1", "--ttl", "10m")
        # No token: refused.
        self.server_error("list-rooms", *s, cmd="list-rooms", code="UNAUTHENTICATED")
        # A player may not create rooms; a backend may.
        err = self.server_error("create-room", "match-1", *s, "--token", player,
                                cmd="create-room", code="PERMISSION_DENIED")
        self.assertIn("player 'alice'", err)
        room = json.loads(self.ok("create-room", "match-1", *s, "--token", backend, "--json"))
        self.assertEqual(room["room_id"], "match-1")
        # ROTSYNC_TOKEN, and the player may read the room in its token.
        got = json.loads(self.ok("get-room", "match-1", *s, "--json",
                                 env={"ROTSYNC_TOKEN": player}))
        self.assertEqual(got["room_id"], "match-1")
        self.server_error("get-room", "other", *s, cmd="get-room",
                          code="PERMISSION_DENIED", env={"ROTSYNC_TOKEN": player})
        # --token-file, with the server from ROTSYNC_SERVER.
        with open(self.path("backend.token"), "w") as f:
            f.write(backend + "\n")
        self.ok("delete-room", "match-1", "--token-file", self.path("backend.token"),
                env={"ROTSYNC_SERVER": server.address})

    def test_eddsa_roles(self):
        self.check_roles("EdDSA")

    def test_hs256_roles(self):
        self.check_roles("HS256")

    def test_precedence_flags_over_environment(self):
        key = self.keygen("EdDSA", "k")
        server = self.start(self.path("keys.jwks"))
        backend = self.mint(key, "--sub", "ops", "--role", "backend", "--ttl", "10m")
        spectator = self.mint(key, "--sub", "tv", "--all-rooms", "--ttl", "10m")
        env = {"ROTSYNC_TOKEN": spectator, "ROTSYNC_SERVER": "127.0.0.1:1"}
        # --token and --server win over the environment.
        self.ok("create-room", "p1", "--server", server.address, "--token", backend, env=env)
        with open(self.path("t"), "w") as f:
            f.write(backend)
        self.ok("delete-room", "p1", "--server", server.address, "--token-file",
                self.path("t"), env=env)
        # The environment's spectator token is used when no flag is given.
        self.server_error("create-room", "p2", "--server", server.address,
                          cmd="create-room", code="PERMISSION_DENIED", env=env)

    def test_watch_streams_carry_the_token(self):
        key = self.keygen("EdDSA", "k")
        server = self.start(self.path("keys.jwks"))
        backend = self.mint(key, "--sub", "ops", "--role", "backend", "--ttl", "10m")
        env = {"ROTSYNC_TOKEN": backend, "ROTSYNC_SERVER": server.address}
        self.ok("create-room", "w", env=env)
        out = self.ok("watch", "w", "--count", "1", "--json", env=env)
        self.assertEqual(json.loads(out)["room_id"], "w")
        self.server_error("watch", "w", "--count", "1", "--server", server.address,
                          cmd="watch", code="UNAUTHENTICATED")

    def test_expired_and_not_yet_valid_tokens(self):
        key = self.keygen("EdDSA", "k")
        server = self.start(self.path("keys.jwks"), "--auth-leeway", "0s")
        later = self.mint(key, "--sub", "ops", "--role", "backend", "--ttl", "2h",
                          "--not-before", "1h")
        err = self.server_error("list-rooms", "--server", server.address, "--token", later,
                                cmd="list-rooms", code="UNAUTHENTICATED")
        self.assertIn("not valid before", err)
        self.assertNotIn(later, err)
        rc, out, err = self.run_cli("token", "mint", "--key", key, "--sub", "ops",
                                    "--role", "backend", "--ttl", "25h")
        self.assertEqual(rc, 0, err)
        self.assertIn("warning", err)
        too_long = out.strip()
        err = self.server_error("list-rooms", "--server", server.address, "--token", too_long,
                                cmd="list-rooms", code="UNAUTHENTICATED")
        self.assertIn("lifetime", err)

    def test_a_key_added_later_is_picked_up(self):
        self.keygen("EdDSA", "old")
        server = self.start(self.path("keys.jwks"), "--auth-reload-interval", "100ms")
        new_key = self.keygen("EdDSA", "new")
        token = self.mint(new_key, "--sub", "ops", "--role", "backend", "--ttl", "10m")
        # rotsyncd reloads the set within its reload interval: poll the
        # outcome (the condition itself), bounded.
        deadline = time.monotonic() + 10
        while True:
            rc, _, err = self.run_cli("list-rooms", "--server", server.address,
                                      "--token", token)
            if rc == 0 or time.monotonic() > deadline:
                break
            self.assertIn("UNAUTHENTICATED", err)
            time.sleep(0.05)
        self.assertEqual(rc, 0, err)


class TlsTest(CliCase):
    """The TLS options of the server subcommands."""

    @classmethod
    def setUpClass(cls):
        cls.pki = tempfile.TemporaryDirectory()
        d = cls.pki.name
        cls.ca = make_ca(d, "ca")
        cls.other_ca = make_ca(d, "other")
        cls.server_cert = issue(d, "ca", "server", "localhost",
                                "DNS:localhost,IP:127.0.0.1", "serverAuth")
        cls.named_cert = issue(d, "ca", "named", "rotsync.test",
                               "DNS:rotsync.test", "serverAuth")
        cls.game_cert = issue(d, "ca", "game", "game-server", "DNS:game-server",
                              "clientAuth")
        cls.intruder_cert = issue(d, "ca", "intruder", "intruder", "DNS:intruder",
                                  "clientAuth")

    @classmethod
    def tearDownClass(cls):
        cls.pki.cleanup()

    def start(self, cert, *args):
        server = Rotsyncd(ROTSYNCD, "--tls-cert", cert[0], "--tls-key", cert[1], *args)
        self.addCleanup(server.stop)
        self.assertIs(server.tls, True)
        return server

    def test_tls_with_a_ca_and_tokens(self):
        key = self.keygen("EdDSA", "k")
        server = self.start(self.server_cert, "--auth-keys", self.path("keys.jwks"))
        token = self.mint(key, "--sub", "ops", "--role", "backend", "--ttl", "10m")
        env = {"ROTSYNC_TOKEN": token}
        self.ok("create-room", "t", "--server", server.address, "--tls-ca", self.ca, env=env)
        self.ok("get-room", "t", "--server", "localhost:" + server.port, "--tls-ca",
                self.ca, env=env)
        # Plaintext to a TLS server, and a CA that did not sign its
        # certificate: the handshake fails, UNAVAILABLE, exit 3.
        self.server_error("get-room", "t", "--server", server.address, cmd="get-room",
                          code="UNAVAILABLE", rc=3, env=env)
        self.server_error("get-room", "t", "--server", server.address, "--tls-ca",
                          self.other_ca, cmd="get-room", code="UNAVAILABLE", rc=3, env=env)
        # --tls alone uses the system's CAs, which did not sign it either.
        self.server_error("get-room", "t", "--server", server.address, "--tls",
                          cmd="get-room", code="UNAVAILABLE", rc=3, env=env)

    def test_tls_server_name(self):
        server = self.start(self.named_cert)
        self.server_error("list-rooms", "--server", server.address, "--tls-ca", self.ca,
                          cmd="list-rooms", code="UNAVAILABLE", rc=3)
        self.ok("list-rooms", "--server", server.address, "--tls-ca", self.ca,
                "--tls-server-name", "rotsync.test")

    def test_mtls_backend_certificate(self):
        server = self.start(self.server_cert, "--tls-client-ca", self.ca,
                            "--tls-client-auth", "require",
                            "--auth-backend-principals", "game-server")
        s = ["--server", server.address, "--tls-ca", self.ca]
        self.ok("create-room", "m", *s, "--tls-cert", self.game_cert[0], "--tls-key",
                self.game_cert[1])
        err = self.server_error("get-room", "m", *s, "--tls-cert", self.intruder_cert[0],
                                "--tls-key", self.intruder_cert[1], cmd="get-room",
                                code="PERMISSION_DENIED")
        self.assertIn("intruder", err)
        self.server_error("get-room", "m", *s, cmd="get-room", code="UNAVAILABLE", rc=3)


class CredentialUsageTest(CliCase):
    """Credential options refused before anything is sent (exit 2)."""

    def test_usage_errors(self):
        with open(self.path("empty"), "w"):
            pass
        with open(self.path("junk.pem"), "w") as f:
            f.write("junk\n")
        s = ["--server", "127.0.0.1:1"]
        for args, field, env in (
                ((["--token", ""]), "--token", None),
                ((["--token", "two words"]), "--token", None),
                ((["--token", "a", "--token-file", self.path("empty")]), "--token-file", None),
                ((["--token-file", self.path("missing")]), "--token-file", None),
                ((["--token-file", self.path("empty")]), "--token-file", None),
                ((["--token-file", self.dir]), "--token-file", None),
                (([]), "ROTSYNC_TOKEN", {"ROTSYNC_TOKEN": "bad token"}),
                ((["--tls-cert", self.path("junk.pem")]), "--tls-cert", None),
                ((["--tls-key", self.path("junk.pem")]), "--tls-key", None),
                ((["--tls-server-name", "x"]), "--tls-server-name", None),
                ((["--tls-ca", self.path("missing")]), "--tls-ca", None),
                ((["--tls-ca", self.path("junk.pem")]), "--tls-ca", None),
                ((["--tls-ca", self.path("empty")]), "--tls-ca", None)):
            with self.subTest(args=args, env=env):
                self.usage_error("list-rooms", *s, *args, field=field, env=env)

    def test_no_token_in_clear_beyond_loopback(self):
        # 0.0.0.0 reaches this machine but is not loopback by the rule. The
        # server requires tokens, so that a token that arrives is read (and
        # this one, not a token at all, refused).
        self.keygen("EdDSA", "e1")
        server = Rotsyncd(ROTSYNCD, "--auth-keys", self.path("keys.jwks"))
        self.addCleanup(server.stop)
        far = "0.0.0.0:" + server.port
        for env, args in (({}, ["--token", "a.b.c"]), ({"ROTSYNC_TOKEN": "a.b.c"}, [])):
            with self.subTest(env=env):
                err = self.usage_error("list-rooms", "--server", far, *args,
                                       field="--token", env=env)
                self.assertIn("--allow-plaintext-token", err)
                self.assertNotIn("a.b.c", err)
        # Allowed on purpose, it is sent: the server's refusal is about the
        # token it read, not a missing one.
        err = self.server_error("list-rooms", "--server", far, "--token", "a.b.c",
                                "--allow-plaintext-token", cmd="list-rooms",
                                code="UNAUTHENTICATED")
        self.assertNotIn("no credentials", err)
        # Without a token nothing is sent, and the server says so.
        err = self.server_error("list-rooms", "--server", far, cmd="list-rooms",
                                code="UNAUTHENTICATED")
        self.assertIn("no credentials", err)
        # Loopback forms are fine.
        for address in (server.address, "localhost:" + server.port):
            self.server_error("list-rooms", "--server", address, "--token", "a.b.c",
                              cmd="list-rooms", code="UNAUTHENTICATED")

    def test_help_says_how_to_keep_the_token_out_of_ps(self):
        for cmd in ("create-room", "get-room", "list-rooms", "delete-room",
                    "create-object", "get", "list", "delete", "set-speed",
                    "set-target", "watch", "health"):
            with self.subTest(cmd=cmd):
                out = self.ok(cmd, "--help")
                for flag in ("--token", "--token-file", "--tls-ca", "--tls-cert",
                             "--tls-key", "--tls-server-name", "ROTSYNC_TOKEN",
                             "ROTSYNC_SERVER", " ps"):
                    self.assertIn(flag, out)


if __name__ == "__main__":
    unittest.main()
