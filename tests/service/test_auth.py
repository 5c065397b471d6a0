"""Authentication and authorization from the outside (docs/SECURITY.md):
real rotsyncd processes with a JWK Set key file, driven by grpcio with
tokens minted by python3-jwt. Every refusal is checked for its code, the
key words of its message, its rotsync_auth_failures_total{reason} count,
and that nothing changed (read back with a backend token); every server's
stderr is checked, at the end of its class, for the tokens the class used.
"""
import base64
import json
import os
import queue
import re
import select
import signal
import subprocess
import tempfile
import time
import unittest

import grpc

from rotsyncd import (ROTSYNCD, BearerToken, FrameReader, Rotsyncd, ServerTestCase,
                      angle_between, axis_angle_quat, health_pb2, health_pb2_grpc, metric, pb,
                      pb_grpc, q, qt, reflection_pb2, reflection_pb2_grpc, run_rotsyncd,
                      start_outcome, wait_for)
from tokens import (Ed25519Key, HmacKey, b64url, claims, hs256_by_hand, mint, public_pem,
                    secret_parts, signed_by, stop_without_leaks, tamper_payload,
                    tamper_signature, unsigned, write_jwks)
import jwt

UNAUTH = grpc.StatusCode.UNAUTHENTICATED
DENIED = grpc.StatusCode.PERMISSION_DENIED
OK = grpc.StatusCode.OK
FAILURES = "rotsync_auth_failures_total"
RELOADS = "rotsync_auth_key_reloads_total"


def target(angle, axis=(0, 1, 0)):
    return pb.Target(quaternion=q(*axis_angle_quat(axis, angle)))


def ot(object_id, angle, axis=(0, 1, 0)):
    return pb.ObjectTarget(object_id=object_id, target=target(angle, axis))


class Requests:
    """The request side of a client or bidi stream, fed from the test."""

    def __init__(self):
        self.queue = queue.Queue()

    def put(self, item):
        self.queue.put(item)

    def close(self):
        self.queue.put(None)

    def __iter__(self):
        while True:
            item = self.queue.get()
            if item is None:
                return
            yield item


class AuthCase(ServerTestCase):
    """One rotsyncd with --auth-keys (an EdDSA key "ed-1" and an HS256 key
    "hs-1") per class; self.stub carries a backend token. Every token the
    class sends goes through remember(): tearDownClass fails if the
    server's stderr shows any of them, or their payload or signature."""

    FLAGS = ()
    KEY_FLAGS = ()

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="rotsync-auth-")
        cls.keys_path = os.path.join(cls.tmp.name, "keys.jwks")
        cls.ed = Ed25519Key("ed-1")
        cls.hs = HmacKey("hs-1")
        write_jwks(cls.keys_path, cls.ed, cls.hs)
        cls.sent = []
        # Debug: the more the server writes, the more the token check covers.
        cls.server = Rotsyncd(*cls.BASE_FLAGS, "--auth-keys", cls.keys_path, "--log-level",
                              "debug", *cls.FLAGS).start()
        cls.backend_token = cls.remember(mint(cls.ed, sub="game-backend", role="backend"))
        cls.stub = cls.server.stub(cls.server.channel(token=cls.backend_token))
        # One connection without credentials; stub_as() adds a token per call.
        cls.plain = cls.server.channel()
        cls.anonymous = pb_grpc.RotsyncServiceStub(cls.plain)

    @classmethod
    def tearDownClass(cls):
        try:
            stop_without_leaks(cls.server, cls.sent, cls.__name__)
        finally:
            cls.tmp.cleanup()

    @classmethod
    def remember(cls, token):
        cls.sent.append(token)
        return token

    def token(self, key=None, **kw):
        """A token by `key` (the EdDSA key by default) with claims(**kw)."""
        return self.remember(mint(key or self.ed, **kw))

    def stub_as(self, token):
        """A stub over the shared plain connection whose calls carry `token`."""
        self.remember(token)
        return pb_grpc.RotsyncServiceStub(grpc.intercept_channel(self.plain, BearerToken(token)))

    def count(self, reason):
        return metric(self.server.metrics(), FAILURES, reason=reason)

    def state(self, *rooms):
        """What a refused call could have changed, after two ticks of each
        room: every object's target, owner and speed, and the rooms."""
        objects = {}
        for rid in rooms:
            self.wait_ticks(rid, 2)
            objects[rid] = [(o.object_id, qt(o.target), o.owner, o.max_speed_rad_per_s)
                            for o in self.stub.ListObjects(
                                pb.ListObjectsRequest(room_id=rid, page_size=1000)).objects]
        listed = sorted((r.room_id, r.tick_hz, r.object_count) for r in self.stub.ListRooms(
            pb.ListRoomsRequest(page_size=1000)).rooms)
        return objects, listed

    def assertClean(self, details):
        """A status message never echoes a token or a part of one."""
        for t in self.sent:
            for s in secret_parts(t):
                self.assertNotIn(s, details)

    def assertRefused(self, code, reason, fn, request, contains=(), rooms=None, **kwargs):
        """fn(request) fails with `code`, its message holding `contains`,
        counted once under `reason`, and nothing changed."""
        rooms = self.rooms if rooms is None else rooms
        before = self.state(*rooms)
        n = self.count(reason)
        details = self.assertRpcError(code, fn, request, contains=contains, **kwargs)
        self.assertClean(details)
        self.assertEqual(self.state(*rooms), before, f"state changed by a refused call: {details}")
        self.assertEqual(self.count(reason), n + 1,
                         f"{FAILURES}{{reason={reason!r}}} not counted once for: {details}")
        return details

    def assertStreamRefused(self, code, reader, contains=(), before=None, timeout=5.0,
                            frameless=False):
        """A stream (FrameReader) ends with `code` and `contains`, and
        nothing changed since `before` (a state(), when given); `frameless`:
        it delivered no frame at all."""
        got, details = reader.wait_end(timeout)
        self.assertEqual(got, code, details)
        if frameless:
            self.assertEqual(reader.frames.qsize(), 0, "a refused stream delivered frames")
        for text in contains:
            self.assertIn(text, details)
        self.assertClean(details)
        if before is not None:
            self.assertEqual(self.state(*self.rooms), before)
        return details

    def targets(self, rid):
        return {o.object_id: qt(o.target) for o in self.stub.ListObjects(
            pb.ListObjectsRequest(room_id=rid, page_size=1000)).objects}

    def open_sync(self, stub):
        requests = Requests()
        reader = FrameReader(stub.Sync(iter(requests)))
        self.addCleanup(reader.call.cancel)
        self.addCleanup(requests.close)
        return requests, reader

    def subscribe_as(self, stub, rid):
        reader = self.subscribe(rid, stub=stub)
        self.addCleanup(reader.call.cancel)
        return reader


# --- tokens ---------------------------------------------------------------

