"""The Python client's bearer tokens against real rotsyncd processes.

Tokens are signed at test time by python3-jwt with a fresh Ed25519 key;
rotsyncd reads its public JWK Set (--auth-keys). Covered: a token's role
decides (a player is refused CreateRoom, a backend may); no token is
UNAUTHENTICATED with the server's message; a token callback is asked again
for every call and stream start; a token is refused, before anything
connects, on plaintext to an address beyond loopback unless the caller
opts in; a Sync stream outlives its first token by refresh_token() while
one not refreshed ends UNAUTHENTICATED; examples/mint_token.py's tokens
are accepted with the role they claim.

Environment (CMake sets it): ROTSYNCD, ROTSYNC_TEST_STUBS and
ROTSYNC_PYTHON_STUBS (the generated stubs).
"""
import json
import os
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "service"))  # the Rotsyncd fixture
sys.path.insert(0, HERE)

import grpc  # noqa: E402
from rotsyncd import Rotsyncd  # noqa: E402
import rotsync_client as rc  # noqa: E402
from rotsync_client import Target  # noqa: E402
from trust import Ed25519Key, write_jwks  # noqa: E402

MINT_EXAMPLE = os.path.join(ROOT, "client", "python", "examples", "mint_token.py")
FRAME_WAIT = 10.0  # seconds for one frame; a heartbeat comes every second