class TokenTest(AuthCase):
    """Every way a token is refused (UNAUTHENTICATED, with its reason), and
    the ones that must pass. The player "alice" may steer object "a" of her
    room: each bad token tries exactly that."""

    LEEWAY = 5
    FLAGS = ("--auth-issuers", "test-backend,second-backend", "--auth-max-ttl", "1h",
             "--auth-leeway", f"{LEEWAY}s")

    def setUp(self):
        self.rid = self.room()
        self.obj(self.rid, "a", speed=30.0, owner="alice")
        self.rooms = [self.rid]

    def alice(self, **kw):
        c = claims(sub="alice", rooms=[self.rid])
        c.update(kw)
        return c

    def set_a(self, stub, angle=0.5, **kwargs):
        return stub.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id="a",
                                                  target=target(angle)), **kwargs)

    def assertTokenRefused(self, token, reason, contains, angle=0.5):
        """alice's SetTarget with `token`: UNAUTHENTICATED for `reason`."""
        stub = self.stub_as(token)
        return self.assertRefused(UNAUTH, reason, stub.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="a", target=target(angle)), contains)

    def assertAccepted(self, token, angle):
        self.set_a(self.stub_as(token), angle)
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(self.targets(self.rid)["a"], axis_angle_quat((0, 1, 0), angle))

    def test_good_tokens_accepted(self):
        # The control for every refusal below: the same call, a good token.
        self.assertAccepted(self.token(sub="alice", rooms=[self.rid]), 0.3)
        # aud may be an array holding the audience; typ JWT is fine.
        self.assertAccepted(self.remember(self.ed.sign(
            self.alice(aud=["another-service", "rotsync"]), {"typ": "JWT"})), 0.5)
        # The second trusted issuer.
        self.assertAccepted(self.token(sub="alice", rooms=[self.rid], iss="second-backend"), 0.6)

    def test_hs256_key_accepted(self):
        # HS256 for the HS256 key: both algorithms work, on every kind of call.
        token = self.token(self.hs, sub="alice", rooms=[self.rid])
        self.assertAccepted(token, 0.4)
        stub = self.stub_as(token)
        self.assertEqual(stub.GetObject(pb.GetObjectRequest(room_id=self.rid,
                                                            object_id="a")).object.owner, "alice")
        reader = self.subscribe_as(stub, self.rid)
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        self.assertEqual(stub.PushTargets(iter([pb.PushTargetsRequest(
            room_id=self.rid, targets=[ot("a", 0.45)])]), timeout=10).accepted_count, 1)

    def test_no_log_injection(self):
        """Strings from a refused token (kid, alg, iss) are quoted: a newline
        in them cannot start a line of the log or of the status message."""
        forged = "2000-01-01T00:00:00.000Z info  rotsyncd: refused nothing"
        cases = [
            (self.remember(jwt.encode(self.alice(), self.ed.private, algorithm="EdDSA",
                                      headers={"kid": f"x\n{forged}"})), "unknown_kid"),
            (self.remember(signed_by(unsigned(self.alice(), {"alg": f"HS\n{forged}",
                                                             "kid": "ed-1"}), self.ed)),
             "algorithm"),
            (self.token(sub="alice", rooms=[self.rid], iss=f"evil\n{forged}"), "wrong_issuer"),
        ]
        for token, reason in cases:
            with self.subTest(reason):
                details = self.assertTokenRefused(token, reason, [])
                self.assertNotIn("\n", details)
        self.assertNotIn("\n" + forged, self.server.stderr())
        self.assertFalse([l for l in self.server.stderr().splitlines()
                          if l.startswith("2000-01-01")])

    def test_missing(self):
        before = self.count("missing")
        self.assertRefused(UNAUTH, "missing", self.anonymous.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="a", target=target(0.5)),
            ["no credentials", "authorization: Bearer"])
        # Also for reads, and for the backend-only calls.
        self.assertRefused(UNAUTH, "missing", self.anonymous.GetRoom,
                           pb.GetRoomRequest(room_id=self.rid), ["no credentials"])
        self.assertRefused(UNAUTH, "missing", self.anonymous.CreateRoom,
                           pb.CreateRoomRequest(room_id="made-without-token"), ["no credentials"])
        self.assertRefused(UNAUTH, "missing", self.anonymous.ListRooms, pb.ListRoomsRequest(),
                           ["no credentials"])
        reader = self.subscribe(self.rid, stub=self.anonymous)
        self.assertStreamRefused(UNAUTH, reader, ["no credentials"], frameless=True)
        self.assertEqual(self.count("missing"), before + 5)

    def test_expired(self):
        now = int(time.time())
        exp = now - 3 * self.LEEWAY
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], iat=exp - 60, ttl=60),
                                "expired", ["expired", str(exp), f"leeway {self.LEEWAY} s"])

    def test_expired_within_leeway_accepted(self):
        now = int(time.time())
        self.assertAccepted(self.token(sub="alice", rooms=[self.rid], iat=now - 62, ttl=60), 0.7)

    def test_not_yet_valid(self):
        nbf = int(time.time()) + 60
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], nbf=nbf),
                                "not_yet_valid", ["not valid before", str(nbf), "nbf"])
        iat = int(time.time()) + 60
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], iat=iat),
                                "not_yet_valid", ["issued in the future", str(iat)])

    def test_stream_ends_at_exp_plus_leeway(self):
        """A token expired less than the leeway ago opens a stream, which
        ends at exp + leeway (not at once, not never)."""
        exp = int(time.time()) - 2
        token = self.token(sub="alice", rooms=[self.rid], iat=exp - 60, ttl=60)
        reader = self.subscribe_as(self.stub_as(token), self.rid)
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        code, details = reader.wait_end(timeout=exp + self.LEEWAY - time.time() + 3)
        ended = time.time()
        self.assertEqual(code, UNAUTH, details)
        self.assertIn("expired", details)
        self.assertGreaterEqual(ended, exp + self.LEEWAY - 0.25)

    def test_nbf_within_leeway_accepted(self):
        self.assertAccepted(self.token(sub="alice", rooms=[self.rid],
                                       nbf=int(time.time()) + self.LEEWAY - 3), 0.8)

    def test_wrong_audience(self):
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], aud="other-game"),
                                "wrong_audience", ["aud", "'rotsync'"])
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid],
                                           aud=["other-game", "rotsync-eu"]),
                                "wrong_audience", ["aud", "'rotsync'"])
        no_aud = self.alice()
        del no_aud["aud"]
        self.assertTokenRefused(self.remember(self.ed.sign(no_aud)), "wrong_audience",
                                ["no 'aud'", "'rotsync'"])

    def test_wrong_issuer(self):
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], iss="evil-backend"),
                                "wrong_issuer", ["issuer", "'evil-backend'", "not trusted"])

    def test_lifetime_over_max_ttl(self):
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], ttl=7200),
                                "lifetime", ["lifetime", "7200", "3600"])
        # exp before iat is no lifetime either.
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], ttl=-10),
                                "lifetime", ["lifetime", "not positive"])

    def test_unknown_kid(self):
        stranger = Ed25519Key("ed-unknown")
        self.assertTokenRefused(self.token(stranger, sub="alice", rooms=[self.rid]),
                                "unknown_kid", ["kid", "'ed-unknown'"])
        no_kid = self.remember(jwt.encode(self.alice(), self.ed.private, algorithm="EdDSA"))
        self.assertTokenRefused(no_kid, "unknown_kid", ["kid"])

    def test_right_kid_wrong_key(self):
        impostor = Ed25519Key("ed-1")  # another private key under the trusted kid
        self.assertTokenRefused(self.token(impostor, sub="alice", rooms=[self.rid]),
                                "bad_signature", ["signature", "'ed-1'"])

    def test_tampered_payload(self):
        good = self.token(sub="alice", rooms=[self.rid])
        forged = self.remember(tamper_payload(good, role="backend", rooms="*"))
        self.assertTokenRefused(forged, "bad_signature", ["signature", "'ed-1'"])
        # The forged "backend" may not create a room either.
        self.assertRefused(UNAUTH, "bad_signature", self.stub_as(forged).CreateRoom,
                           pb.CreateRoomRequest(room_id="forged-room"), ["signature"])
        hs_forged = self.remember(tamper_payload(
            self.token(self.hs, sub="alice", rooms=[self.rid]), sub="bob"))
        self.assertTokenRefused(hs_forged, "bad_signature", ["signature", "'hs-1'"])

    def test_tampered_signature(self):
        for key in (self.ed, self.hs):
            with self.subTest(key.alg):
                bad = self.remember(tamper_signature(self.token(key, sub="alice",
                                                                rooms=[self.rid])))
                self.assertTokenRefused(bad, "bad_signature", ["signature", repr(key.kid)])

    def test_alg_none(self):
        body = self.alice(role="backend", rooms="*")
        # An empty signature segment.
        self.assertTokenRefused(self.remember(unsigned(body, {"alg": "none", "kid": "ed-1"})),
                                "algorithm", ["'none'"])
        self.assertTokenRefused(self.remember(unsigned(body, {"alg": "none"})),
                                "algorithm", ["'none'"])
        # A real EdDSA signature of header.payload by the trusted key.
        for alg in ("none", "None", "NONE"):
            with self.subTest(alg=alg):
                self.assertTokenRefused(self.remember(signed_by(unsigned(
                    body, {"alg": alg, "kid": "ed-1"}), self.ed)), "algorithm", [repr(alg)])
        # Without a signature segment at all: not a compact JWS.
        self.assertTokenRefused(self.remember(unsigned(body, {"alg": "none", "kid": "ed-1"})[:-1]),
                                "malformed", ["3 base64url segments", "got 2"])

    def test_algorithm_confusion(self):
        """HS256 "signed" with the EdDSA key's public bytes, under its kid."""
        body = self.alice(role="backend", rooms="*")
        forged = self.remember(jwt.encode(body, self.ed.public_raw, algorithm="HS256",
                                          headers={"kid": "ed-1"}))
        self.assertTokenRefused(forged, "algorithm", ["'HS256'", "'ed-1'", "EdDSA"])
        self.assertRefused(UNAUTH, "algorithm", self.stub_as(forged).CreateRoom,
                           pb.CreateRoomRequest(room_id="confused-room"), ["algorithm"])
        # The same with the other encodings of the public key as the secret.
        for name, secret in (("jwk x", self.ed.public_jwk()["x"].encode()),
                             ("pem", public_pem(self.ed))):
            with self.subTest(name):
                self.assertTokenRefused(self.remember(hs256_by_hand(
                    body, secret, {"alg": "HS256", "kid": "ed-1", "typ": "JWT"})),
                    "algorithm", ["'HS256'", "EdDSA"])
        # And the other way round: EdDSA under the HS256 key's kid.
        self.assertTokenRefused(self.remember(jwt.encode(
            body, self.ed.private, algorithm="EdDSA", headers={"kid": "hs-1"})),
            "algorithm", ["'EdDSA'", "'hs-1'", "HS256"])

    def test_bad_headers_and_claims(self):
        body = self.alice()
        self.assertTokenRefused(self.remember(self.ed.sign(body, {"crit": ["exp"]})),
                                "malformed", ["crit"])
        self.assertTokenRefused(self.remember(self.ed.sign(body, {"typ": "at+jwt"})),
                                "malformed", ["typ", "JWT"])
        self.assertTokenRefused(self.token(sub="alice", rooms=[self.rid], role="admin"),
                                "bad_claims", ["role", "'admin'"])
        no_sub = self.alice()
        del no_sub["sub"]
        self.assertTokenRefused(self.remember(self.ed.sign(no_sub)), "bad_claims",
                                ["'sub'", "required"])
        for sub, words in (("", ["'sub'", "empty"]), ("x" * 129, ["'sub'", "129", "128"]),
                           ("ali\x07ce", ["'sub'", "control"])):
            with self.subTest(sub=sub[:10]):
                self.assertTokenRefused(self.token(sub=sub, rooms=[self.rid]), "bad_claims",
                                        words)
        self.assertAccepted(self.token(sub="x" * 128, rooms=[self.rid], own=["alice"]), 0.35)
        self.assertTokenRefused(self.token(sub="alice", rooms="r1"), "bad_claims",
                                ["'rooms'"])
        self.assertTokenRefused(self.remember("!!!." + self.token(sub="alice").split(".", 1)[1]),
                                "malformed", ["header", "base64url"])
        big = self.token(sub="alice", rooms=[self.rid], pad="x" * 5000)
        self.assertTokenRefused(big, "too_large", ["bytes", "4096"])

    def test_malformed_authorization(self):
        good = self.token(sub="alice", rooms=[self.rid])
        request = pb.SetTargetRequest(room_id=self.rid, object_id="a", target=target(0.9))
        for value in (good, f"Basic {base64.b64encode(b'alice:pw').decode()}", "Bearer",
                      f"Token {good}", f"Bearer: {good}"):
            with self.subTest(value=value[:12]):
                self.assertRefused(UNAUTH, "malformed", self.anonymous.SetTarget, request,
                                   ["'Bearer <token>'"], metadata=[("authorization", value)])
        # Two authorization entries, both good: refused, not either taken.
        self.assertRefused(UNAUTH, "malformed", self.anonymous.SetTarget, request,
                           ["more than one authorization"],
                           metadata=[("authorization", f"Bearer {good}"),
                                     ("authorization", f"Bearer {good}")])
        # Bearer with two spaces: the token starts with a space.
        self.assertRefused(UNAUTH, "malformed", self.anonymous.SetTarget, request, [],
                           metadata=[("authorization", f"Bearer  {good}")])

    def test_metrics_count_each_reason(self):
        """One of each refusal, then every counter read once: each moved by
        exactly one (and permission_denied, which a token cannot cause, not)."""
        now = int(time.time())
        reasons = {
            "missing": None,
            "malformed": "a.b",
            "unknown_kid": self.token(Ed25519Key("ed-other"), sub="alice"),
            "algorithm": self.remember(unsigned(self.alice(), {"alg": "none", "kid": "ed-1"})),
            "bad_signature": self.remember(tamper_signature(self.token(sub="alice"))),
            "expired": self.token(sub="alice", iat=now - 100, ttl=60),
            "not_yet_valid": self.token(sub="alice", nbf=now + 100),
            "wrong_audience": self.token(sub="alice", aud="elsewhere"),
            "wrong_issuer": self.token(sub="alice", iss="nobody"),
            "lifetime": self.token(sub="alice", ttl=4000),
            "bad_claims": self.token(sub="alice", role="root"),
            "too_large": self.token(sub="alice", pad="y" * 5000),
        }
        labels = list(reasons) + ["permission_denied", "certificate"]
        m = self.server.metrics()
        before = {r: metric(m, FAILURES, reason=r) for r in labels}
        for reason, token in reasons.items():
            stub = self.anonymous if token is None else self.stub_as(token)
            with self.assertRaises(grpc.RpcError) as cm:
                stub.GetRoom(pb.GetRoomRequest(room_id=self.rid))
            self.assertEqual(cm.exception.code(), UNAUTH, reason)
        m = self.server.metrics()
        after = {r: metric(m, FAILURES, reason=r) for r in labels}
        for reason in reasons:
            self.assertEqual(after[reason], before[reason] + 1, reason)
        self.assertEqual(after["permission_denied"], before["permission_denied"])
        self.assertEqual(after["certificate"], before["certificate"])

    def test_refusal_messages_name_no_token(self):
        """The refusal lines of this class name the reason and the caller,
        and (tearDownClass) no token. Lines are rate-limited (10/s, burst 20):
        provoke a fresh one and wait for it."""
        bad = self.remember(tamper_signature(self.token(sub="alice", rooms=[self.rid])))
        with self.assertRaises(grpc.RpcError):
            self.stub_as(bad).GetObject(pb.GetObjectRequest(room_id=self.rid, object_id="a"))
        pattern = re.compile(r"refused GetObject of an unauthenticated caller from "
                             r"ipv4:127\.0\.0\.1:\d+: UNAUTHENTICATED \(bad_signature\) "
                             r"token signature does not verify with key 'ed-1'")
        wait_for(lambda: pattern.search(self.server.stderr()) or self.provoke_again(bad), 10,
                 "the bad_signature refusal line")

    def provoke_again(self, bad):
        # The line may have been suppressed by the rate limit: refuse again.
        try:
            self.stub_as(bad).GetObject(pb.GetObjectRequest(room_id=self.rid, object_id="a"))
        except grpc.RpcError:
            pass
        return None


class ExpiryBoundaryTest(AuthCase):
    FLAGS = ("--auth-leeway", "0s")

    def setUp(self):
        self.rid = self.room()
        self.obj(self.rid, "a", owner="alice")
        self.rooms = [self.rid]

    # RFC 7519 4.1.4: a token is not accepted "on or after" its exp (with
    # --auth-leeway 0s, from the second of exp on), as streams end at exp.
    def test_token_refused_at_its_exp(self):
        # Early in a second, so that the call is made in the second of exp.
        wait_for(lambda: time.time() % 1.0 < 0.3, 2, "the start of a second", interval=0.005)
        now = int(time.time())
        token = self.token(sub="alice", rooms=[self.rid], iat=now - 60, ttl=60)  # exp == now
        self.assertRpcError(UNAUTH, self.stub_as(token).GetRoom,
                            pb.GetRoomRequest(room_id=self.rid), contains=["expired"])


# --- who may do what ------------------------------------------------------

class PolicyTest(AuthCase):
    """Roles, rooms and owners. Room `rid` holds "a" (owner alice), "b"
    (bob), "red" (team-red), "free" (no owner); room `rid2` holds "a"
    (alice) too."""

    FLAGS = ("--auth-leeway", "5s")

    def setUp(self):
        self.rid, self.rid2 = self.room(), self.room()
        for oid, owner in (("a", "alice"), ("b", "bob"), ("red", "team-red"), ("free", "")):
            self.obj(self.rid, oid, speed=30.0, owner=owner)
        self.obj(self.rid2, "a", speed=30.0, owner="alice")
        self.rooms = [self.rid, self.rid2]
        self.alice = self.stub_as(self.token(sub="alice", rooms=[self.rid]))

    def wait_target(self, rid, oid, angle, axis=(0, 1, 0)):
        want = axis_angle_quat(axis, angle)
        wait_for(lambda: angle_between(self.targets(rid)[oid], want) < 1e-5, 5,
                 f"target {angle} of {oid}")

    def assertTarget(self, rid, oid, angle, axis=(0, 1, 0)):
        self.wait_ticks(rid, 2)
        self.assertSameRotation(self.targets(rid)[oid], axis_angle_quat(axis, angle))

    def test_player_steers_its_objects(self):
        self.alice.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id="a",
                                                 target=target(0.2)))
        self.assertTarget(self.rid, "a", 0.2)
        self.alice.BatchSetTargets(pb.BatchSetTargetsRequest(room_id=self.rid, targets=[
            ot("a", 0.3), ot("a", 0.4)]))
        self.assertTarget(self.rid, "a", 0.4)
        resp = self.alice.PushTargets(iter([pb.PushTargetsRequest(
            room_id=self.rid, targets=[ot("a", 0.5)])]), timeout=10)
        self.assertEqual(resp.accepted_count, 1)
        self.assertTarget(self.rid, "a", 0.5)
        requests, reader = self.open_sync(self.alice)
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.6)])))
        self.wait_target(self.rid, "a", 0.6)
        requests.close()
        self.assertEqual(reader.wait_end()[0], OK)

    def test_wrong_room(self):
        r2 = self.rid2
        words = [f"'{r2}'", "not in its token's rooms", "player 'alice'"]
        self.assertRefused(DENIED, "permission_denied", self.alice.GetRoom,
                           pb.GetRoomRequest(room_id=r2), words)
        self.assertRefused(DENIED, "permission_denied", self.alice.GetObject,
                           pb.GetObjectRequest(room_id=r2, object_id="a"), words)
        self.assertRefused(DENIED, "permission_denied", self.alice.ListObjects,
                           pb.ListObjectsRequest(room_id=r2), words)
        # alice owns "a" of r2 too: the room alone refuses it.
        self.assertRefused(DENIED, "permission_denied", self.alice.SetTarget,
                           pb.SetTargetRequest(room_id=r2, object_id="a", target=target(1.0)),
                           words)
        self.assertRefused(DENIED, "permission_denied", self.alice.BatchSetTargets,
                           pb.BatchSetTargetsRequest(room_id=r2, targets=[ot("a", 1.0)]), words)
        self.assertRefused(DENIED, "permission_denied", self.alice.PushTargets,
                           iter([pb.PushTargetsRequest(room_id=r2, targets=[ot("a", 1.0)])]),
                           words + ["message 0"], timeout=10)
        before = self.state(*self.rooms)
        n = self.count("permission_denied")
        self.assertStreamRefused(DENIED, self.subscribe_as(self.alice, r2), words, before=before,
                                 frameless=True)
        requests, reader = self.open_sync(self.alice)
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=r2)))
        self.assertStreamRefused(DENIED, reader, words + ["message 0"], before=before,
                                 frameless=True)
        self.assertEqual(self.count("permission_denied"), n + 2)
        # A room that does not exist, outside the token: refused, not NOT_FOUND.
        self.assertRefused(DENIED, "permission_denied", self.alice.GetRoom,
                           pb.GetRoomRequest(room_id="no-such-room"),
                           ["'no-such-room'", "not in its token's rooms"])

    def test_foreign_object_set_target(self):
        self.assertRefused(DENIED, "permission_denied", self.alice.SetTarget,
                           pb.SetTargetRequest(room_id=self.rid, object_id="b",
                                               target=target(1.1)),
                           ["object_id", "player 'alice'", "object 'b'", f"room '{self.rid}'",
                            "owned by neither 'alice'"])

    def test_foreign_object_in_batch(self):
        before = self.targets(self.rid)
        self.assertRefused(DENIED, "permission_denied", self.alice.BatchSetTargets,
                           pb.BatchSetTargetsRequest(room_id=self.rid, targets=[
                               ot("a", 1.2), ot("a", 1.3), ot("b", 1.4), ot("a", 1.5)]),
                           ["targets[2].object_id", "object 'b'", "player 'alice'"])
        self.assertEqual(self.targets(self.rid), before)  # "a" untouched too

    def test_foreign_object_in_push_targets(self):
        details = self.assertRefused(DENIED, "permission_denied", self.alice.PushTargets, iter([
            pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 0.7)]),
            pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 0.8)]),
            pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 0.9), ot("b", 0.9)]),
            pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 1.0)])]),
            ["message 2", "targets[1].object_id", "object 'b'"], rooms=[self.rid2], timeout=10)
        # Messages 0 and 1 stay; nothing of 2 (nor 3) was applied.
        self.assertTarget(self.rid, "a", 0.8)
        self.assertEqual(self.targets(self.rid)["b"], (0.0, 0.0, 0.0, 1.0), details)

    def test_foreign_object_in_sync(self):
        n = self.count("permission_denied")
        requests, reader = self.open_sync(self.alice)
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        reader.next()
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.35)])))
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.45),
                                                                    ot("b", 0.45)])))
        self.assertStreamRefused(DENIED, reader,
                                 ["message 2", "targets.targets[1].object_id", "object 'b'"])
        self.assertEqual(self.count("permission_denied"), n + 1)
        self.assertTarget(self.rid, "a", 0.35)
        self.assertEqual(self.targets(self.rid)["b"], (0.0, 0.0, 0.0, 1.0))

    def test_own_labels(self):
        red = self.stub_as(self.token(sub="carol", rooms=[self.rid], own=["team-red"]))
        red.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id="red", target=target(0.25)))
        self.assertTarget(self.rid, "red", 0.25)
        red.BatchSetTargets(pb.BatchSetTargetsRequest(room_id=self.rid, targets=[
            ot("red", 0.55)]))
        self.assertTarget(self.rid, "red", 0.55)
        # The label is no licence for the others' objects.
        self.assertRefused(DENIED, "permission_denied", red.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="a", target=target(0.1)), ["object 'a'", "'carol'"])
        # And alice, without the label, may not steer "red".
        self.assertRefused(DENIED, "permission_denied", self.alice.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="red", target=target(0.1)), ["object 'red'"])

    def test_unowned_objects_are_backends_only(self):
        everyone = self.stub_as(self.token(sub="mallory", rooms="*",
                                           own=["alice", "bob", "team-red", "free"]))
        for stub, who in ((self.alice, "alice"), (everyone, "mallory")):
            with self.subTest(who):
                self.assertRefused(DENIED, "permission_denied", stub.SetTarget,
                                   pb.SetTargetRequest(room_id=self.rid, object_id="free",
                                                       target=target(0.3)),
                                   ["object 'free'", f"player '{who}'"])
        self.stub.SetTarget(pb.SetTargetRequest(room_id=self.rid, object_id="free",
                                                target=target(0.3)))
        self.assertTarget(self.rid, "free", 0.3)

    def backend_only_calls(self):
        return [("CreateRoom", pb.CreateRoomRequest(room_id=self.unique("made"))),
                ("DeleteRoom", pb.DeleteRoomRequest(room_id=self.rid)),
                ("ListRooms", pb.ListRoomsRequest()),
                ("CreateObject", pb.CreateObjectRequest(room_id=self.rid, object_id="new",
                                                        owner="alice")),
                ("DeleteObject", pb.DeleteObjectRequest(room_id=self.rid, object_id="a")),
                ("SetObjectSpeed", pb.SetObjectSpeedRequest(room_id=self.rid, object_id="a",
                                                            max_speed_rad_per_s=0.1))]

    def test_player_backend_only_calls(self):
        star = self.stub_as(self.token(sub="alice", rooms="*", own=["team-red"]))
        for method, request in self.backend_only_calls():
            for stub, name in ((self.alice, "rooms"), (star, "star")):
                with self.subTest(method=method, token=name):
                    self.assertRefused(DENIED, "permission_denied", getattr(stub, method),
                                       request, ["player 'alice'", f"call {method}",
                                                 "backends only"])

    def test_spectator_reads_only(self):
        # Named "alice", owner of "a": the role decides, not the name.
        spec = self.stub_as(self.token(sub="alice", role="spectator", rooms=[self.rid]))
        self.assertEqual(spec.GetRoom(pb.GetRoomRequest(room_id=self.rid)).room.room_id, self.rid)
        self.assertEqual(spec.GetObject(pb.GetObjectRequest(room_id=self.rid,
                                                            object_id="a")).object.owner, "alice")
        self.assertEqual(len(spec.ListObjects(pb.ListObjectsRequest(room_id=self.rid)).objects), 4)
        reader = self.subscribe_as(spec, self.rid)
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        reader.next()  # and the deltas
        words = ["spectator 'alice'", "read-only"]
        self.assertRefused(DENIED, "permission_denied", spec.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="a", target=target(0.4)), words + ["call SetTarget"])
        self.assertRefused(DENIED, "permission_denied", spec.BatchSetTargets,
                           pb.BatchSetTargetsRequest(room_id=self.rid, targets=[ot("a", 0.4)]),
                           words + ["call BatchSetTargets"])
        self.assertRefused(DENIED, "permission_denied", spec.PushTargets, iter([
            pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 0.4)])]),
            words + ["call PushTargets"], timeout=10)
        before = self.state(*self.rooms)
        n = self.count("permission_denied")
        requests, sync = self.open_sync(spec)
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.4)])))
        self.assertStreamRefused(DENIED, sync, words + ["call Sync"], before=before,
                                 frameless=True)
        self.assertEqual(self.count("permission_denied"), n + 1)
        # Outside its rooms, not even reads.
        self.assertRefused(DENIED, "permission_denied", spec.GetRoom,
                           pb.GetRoomRequest(room_id=self.rid2), [f"'{self.rid2}'"])
        self.assertStreamRefused(DENIED, self.subscribe_as(spec, self.rid2), [f"'{self.rid2}'"],
                                 frameless=True)
        for method, request in self.backend_only_calls():
            with self.subTest(method):
                self.assertRefused(DENIED, "permission_denied", getattr(spec, method), request,
                                   ["spectator 'alice'", "backends only"])
        # The subscription went on through all this.
        reader.next()

    def test_rooms_star(self):
        star = self.stub_as(self.token(sub="alice", rooms="*"))
        for rid in (self.rid, self.rid2):
            self.assertEqual(star.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)
        self.assertEqual(self.subscribe_as(star, self.rid2).next().kind, pb.FRAME_KIND_SNAPSHOT)
        star.SetTarget(pb.SetTargetRequest(room_id=self.rid2, object_id="a", target=target(0.65)))
        self.assertTarget(self.rid2, "a", 0.65)
        self.assertRefused(DENIED, "permission_denied", star.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="b", target=target(0.1)), ["object 'b'"])
        self.assertRefused(DENIED, "permission_denied", star.CreateRoom,
                           pb.CreateRoomRequest(room_id="star-made"), ["backends only"])
        # "*" as the only array entry means the same.
        star_list = self.stub_as(self.token(sub="viewer", role="spectator", rooms=["*"]))
        self.assertEqual(self.subscribe_as(star_list, self.rid).next().kind,
                         pb.FRAME_KIND_SNAPSHOT)

    def test_default_scope_is_least_privilege(self):
        # No rooms claim: no rooms.
        roomless = self.stub_as(self.token(sub="alice"))
        self.assertRefused(DENIED, "permission_denied", roomless.GetRoom,
                           pb.GetRoomRequest(room_id=self.rid), ["not in its token's rooms"])
        # No role claim: a spectator.
        roleless = self.stub_as(self.token(sub="alice", role=None, rooms=[self.rid]))
        roleless.GetRoom(pb.GetRoomRequest(room_id=self.rid))
        self.assertRefused(DENIED, "permission_denied", roleless.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="a", target=target(0.2)), ["spectator 'alice'"])