class _Servers(unittest.TestCase):
    """A temporary directory, a signing key and its JWK Set; clients and
    servers made by a test are closed after it."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="rotsync-py-auth-")
        cls.key = Ed25519Key("py-test-1")
        cls.jwks = write_jwks(os.path.join(cls.tmp.name, "keys.jwks"), cls.key)
        cls.closers = []

    @classmethod
    def tearDownClass(cls):
        for close in reversed(cls.closers):
            close()
        cls.tmp.cleanup()

    @classmethod
    def server(cls, *flags):
        s = Rotsyncd(*flags).start()
        cls.closers.append(s.kill)
        return s

    def client(self, address, **kw):
        c = rc.Client(address, **kw)
        self.addCleanup(c.close)
        return c

    def unique(self, prefix):
        type(self).counter = getattr(type(self), "counter", 0) + 1
        return f"{prefix}-{self.counter}"


class TokenTest(_Servers):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.rotsyncd = cls.server("--auth-keys", cls.jwks)
        cls.backend_token = cls.key.mint(sub="match-server", role="backend")

    def backend(self):
        return self.client(self.rotsyncd.listen, token=self.backend_token)

    def test_a_backend_token_may_create_rooms(self):
        c = self.backend()
        room = self.unique("room")
        self.assertEqual(c.create_room(room, tick_hz=30).room_id, room)
        c.create_object(room, "turret", max_speed=1.0)
        c.set_target(room, "turret", Target.axis_angle((0, 1, 0), 0.5))
        self.assertIn(room, [r.room_id for r in c.list_rooms()])
        with c.subscribe(room) as frames:
            self.assertEqual(frames.next_frame(timeout=FRAME_WAIT).kind, "SNAPSHOT")

    def test_a_player_is_refused_create_room_and_reads_its_rooms(self):
        room = self.unique("room")
        self.backend().create_room(room)
        self.backend().create_object(room, "mine", owner="alice", max_speed=1.0)
        self.backend().create_object(room, "theirs", owner="bob", max_speed=1.0)
        player = self.client(self.rotsyncd.listen,
                             token=self.key.mint(sub="alice", role="player", rooms=[room]))
        with self.assertRaises(rc.PermissionDeniedError) as e:
            player.create_room(self.unique("room"))
        self.assertEqual(e.exception.code, grpc.StatusCode.PERMISSION_DENIED)
        self.assertIn("player 'alice' may not call CreateRoom", e.exception.details)
        self.assertIsInstance(e.exception, rc.RotsyncError)
        self.assertEqual(player.get_room(room).room_id, room)
        player.set_target(room, "mine", Target.axis_angle((1, 0, 0), 0.2))
        with self.assertRaises(rc.PermissionDeniedError) as e:
            player.set_target(room, "theirs", Target.axis_angle((1, 0, 0), 0.2))
        self.assertIn("'theirs'", e.exception.details)
        with self.assertRaises(rc.PermissionDeniedError) as e:
            player.get_room(self.unique("elsewhere"))
        self.assertIn("not in its token's rooms", e.exception.details)

    def test_no_token_is_unauthenticated_with_the_servers_message(self):
        anonymous = self.client(self.rotsyncd.listen)
        with self.assertRaises(rc.UnauthenticatedError) as e:
            anonymous.get_room("any")
        self.assertEqual(e.exception.code, grpc.StatusCode.UNAUTHENTICATED)
        self.assertIn("the call carries no credentials", e.exception.details)
        self.assertIn("authorization: Bearer", e.exception.details)
        with self.assertRaises(rc.UnauthenticatedError):
            with anonymous.subscribe("any") as frames:
                frames.next_frame(timeout=FRAME_WAIT)
        # Health answers without credentials (load balancers ask it).
        self.assertEqual(anonymous.health(), "SERVING")

    def test_a_bad_token_is_unauthenticated_and_not_echoed(self):
        other = Ed25519Key(self.key.kid)  # same kid, another key: a forgery
        forged = other.mint(sub="match-server", role="backend")
        c = self.client(self.rotsyncd.listen, token=forged)
        with self.assertRaises(rc.UnauthenticatedError) as e:
            c.create_room(self.unique("room"))
        self.assertIn("signature", e.exception.details)
        self.assertNotIn(forged, str(e.exception))
        self.assertNotIn(forged.split(".")[2], str(e.exception))

    def test_the_token_callback_is_asked_again_for_each_call_and_stream(self):
        room = self.unique("room")
        tokens = [self.key.mint(sub="match-server", role="player"),  # refused CreateRoom
                  self.key.mint(sub="match-server", role="backend",  # expired
                                iat=int(time.time()) - 120, ttl=60),
                  self.backend_token]
        asked = []

        def token():
            asked.append(len(asked))
            return tokens[min(len(asked) - 1, len(tokens) - 1)]

        c = self.client(self.rotsyncd.listen, token=token)
        self.assertEqual(asked, [])  # not at construction
        with self.assertRaises(rc.PermissionDeniedError):
            c.create_room(room)
        with self.assertRaises(rc.UnauthenticatedError) as e:
            c.create_room(room)
        self.assertIn("expired", e.exception.details)
        self.assertEqual(c.create_room(room).room_id, room)  # the fresh token
        self.assertEqual(len(asked), 3)
        with c.subscribe(room) as frames:
            self.assertEqual(len(asked), 4)  # a stream asks once, at its start
            self.assertEqual(frames.next_frame(timeout=FRAME_WAIT).kind, "SNAPSHOT")
        with c.sync(room) as stream:
            self.assertEqual(len(asked), 5)
            self.assertEqual(stream.next_frame(timeout=FRAME_WAIT).kind, "SNAPSHOT")
        with c.push_targets(room) as pusher:
            self.assertEqual(len(asked), 6)
        self.assertEqual(pusher.close(), 0)

    def test_a_failing_or_bad_token_callback_fails_the_call_in_the_caller(self):
        def broken():
            raise KeyError("vault unreachable")

        with self.assertRaises(KeyError):
            self.client(self.rotsyncd.listen, token=broken).get_room("r")
        for bad, error in (("", ValueError), ("Bearer abc", ValueError), (42, TypeError),
                           ("a b", ValueError)):
            with self.assertRaises(error):
                self.client(self.rotsyncd.listen, token=lambda bad=bad: bad).get_room("r")
        with self.assertRaises(ValueError):
            rc.Client(self.rotsyncd.listen, token="")

    def test_a_channel_of_your_own_carries_the_token(self):
        room = self.unique("room")
        channel = grpc.insecure_channel(self.rotsyncd.listen)
        self.addCleanup(channel.close)
        c = rc.Client.from_channel(channel, address=self.rotsyncd.listen, token=self.backend_token)
        self.assertEqual(c.create_room(room).room_id, room)
        c.close()  # leaves the channel open
        self.assertEqual(rc.Client.from_channel(channel, address=self.rotsyncd.listen,
                                                token=self.backend_token).get_room(room).room_id,
                         room)

    def test_plaintext_beyond_loopback_only_when_opted_in(self):
        # The channel reaches the test's server on loopback; the address it
        # is said to have decides. Nothing goes anywhere else.
        channel = grpc.insecure_channel(self.rotsyncd.listen)
        self.addCleanup(channel.close)
        for kw in ({"address": "rotsync.example:50051"}, {}):
            with self.assertRaises(rc.PlaintextTokenError):
                rc.Client.from_channel(channel, token=self.backend_token, **kw)
        with self.assertRaises(rc.PlaintextTokenError):
            rc.Client("rotsync.example:50051", channel=channel, token=self.backend_token)
        room = self.unique("room")
        c = rc.Client.from_channel(channel, address="rotsync.example:50051",
                                   token=self.backend_token, allow_plaintext_token=True)
        self.assertEqual(c.create_room(room).room_id, room)
        c = rc.Client("rotsync.example:50051", channel=channel, token=self.backend_token,
                      allow_plaintext_token=True)
        self.assertEqual(c.get_room(room).room_id, room)
        # Said to be TLS: no refusal (the test's channel is not, but the
        # client believes the caller).
        c = rc.Client.from_channel(channel, address="rotsync.example:443", tls=True,
                                   token=self.backend_token)
        self.assertEqual(c.get_room(room).room_id, room)

    def test_mint_token_example_tokens_are_accepted_with_their_role(self):
        key_file = os.path.join(self.tmp.name, "backend.key")
        with open(key_file, "wb") as f:
            f.write(self.key.private_pem())
        os.chmod(key_file, 0o600)

        jwk_file = os.path.join(self.tmp.name, "backend.jwk")
        with open(jwk_file, "w") as f:
            json.dump(self.key.private_jwk(), f)
        os.chmod(jwk_file, 0o600)

        def mint(*args, key=("--key", key_file, "--kid", self.key.kid)):
            out = subprocess.run(["/usr/bin/python3", MINT_EXAMPLE, *key, *args],
                                 capture_output=True, text=True, timeout=60)
            self.assertEqual(out.returncode, 0, out.stderr)
            lines = out.stdout.splitlines()
            self.assertEqual(len(lines), 1, out.stdout)  # the token, and nothing else
            return lines[0]

        room = self.unique("minted")
        backend = self.client(self.rotsyncd.listen,
                              token=mint("--sub", "matchmaker", "--role", "backend",
                                         "--iss", "game-backend", "--ttl", "600"))
        self.assertEqual(backend.create_room(room).room_id, room)
        backend.create_object(room, "ship", owner="team-red", max_speed=1.0)
        player = self.client(self.rotsyncd.listen,
                             token=mint("--sub", "alice", "--role", "player", "--rooms", room,
                                        "--own", "team-red"))
        with self.assertRaises(rc.PermissionDeniedError) as e:
            player.create_room(self.unique("minted"))
        self.assertIn("player 'alice'", e.exception.details)
        self.assertEqual(player.get_room(room).room_id, room)
        player.set_target(room, "ship", Target.axis_angle((0, 0, 1), 0.3))  # owns team-red
        # The claims, as signed (and the header's kid).
        import jwt
        token = mint("--sub", "bob", "--role", "spectator", "--rooms", f"{room},other",
                     "--ttl", "120", "--iss", "game-backend")
        self.assertEqual(jwt.get_unverified_header(token)["kid"], self.key.kid)
        claims = jwt.decode(token, options={"verify_signature": False})
        self.assertEqual({k: claims[k] for k in ("iss", "aud", "sub", "role", "rooms")},
                         {"iss": "game-backend", "aud": "rotsync", "sub": "bob",
                          "role": "spectator", "rooms": [room, "other"]})
        self.assertEqual(claims["exp"] - claims["iat"], 120)
        self.assertNotIn("own", claims)
        # A private JWK key file names its kid; rotsyncd takes its tokens.
        token = mint("--sub", "carol", "--role", "player", "--rooms", "*", key=("--key", jwk_file))
        self.assertEqual(jwt.get_unverified_header(token)["kid"], self.key.kid)
        self.assertEqual(self.client(self.rotsyncd.listen, token=token).get_room(room).room_id,
                         room)


class PlaintextRefusalTest(unittest.TestCase):
    """No server: the refusal comes before any channel exists."""

    TOKEN = "eyJhbGciOiJFZERTQSJ9.eyJzdWIiOiJhbGljZSJ9.c2lnbmF0dXJl"

    def test_a_token_in_clear_beyond_loopback_is_refused_before_connecting(self):
        asked = []
        for address in ("10.1.2.3:50051", "rotsync.example:50051", "[2001:db8::1]:50051",
                        "0.0.0.0:50051", "dns:///rotsync.example:443",
                        "dns://10.0.0.53/localhost:50051", "ipv4:127.0.0.1:1,10.1.2.3:1",
                        "[::ffff:10.1.2.3]:50051", "localhost.example:1"):
            for token in (self.TOKEN, lambda: asked.append(1) or self.TOKEN):
                with self.assertRaises(rc.PlaintextTokenError, msg=address) as e:
                    rc.Client(address, token=token)
                self.assertIsInstance(e.exception, ValueError)
                self.assertIn("allow_plaintext_token", str(e.exception))
                self.assertNotIn(self.TOKEN, str(e.exception))
        self.assertEqual(asked, [], "the token callback was asked before the refusal")

    def test_loopback_and_unix_sockets_take_a_token_in_clear(self):
        for address in ("127.0.0.1:50051", "127.4.5.6:1", "localhost:50051", "[::1]:50051",
                        "ipv4:127.0.0.1:1,127.0.0.2:2", "dns:///localhost:50051",
                        "unix:/tmp/rotsync.sock", "[::ffff:127.0.0.1]:1"):
            rc.Client(address, token=self.TOKEN).close()  # makes a channel, connects to nothing
        self.assertTrue(rc.is_loopback_target("LOCALHOST.:1"))

    def test_tls_arguments(self):
        with self.assertRaises(ValueError):
            rc.Client("127.0.0.1:1", private_key=b"k")  # without certificate_chain
        with self.assertRaises(ValueError):
            rc.Client("127.0.0.1:1", root_certificates=b"x", tls=False)
        with self.assertRaises(ValueError):
            rc.Client("127.0.0.1:1", channel=grpc.insecure_channel("127.0.0.1:1"),
                      root_certificates=b"x")


class SyncRefreshTest(_Servers):
    """--auth-leeway 0s: a stream ends at its token's exp exactly."""

    TTL = 4  # seconds: the first token's life

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.rotsyncd = cls.server("--auth-keys", cls.jwks, "--auth-leeway", "0s")

    def test_refresh_token_keeps_a_sync_stream_past_exp_and_without_it_one_ends(self):
        backend = self.client(self.rotsyncd.listen,
                              token=self.key.mint(sub="match-server", role="backend"))
        room = self.unique("sync")
        backend.create_room(room, tick_hz=30)
        backend.create_object(room, "ship", owner="alice", max_speed=30.0)
        iat = int(time.time())
        exp = iat + self.TTL

        def player(ttl):
            return self.key.mint(sub="alice", role="player", rooms=[room], iat=iat, ttl=ttl)

        short, fresh = player(self.TTL), player(600)
        # a: refreshed with a str; c: with the client's callable, asked again;
        # b: not refreshed.
        asked = []
        a = self.client(self.rotsyncd.listen, token=short).sync(room)
        b = self.client(self.rotsyncd.listen, token=short).sync(room)
        c = self.client(self.rotsyncd.listen,
                        token=lambda: asked.append(1) or (short if len(asked) == 1 else fresh)
                        ).sync(room)
        for s in (a, b, c):
            self.addCleanup(s.cancel)
            self.assertEqual(s.next_frame(timeout=FRAME_WAIT).kind, "SNAPSHOT")
        a.refresh_token(fresh)
        c.refresh_token()
        self.assertEqual(len(asked), 2)

        with self.assertRaises(rc.UnauthenticatedError) as e:
            for _ in range(20 * self.TTL):  # heartbeats: one a second
                b.next_frame(timeout=FRAME_WAIT)
        self.assertIn("expired", e.exception.details)
        self.assertIn("bearer_token", e.exception.details)
        self.assertGreaterEqual(time.time(), exp - 1)  # ended by the expiry, not before

        for s in (a, c):
            # Frames stamped after exp: the stream outlived its first token...
            for _ in range(20 * self.TTL):
                frame = s.next_frame(timeout=FRAME_WAIT)
                self.assertIsNotNone(frame, "the refreshed stream ended")
                if frame.server_time_ns > (exp + 1) * 1_000_000_000:
                    break
            else:
                self.fail("no frame after the first token's exp")
        # ...and still takes the player's targets.
        a.send({"ship": Target.axis_angle((0, 1, 0), 1.0)})
        for _ in range(300):
            frame = c.next_frame(timeout=FRAME_WAIT)
            self.assertIsNotNone(frame)
            if "ship" in frame.objects:
                break
        else:
            self.fail("the target sent after exp did not move the ship")
        a.close()
        for _ in range(300):
            if a.next_frame(timeout=FRAME_WAIT) is None:
                break  # half-closed: ended with OK
        else:
            self.fail("the stream did not end after close()")

    def test_refresh_for_another_principal_ends_the_stream(self):
        backend = self.client(self.rotsyncd.listen,
                              token=self.key.mint(sub="match-server", role="backend"))
        room = self.unique("sync")
        backend.create_room(room)
        s = self.client(self.rotsyncd.listen,
                        token=self.key.mint(sub="alice", role="player", rooms=[room])).sync(room)
        self.addCleanup(s.cancel)
        self.assertEqual(s.next_frame(timeout=FRAME_WAIT).kind, "SNAPSHOT")
        s.refresh_token(self.key.mint(sub="mallory", role="player", rooms=[room]))
        with self.assertRaises(rc.PermissionDeniedError) as e:
            for _ in range(100):
                s.next_frame(timeout=FRAME_WAIT)
        self.assertIn("message 1: bearer_token", e.exception.details)
        self.assertIn("must be for the principal that opened it", e.exception.details)
        with self.assertRaises(ValueError):
            s.refresh_token("")


if __name__ == "__main__":
    unittest.main()