# --- tokens ending while a stream runs ------------------------------------

class StreamExpiryTest(AuthCase):
    """--auth-leeway 0s; tokens that expire a few seconds after they are minted."""

    FLAGS = ("--auth-leeway", "0s")
    TTL = 2

    def setUp(self):
        self.rid = self.room()
        self.obj(self.rid, "a", speed=30.0, owner="alice")
        self.rooms = [self.rid]

    def short(self, sub="alice", **kw):
        """A token that expires TTL s from now (whole seconds), and its exp."""
        now = int(time.time())
        return self.token(sub=sub, rooms=[self.rid], iat=now, ttl=self.TTL, **kw), now + self.TTL

    def frame_after(self, reader, unix_s, timeout=10.0):
        """Reads a stream until a frame stamped after unix_s (server time)."""
        deadline = time.monotonic() + timeout
        while True:
            f = reader.next(max(0.01, deadline - time.monotonic()))
            if f.server_time.seconds + f.server_time.nanos / 1e9 > unix_s:
                return f

    def test_subscribe_ends_when_its_token_expires(self):
        token, exp = self.short()
        backend = self.subscribe_as(self.stub, self.rid)
        player = self.subscribe_as(self.stub_as(token), self.rid)
        self.assertEqual(player.next().kind, pb.FRAME_KIND_SNAPSHOT)
        backend.next()
        n = self.count("expired")
        code, details = player.wait_end(timeout=exp - time.time() + 3)
        ended = time.time()
        self.assertEqual(code, UNAUTH, details)
        self.assertIn("expired", details)
        self.assertIn(str(exp), details)
        self.assertGreaterEqual(ended, exp - 0.25, "ended before its token expired")
        self.assertEqual(self.count("expired"), n + 1)
        # The backend's stream on the same room goes on.
        self.frame_after(backend, ended + 0.2)
        self.assertFalse(backend.done.is_set())
        # The token, verified and cached when the stream opened, is refused
        # (a second past exp: see ExpiryBoundaryTest).
        self.frame_after(backend, exp + 1.05)
        self.assertRefused(UNAUTH, "expired", self.stub_as(token).GetRoom,
                           pb.GetRoomRequest(room_id=self.rid), ["expired", str(exp)])

    # A stream ended because its token expired is a refusal like any other:
    # counted and logged with the reason, the principal and the peer.
    def test_stream_expiry_is_logged(self):
        token, exp = self.short(sub="dave")
        player = self.subscribe_as(self.stub_as(token), self.rid)
        player.next()
        self.assertEqual(player.wait_end(timeout=exp - time.time() + 3)[0], UNAUTH)
        self.server.wait_stderr(re.compile(
            r"refused Subscribe of player 'dave' from ipv4:127\.0\.0\.1:\d+: "
            r"UNAUTHENTICATED \(expired\)"), timeout=2)

    def test_sync_refreshed_token_keeps_it_going(self):
        self.assertIn("bearer_token", pb.SyncRequest.DESCRIPTOR.fields_by_name)
        self.assertEqual(pb.SyncRequest.DESCRIPTOR.fields_by_name["bearer_token"]
                         .containing_oneof.name, "kind")
        token, exp = self.short()
        requests, reader = self.open_sync(self.stub_as(token))
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        fresh = self.token(sub="alice", rooms=[self.rid], ttl=120)
        requests.put(pb.SyncRequest(bearer_token=fresh))
        self.frame_after(reader, exp + 1.5)
        self.assertFalse(reader.done.is_set(), (reader.code, reader.details))
        # Pushes past the first token's expiry are accepted (the fresh one holds).
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.75)])))
        wait_for(lambda: self.targets(self.rid)["a"] != (0.0, 0.0, 0.0, 1.0), 5, "the push")
        self.assertSameRotation(self.targets(self.rid)["a"], axis_angle_quat((0, 1, 0), 0.75))
        requests.close()
        self.assertEqual(reader.wait_end()[0], OK)

    def test_sync_refresh_for_another_principal_refused(self):
        token = self.token(sub="alice", rooms=[self.rid])
        cases = [
            ("another subject", self.token(sub="bob", rooms=[self.rid]), DENIED,
             "permission_denied", ["message 1", "bearer_token", "player 'alice'", "player 'bob'"]),
            ("another issuer", self.token(sub="alice", rooms=[self.rid], iss="other-backend"),
             DENIED, "permission_denied", ["message 1", "bearer_token"]),
            ("not this room", self.token(sub="alice", rooms=["elsewhere"]), DENIED,
             "permission_denied", ["message 1", f"'{self.rid}'"]),
            ("a spectator's", self.token(sub="alice", role="spectator", rooms=[self.rid]),
             DENIED, "permission_denied", ["message 1", "spectator 'alice'", "read-only"]),
            ("a bad signature", self.remember(tamper_signature(
                self.token(sub="alice", rooms=[self.rid]))), UNAUTH, "bad_signature",
             ["message 1", "signature"]),
            ("already expired", self.token(sub="alice", rooms=[self.rid],
                                           iat=int(time.time()) - 100, ttl=60), UNAUTH,
             "expired", ["message 1", "expired"]),
        ]
        for name, fresh, code, reason, words in cases:
            with self.subTest(name):
                n = self.count(reason)
                requests, reader = self.open_sync(self.stub_as(token))
                requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
                reader.next()
                requests.put(pb.SyncRequest(bearer_token=fresh))
                requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 1.25)])))
                self.assertStreamRefused(code, reader, words)
                self.assertEqual(self.count(reason), n + 1)
                self.wait_ticks(self.rid, 2)
                self.assertEqual(self.targets(self.rid)["a"], (0.0, 0.0, 0.0, 1.0))

    def test_sync_push_after_expiry_refused(self):
        token, exp = self.short()
        backend = self.subscribe_as(self.stub, self.rid)
        requests, reader = self.open_sync(self.stub_as(token))
        requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=self.rid)))
        reader.next()
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 0.15)])))
        wait_for(lambda: self.targets(self.rid)["a"] != (0.0, 0.0, 0.0, 1.0), 5, "the push")
        # Past exp by the server's clock, then a push: never applied.
        self.frame_after(backend, exp + 1.0)
        requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=[ot("a", 1.15)])))
        code, details = reader.wait_end(5)
        self.assertEqual(code, UNAUTH, details)
        self.assertIn("expired", details)
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(self.targets(self.rid)["a"], axis_angle_quat((0, 1, 0), 0.15))

    def test_push_targets_after_expiry_refused(self):
        token, exp = self.short()
        backend = self.subscribe_as(self.stub, self.rid)
        requests = Requests()
        self.addCleanup(requests.close)
        future = self.stub_as(token).PushTargets.future(iter(requests), timeout=15)
        requests.put(pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 0.15)]))
        wait_for(lambda: self.targets(self.rid)["a"] != (0.0, 0.0, 0.0, 1.0), 5, "the push")
        self.frame_after(backend, exp + 1.0)
        requests.put(pb.PushTargetsRequest(room_id=self.rid, targets=[ot("a", 1.15)]))
        requests.close()
        error = future.exception(timeout=10)
        self.assertIsNotNone(error, "PushTargets outlived its token")
        self.assertEqual(error.code(), UNAUTH, error.details())
        self.assertIn("expired", error.details())
        self.wait_ticks(self.rid, 2)
        self.assertSameRotation(self.targets(self.rid)["a"], axis_angle_quat((0, 1, 0), 0.15))


# --- key file reloads -----------------------------------------------------

class KeyReloadCase(AuthCase):
    """A server of its own per test (each rewrites the key file)."""

    INTERVAL = "200ms"

    @classmethod
    def setUpClass(cls):
        cls.sent = []

    @classmethod
    def tearDownClass(cls):
        pass

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rotsync-keys-")
        self.addCleanup(self.tmp.cleanup)
        self.keys_path = os.path.join(self.tmp.name, "keys.jwks")
        self.old = Ed25519Key("k-old")
        self.new = Ed25519Key("k-new")
        write_jwks(self.keys_path, self.old)

    def start(self, keys_path=None):
        """rotsyncd on `keys_path` (self.keys_path); a backend stub on the old key."""
        keys_path = keys_path or self.keys_path
        self.server = Rotsyncd(*self.BASE_FLAGS, "--auth-keys", keys_path,
                               "--auth-reload-interval", self.INTERVAL).start()
        self.addCleanup(self.stop)
        self.plain = self.server.channel()
        self.backend_old = self.token(self.old, sub="game-backend", role="backend")
        self.stub = pb_grpc.RotsyncServiceStub(
            grpc.intercept_channel(self.plain, BearerToken(self.backend_old)))
        self.rid = self.room()

    def stop(self):
        code = self.server.terminate()
        log = self.server.stderr()
        self.server.kill()
        self.assertEqual(code, 0, log)
        leaked = [s for t in self.sent for s in secret_parts(t) if s in log]
        self.assertEqual(leaked, [], "rotsyncd's stderr shows token material")

    def reloads(self, result):
        return metric(self.server.metrics(), RELOADS, result=result)

    def wait_reloads(self, result, n, timeout=5.0):
        wait_for(lambda: self.reloads(result) >= n, timeout, f"{n} key reloads ({result})")
        return self.server.stderr()

    def ok(self, token):
        return self.stub_as(token).GetRoom(pb.GetRoomRequest(room_id=self.rid))

    def assertUnknownKid(self, token, kid):
        stub = self.stub_as(token)
        self.assertRpcError(UNAUTH, stub.GetRoom, pb.GetRoomRequest(room_id=self.rid),
                            contains=["no token key has kid", f"'{kid}'"])


class SighupReloadTest(KeyReloadCase):
    INTERVAL = "0s"  # only on SIGHUP: a reload seen here is the signal's

    def test_sighup_replaces_the_keys(self):
        self.start()
        player_old = self.token(self.old, sub="alice", rooms=[self.rid])
        self.ok(player_old)  # verified, hence cached
        self.ok(self.backend_old)
        write_jwks(self.keys_path, self.new)
        # Not polled: the old key holds until the signal.
        self.ok(player_old)
        self.assertEqual(self.reloads("ok"), 0)
        self.server.proc.send_signal(signal.SIGHUP)
        log = self.wait_reloads("ok", 1)
        self.assertIn("(SIGHUP)", log)
        self.assertIn("kid k-new", log)
        n = metric(self.server.metrics(), FAILURES, reason="unknown_kid")
        self.assertUnknownKid(player_old, "k-old")     # cached before: refused now
        self.assertUnknownKid(self.backend_old, "k-old")
        self.assertUnknownKid(self.token(self.old, sub="bob", rooms=[self.rid]), "k-old")
        self.assertEqual(metric(self.server.metrics(), FAILURES, reason="unknown_kid"), n + 3)
        self.ok(self.token(self.new, sub="alice", rooms=[self.rid]))
        self.assertEqual(self.reloads("error"), 0)


    def test_same_kid_new_key(self):
        """The kid stays, its key changes: tokens of the old key (cached
        ones too) no longer verify."""
        self.start()
        player_old = self.token(self.old, sub="alice", rooms=[self.rid])
        self.ok(player_old)
        successor = Ed25519Key("k-old")
        write_jwks(self.keys_path, successor)
        self.server.proc.send_signal(signal.SIGHUP)
        self.wait_reloads("ok", 1)
        self.assertRpcError(UNAUTH, self.stub_as(player_old).GetRoom,
                            pb.GetRoomRequest(room_id=self.rid),
                            contains=["signature does not verify", "'k-old'"])
        self.ok(self.token(successor, sub="alice", rooms=[self.rid]))


class PolledReloadTest(KeyReloadCase):
    INTERVAL = "200ms"

    def test_change_detected_without_signal(self):
        self.start()
        player_old = self.token(self.old, sub="alice", rooms=[self.rid])
        self.ok(player_old)
        player_new = self.token(self.new, sub="alice", rooms=[self.rid])
        self.assertUnknownKid(player_new, "k-new")
        # Both keys (the rotation's first step), then the new one alone.
        write_jwks(self.keys_path, self.old, self.new)
        log = self.wait_reloads("ok", 1)
        self.assertIn("the file changed", log)
        self.ok(player_old)
        self.ok(player_new)
        write_jwks(self.keys_path, self.new)
        self.wait_reloads("ok", 2)
        self.assertUnknownKid(player_old, "k-old")
        self.ok(player_new)
        # Rewritten in place (same inode), not renamed over.
        third = Ed25519Key("k-third")
        with open(self.keys_path, "w") as f:
            json.dump({"keys": [third.public_jwk()]}, f)
        self.wait_reloads("ok", 3)
        self.assertUnknownKid(player_new, "k-new")
        self.ok(self.token(third, sub="alice", rooms=[self.rid]))
        self.assertEqual(self.reloads("error"), 0)

    def test_kubernetes_symlink_swap(self):
        """The file is a symlink to ..data/keys.jwks; ..data a symlink to a
        directory that the kubelet swaps atomically."""
        base = os.path.join(self.tmp.name, "secret")
        os.makedirs(os.path.join(base, "v1"))
        os.makedirs(os.path.join(base, "v2"))
        write_jwks(os.path.join(base, "v1", "keys.jwks"), self.old)
        os.symlink("v1", os.path.join(base, "..data"))
        os.symlink(os.path.join("..data", "keys.jwks"), os.path.join(base, "keys.jwks"))
        self.start(os.path.join(base, "keys.jwks"))
        player_old = self.token(self.old, sub="alice", rooms=[self.rid])
        self.ok(player_old)
        write_jwks(os.path.join(base, "v2", "keys.jwks"), self.new)
        os.symlink("v2", os.path.join(base, "..data_tmp"))
        os.replace(os.path.join(base, "..data_tmp"), os.path.join(base, "..data"))
        self.wait_reloads("ok", 1)
        self.assertUnknownKid(player_old, "k-old")
        self.ok(self.token(self.new, sub="alice", rooms=[self.rid]))

    def test_bad_file_keeps_the_keys_in_use(self):
        self.start()
        player_old = self.token(self.old, sub="alice", rooms=[self.rid])
        self.ok(player_old)
        hs = HmacKey("hs-weak")
        bad_files = [
            ("not JSON", "{not json", 0o600, ["token keys not reloaded", self.keys_path]),
            ("a private key", json.dumps({"keys": [dict(self.new.public_jwk(), d=b64url(
                b"\x01" * 32))]}), 0o600, ["token keys not reloaded"]),
            ("writable by others", json.dumps({"keys": [self.new.public_jwk()]}), 0o646,
             ["token keys not reloaded", "0646"]),
            ("an HS256 secret readable by others", json.dumps({"keys": [hs.public_jwk()]}),
             0o644, ["token keys not reloaded", "0644"]),
            ("no keys", json.dumps({"keys": []}), 0o600, ["token keys not reloaded"]),
        ]
        for i, (name, text, mode, words) in enumerate(bad_files, start=1):
            with self.subTest(name):
                tmp = self.keys_path + ".new"
                with open(tmp, "w") as f:
                    f.write(text)
                os.chmod(tmp, mode)
                os.replace(tmp, self.keys_path)
                log = self.wait_reloads("error", i)
                lines = [l for l in log.splitlines() if "token keys not reloaded" in l]
                self.assertEqual(len(lines), i, lines)
                for w in words:
                    self.assertIn(w, lines[-1])
                # The old key still works, cached or not; the new one does not.
                self.ok(player_old)
                self.ok(self.token(self.old, sub="carol", rooms=[self.rid]))
                self.assertUnknownKid(self.token(self.new, sub="alice", rooms=[self.rid]),
                                      "k-new")
        self.assertEqual(self.reloads("ok"), 0)
        self.assertEqual(self.reloads("error"), len(bad_files))
        # A good file again is taken.
        write_jwks(self.keys_path, self.new)
        self.wait_reloads("ok", 1)
        self.ok(self.token(self.new, sub="alice", rooms=[self.rid]))


class KeyFileAtStartTest(unittest.TestCase):
    """Key files rotsyncd must refuse to start with (exit non-zero, naming
    the file and what is wrong), and the ones it takes."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rotsync-keys-")
        self.addCleanup(self.tmp.cleanup)

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def assertRefusesToStart(self, path, words):
        code, out, err = start_outcome("--auth-keys", path)
        self.assertIsNotNone(code, f"rotsyncd started with {path}\n{err}")
        self.assertNotEqual(code, 0, err)
        self.assertNotIn('"ready"', out)
        self.assertIn("--auth-keys", err)
        self.assertIn(path, err)
        for w in words:
            self.assertIn(w, err)
        return err

    def test_hs256_file_readable_by_others(self):
        for mode in (0o644, 0o640, 0o604):
            with self.subTest(oct(mode)):
                path = self.path(f"hs-{mode:o}.jwks")
                key = HmacKey("hs-1")
                write_jwks(path, key, mode=mode)
                err = self.assertRefusesToStart(path, [f"{mode:04o}", "HS256", "readable"])
                self.assertNotIn(b64url(key.secret), err)  # nothing of the secret

    def test_other_bad_files(self):
        ed = Ed25519Key("ed-1")
        cases = [
            ("missing.jwks", None, None, ["does not exist"]),
            ("world-writable.jwks", {"keys": [ed.public_jwk()]}, 0o666, ["0666", "writable"]),
            ("private.jwks", {"keys": [dict(ed.public_jwk(), d=b64url(b"\x02" * 32))]}, 0o600,
             []),
            ("short-secret.jwks", {"keys": [HmacKey("hs-short", b"x" * 16).public_jwk()]}, 0o600,
             []),
        ]
        for name, content, mode, words in cases:
            with self.subTest(name):
                path = self.path(name)
                if content is not None:
                    with open(path, "w") as f:
                        json.dump(content, f)
                    os.chmod(path, mode)
                self.assertRefusesToStart(path, words)

    # Whoever may write the key file chooses the keys: a file writable by
    # its group is refused at start, as one writable by others.
    def test_group_writable_key_file_refused(self):
        path = self.path("group-writable.jwks")
        write_jwks(path, Ed25519Key("ed-1"), mode=0o664)
        self.assertRefusesToStart(path, ["0664", "writable"])

    def test_public_keys_may_be_world_readable(self):
        path = self.path("public.jwks")
        write_jwks(path, Ed25519Key("ed-1"), mode=0o644)
        server = Rotsyncd("--auth-keys", path).start()
        try:
            self.assertIn("token keys loaded", server.stderr())
        finally:
            self.assertEqual(server.terminate(), 0)
            server.kill()


# --- logs -----------------------------------------------------------------

class RefusalLogTest(AuthCase):
    """A fresh server, so that the refusal log's rate limit has its burst."""

    def setUp(self):
        self.rid = self.room()
        self.obj(self.rid, "b", owner="bob")
        self.rooms = [self.rid]

    def test_refusal_lines(self):
        alice = self.stub_as(self.token(sub="alice", rooms=[self.rid]))
        self.assertRefused(DENIED, "permission_denied", alice.SetTarget, pb.SetTargetRequest(
            room_id=self.rid, object_id="b", target=target(0.5)), ["object 'b'"])
        self.server.wait_stderr(re.compile(
            r"info +rotsyncd: refused SetTarget of player 'alice' from ipv4:127\.0\.0\.1:\d+: "
            r"PERMISSION_DENIED \(permission_denied\) player 'alice' may not set the target of "
            rf"object 'b' in room '{self.rid}'"))
        expired = self.token(sub="alice", rooms=[self.rid], iat=int(time.time()) - 200, ttl=100)
        with self.assertRaises(grpc.RpcError):
            self.stub_as(expired).GetRoom(pb.GetRoomRequest(room_id=self.rid))
        self.server.wait_stderr(re.compile(
            r"refused GetRoom of an unauthenticated caller from ipv4:127\.0\.0\.1:\d+: "
            r"UNAUTHENTICATED \(expired\) token expired at \d+"))

    def test_refusal_lines_are_rate_limited(self):
        """At most 10 lines a second (burst 20); a later line says how many
        were not written."""
        bad = self.remember(tamper_signature(self.token(sub="flood", rooms=[self.rid])))
        stub = self.stub_as(bad)

        def refuse():
            try:
                stub.GetRoom(pb.GetRoomRequest(room_id=self.rid))
            except grpc.RpcError:
                pass
        t0 = time.monotonic()
        for _ in range(60):
            refuse()
        first = [l for l in self.server.wait_stderr("refused GetRoom").splitlines()
                 if "refused GetRoom" in l]
        elapsed = time.monotonic() - t0
        self.assertLessEqual(len(first), 20 + 10 * elapsed + 1, f"{elapsed:.2f} s")

        def summary():
            m = re.search(r"\(and (\d+) more refusals not logged\)", self.server.stderr())
            if not m:
                refuse()  # the line after the suppressed ones
            return m
        m = wait_for(summary, 10, "the line counting suppressed refusals", interval=0.05)
        lines = [l for l in self.server.stderr().splitlines() if "refused GetRoom" in l]
        self.assertLess(len(lines), 60)
        self.assertGreaterEqual(int(m.group(1)), 1)


# --- safe by default ------------------------------------------------------

class SafeDefaultTest(unittest.TestCase):
    def start_anywhere(self, *flags):
        """rotsyncd on 0.0.0.0:0 (every interface): waits for its ready line
        and stops it at once; returns (ready line, stderr)."""
        err = tempfile.TemporaryFile()
        self.addCleanup(err.close)
        proc = subprocess.Popen([ROTSYNCD, "--listen", "0.0.0.0:0", "--metrics-listen",
                                 "127.0.0.1:0", *flags], stdout=subprocess.PIPE, stderr=err,
                                env={"PATH": "/usr/bin:/bin"})
        try:
            ready, _, _ = select.select([proc.stdout], [], [], 10)
            line = proc.stdout.readline().decode() if ready else ""
        finally:
            proc.send_signal(signal.SIGTERM)
            try:
                code = proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
                raise
            proc.stdout.close()
        err.seek(0)
        log = err.read().decode(errors="replace")
        self.assertEqual(code, 0, log)
        self.assertIn('"event":"ready"', line.replace(" ", ""), log)
        self.assertRegex(json.loads(line)["listen"], r"^0\.0\.0\.0:[1-9]\d*$")
        return line, log

    def test_no_authentication_beyond_loopback_refused(self):
        for listen in ("0.0.0.0:0", "[::]:0"):
            with self.subTest(listen):
                r = run_rotsyncd("--listen", listen)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertEqual(r.stdout.strip(), "")
                for word in ("--auth-keys", "--insecure", listen):
                    self.assertIn(word, r.stderr)

    def test_loopback_needs_nothing(self):
        for listen in ("127.0.0.2:0", "localhost:0"):
            with self.subTest(listen):
                # The fixture's ready check wants 127.0.0.1: read the line here.
                proc = subprocess.Popen([ROTSYNCD, "--metrics-listen", "127.0.0.1:0",
                                         "--listen", listen], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, env={"PATH": "/usr/bin:/bin"})
                try:
                    ready, _, _ = select.select([proc.stdout], [], [], 10)
                    self.assertTrue(ready, "no ready line")
                    self.assertIn("ready", proc.stdout.readline().decode())
                finally:
                    proc.send_signal(signal.SIGTERM)
                    self.assertEqual(proc.wait(timeout=10), 0)
                    proc.stdout.close()
                    proc.stderr.close()

    def test_insecure_starts_and_warns(self):
        _, log = self.start_anywhere("--insecure")
        self.assertRegex(log, r"warn.*--insecure: serving 0\.0\.0\.0:\d+ with no authentication")

    def test_auth_keys_starts(self):
        tmp = tempfile.TemporaryDirectory(prefix="rotsync-keys-")
        self.addCleanup(tmp.cleanup)
        path = os.path.join(tmp.name, "keys.jwks")
        write_jwks(path, Ed25519Key("ed-1"))
        _, log = self.start_anywhere("--auth-keys", path)
        self.assertIn("tokens required", log)
        self.assertNotIn("--insecure:", log)
        # Tokens over plaintext beyond loopback: warned.
        self.assertRegex(log, r"warn.*bearer tokens reach 0\.0\.0\.0:\d+ over plaintext")


# --- health and reflection ------------------------------------------------

class OpenServicesTest(AuthCase):
    def test_health_and_reflection_need_no_token(self):
        health = health_pb2_grpc.HealthStub(self.plain)
        for service in ("", "rotsync.v1.RotsyncService"):
            resp = health.Check(health_pb2.HealthCheckRequest(service=service), timeout=5)
            self.assertEqual(resp.status, health_pb2.HealthCheckResponse.SERVING, service)
        refl = reflection_pb2_grpc.ServerReflectionStub(self.plain)
        responses = list(refl.ServerReflectionInfo(iter([
            reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=5))
        names = [s.name for s in responses[0].list_services_response.service]
        self.assertIn("rotsync.v1.RotsyncService", names)
        # The same connection, without a token, gets nothing of the rooms.
        n = self.count("missing")
        self.assertRpcError(UNAUTH, self.anonymous.ListRooms, pb.ListRoomsRequest())
        self.assertEqual(self.count("missing"), n + 1)


if __name__ == "__main__":
    unittest.main()
