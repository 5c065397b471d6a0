"""TLS and client certificates from the outside (docs/SECURITY.md,
"Deploying" and "Rotating"): certificates made by the openssl CLI at test
time (certs.py), real rotsyncd processes, grpcio clients over TLS, and
Python's ssl module to read the certificate a new connection is served.
"""
import os
import re
import socket
import ssl
import tempfile
import time
import unittest

import grpc
from cryptography import x509

from rotsyncd import (BearerToken, FrameReader, Rotsyncd, ServerTestCase, metric, pb, pb_grpc,
                      start_outcome, wait_for)
from certs import CertAuthority, serial_of
from tokens import Ed25519Key, mint, stop_without_leaks, tamper_signature, write_jwks

UNAUTH = grpc.StatusCode.UNAUTHENTICATED
DENIED = grpc.StatusCode.PERMISSION_DENIED
UNAVAILABLE = grpc.StatusCode.UNAVAILABLE
FAILURES = "rotsync_auth_failures_total"


class Pki:
    """One set of certificates per module: a CA, a server certificate for
    localhost and 127.0.0.1, clients "game-server" and "random-player" of
    that CA, and a "game-server" of an unrelated CA."""

    def __init__(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rotsync-tls-")
        d = self.tmp.name
        self.ca = CertAuthority(d, "ca")
        self.other_ca = CertAuthority(d, "other-ca")
        self.server = self.ca.server()
        self.game_server = self.ca.client("game-server")
        self.random_player = self.ca.client("random-player")
        self.impostor = self.other_ca.client("impostor", cn="game-server", dns="game-server")
        self.ed = Ed25519Key("ed-1")
        self.keys = os.path.join(d, "keys.jwks")
        write_jwks(self.keys, self.ed)

    def creds(self, client=None, ca=None):
        """TLS channel credentials trusting `ca` (our CA), with `client`'s
        certificate when given."""
        root = (ca or self.ca).pem()
        if client is None:
            return grpc.ssl_channel_credentials(root_certificates=root)
        key, cert = client.pem()
        return grpc.ssl_channel_credentials(root_certificates=root, private_key=key,
                                            certificate_chain=cert)


PKI = None


def setUpModule():
    global PKI
    PKI = Pki()


def tearDownModule():
    PKI.tmp.cleanup()


def peer_serial(server, client=None, timeout=5.0):
    """The serial of the certificate a new TLS connection to `server` is
    served (verified against the CA, for the name localhost)."""
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    ctx.load_verify_locations(PKI.ca.cert)
    ctx.check_hostname = True
    ctx.set_alpn_protocols(["h2"])
    if client is not None:
        ctx.load_cert_chain(client.cert, client.key)
    host, port = server.listen.rsplit(":", 1)
    with socket.create_connection((host, int(port)), timeout=timeout) as sock:
        with ctx.wrap_socket(sock, server_hostname="localhost") as tls:
            der = tls.getpeercert(binary_form=True)
    return x509.load_der_x509_certificate(der).serial_number


class TlsCase(ServerTestCase):
    """A TLS rotsyncd per class; self.stub is a backend's. Tokens sent go
    through remember(): none may show in the server's stderr."""

    TLS_FLAGS = ()

    @classmethod
    def setUpClass(cls):
        cls.sent = []
        cls.server = Rotsyncd(*cls.BASE_FLAGS, "--tls-cert", PKI.server.cert, "--tls-key",
                              PKI.server.key, "--auth-keys", PKI.keys, *cls.TLS_FLAGS).start()
        backend = cls.remember(mint(PKI.ed, sub="game-backend", role="backend"))
        cls.stub = pb_grpc.RotsyncServiceStub(cls.server.channel(PKI.creds(), token=backend))

    @classmethod
    def tearDownClass(cls):
        stop_without_leaks(cls.server, cls.sent, cls.__name__)

    @classmethod
    def remember(cls, token):
        cls.sent.append(token)
        return token

    def client(self, creds=None, token=None, wait=True):
        """A stub over a new connection with `creds` (plaintext without)."""
        ch = self.server.channel(creds, wait=wait)
        if token is not None:
            ch = grpc.intercept_channel(ch, BearerToken(self.remember(token)))
        return pb_grpc.RotsyncServiceStub(ch)

    def rooms(self):
        return sorted(r.room_id for r in self.stub.ListRooms(pb.ListRoomsRequest()).rooms)

    def count(self, reason):
        return metric(self.server.metrics(), FAILURES, reason=reason)

    def assertRefusedWith(self, code, reason, fn, request, contains=()):
        """Refused with `code` and `contains`, counted under `reason` (when
        given), and no room created or deleted."""
        before = self.rooms()
        n = self.count(reason) if reason else 0
        details = self.assertRpcError(code, fn, request, contains=contains, timeout=10)
        self.assertEqual(self.rooms(), before)
        if reason:
            self.assertEqual(self.count(reason), n + 1, details)
        return details

    def assertNoConnection(self, creds, server_says=None):
        """A client with `creds` (plaintext: None) cannot get a call through:
        UNAVAILABLE within a bounded time, and nothing changed. When given,
        `server_says` is what the server's TLS library logs for the refusal."""
        stub = self.client(creds, wait=False)
        before = self.rooms()
        t0 = time.monotonic()
        self.assertRpcError(UNAVAILABLE, stub.CreateRoom, pb.CreateRoomRequest(
            room_id=self.unique("never")), timeout=10)
        self.assertLess(time.monotonic() - t0, 9.0)
        self.assertEqual(self.rooms(), before)
        if server_says:
            self.server.wait_stderr(server_says)


class MutualTlsTest(TlsCase):
    """--tls-client-auth require: a client certificate in every handshake."""

    @classmethod
    def setUpClass(cls):
        cls.TLS_FLAGS = ("--tls-client-ca", PKI.ca.cert, "--tls-client-auth", "require",
                         "--auth-backend-principals", "game-server", "--tls-reload-interval",
                         "1s")
        cls.sent = []
        cls.server = Rotsyncd(*cls.BASE_FLAGS, "--tls-cert", PKI.server.cert, "--tls-key",
                              PKI.server.key, "--auth-keys", PKI.keys, *cls.TLS_FLAGS).start()
        cls.stub = pb_grpc.RotsyncServiceStub(cls.server.channel(PKI.creds(PKI.game_server)))

    def test_plaintext_refused(self):
        self.assertNoConnection(None, "wrong version number")

    def test_no_client_certificate_refused(self):
        self.assertNoConnection(PKI.creds(), "peer did not return a certificate")
        # A token does not make up for it: the handshake comes first.
        stub = self.client(PKI.creds(), token=mint(PKI.ed, sub="game-backend", role="backend"),
                           wait=False)
        self.assertRpcError(UNAVAILABLE, stub.ListRooms, pb.ListRoomsRequest(), timeout=10)

    def test_certificate_of_another_ca_refused(self):
        # It even says "game-server", the backend's name.
        self.assertNoConnection(PKI.creds(PKI.impostor), "certificate verify failed")

    def test_backend_certificate_needs_no_token(self):
        rid = self.unique("cert-room")
        gs = self.client(PKI.creds(PKI.game_server))
        gs.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        self.assertIn(rid, self.rooms())
        gs.CreateObject(pb.CreateObjectRequest(room_id=rid, object_id="a"))
        gs.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="a", target=pb.Target(
            quaternion=pb.Quaternion(x=0, y=0.6, z=0, w=0.8))))
        reader = FrameReader(gs.Subscribe(pb.SubscribeRequest(room_id=rid)))
        self.addCleanup(reader.call.cancel)
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)
        gs.DeleteRoom(pb.DeleteRoomRequest(room_id=rid))
        self.assertNotIn(rid, self.rooms())

    def test_backend_named_by_san_or_cn(self):
        """Either name counts: a SAN entry alone, or the CN alone."""
        san_only = PKI.ca.client("san-only", cn="build-host-7", dns="game-server")
        cn_only = PKI.ca.issue("cn-only", "game-server", usage="clientAuth")
        for cert in (san_only, cn_only):
            with self.subTest(cert.cert):
                rid = self.unique("named")
                self.client(PKI.creds(cert)).CreateRoom(pb.CreateRoomRequest(room_id=rid))
                self.assertIn(rid, self.rooms())
        # Neither name listed: the message shows the first one (the SAN).
        neither = PKI.ca.client("neither", cn="game-server-2", dns="game-server.evil")
        self.assertRefusedWith(DENIED, "certificate", self.client(PKI.creds(neither)).ListRooms,
                               pb.ListRoomsRequest(), ["'game-server.evil'", "not a backend's"])

    def test_certificate_not_a_backend(self):
        rid = self.unique("player-room")
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        self.stub.CreateObject(pb.CreateObjectRequest(room_id=rid, object_id="p", owner="carol"))
        rp = self.client(PKI.creds(PKI.random_player))
        words = ["'random-player'", "not a backend's", "--auth-backend-principals", "no token"]
        self.assertRefusedWith(DENIED, "certificate", rp.CreateRoom,
                               pb.CreateRoomRequest(room_id=self.unique("no")), words)
        self.assertRefusedWith(DENIED, "certificate", rp.GetRoom, pb.GetRoomRequest(room_id=rid),
                               words)
        self.server.wait_stderr(re.compile(
            r"refused GetRoom of certificate 'random-player' from ipv4:127\.0\.0\.1:\d+: "
            r"PERMISSION_DENIED \(certificate\)"))
        # With a valid player token the token decides.
        player = self.client(PKI.creds(PKI.random_player),
                             token=mint(PKI.ed, sub="carol", rooms=[rid]))
        self.assertEqual(player.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)
        player.SetTarget(pb.SetTargetRequest(room_id=rid, object_id="p", target=pb.Target(
            quaternion=pb.Quaternion(x=0, y=0.6, z=0, w=0.8))))
        self.assertRefusedWith(DENIED, "permission_denied", player.CreateRoom,
                               pb.CreateRoomRequest(room_id=self.unique("no")),
                               ["player 'carol'", "backends only"])

    def test_token_decides_over_a_backend_certificate(self):
        """Both present: the token decides, a player's or a bad one."""
        rid = self.unique("both-room")
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        player = self.client(PKI.creds(PKI.game_server),
                             token=mint(PKI.ed, sub="carol", rooms=[rid]))
        player.GetRoom(pb.GetRoomRequest(room_id=rid))
        self.assertRefusedWith(DENIED, "permission_denied", player.CreateRoom,
                               pb.CreateRoomRequest(room_id=self.unique("no")),
                               ["player 'carol'", "backends only"])
        self.assertRefusedWith(DENIED, "permission_denied", player.DeleteRoom,
                               pb.DeleteRoomRequest(room_id=rid), ["backends only"])
        forged = self.remember(tamper_signature(mint(PKI.ed, sub="game-backend",
                                                     role="backend")))
        bad = self.client(PKI.creds(PKI.game_server), token=forged)
        self.assertRefusedWith(UNAUTH, "bad_signature", bad.DeleteRoom,
                               pb.DeleteRoomRequest(room_id=rid), ["signature"])
        self.assertIn(rid, self.rooms())


class RequestClientCertTest(TlsCase):
    """--tls-client-auth request: a certificate is verified when given; a
    call without one needs a token."""

    @classmethod
    def setUpClass(cls):
        cls.TLS_FLAGS = ("--tls-client-ca", PKI.ca.cert, "--tls-client-auth", "request",
                         "--auth-backend-principals", "game-server")
        super().setUpClass()

    def test_no_certificate_needs_a_token(self):
        rid = self.unique("req-room")
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        anonymous = self.client(PKI.creds())
        self.assertRefusedWith(UNAUTH, "missing", anonymous.GetRoom, pb.GetRoomRequest(room_id=rid),
                               ["no credentials", "client certificate"])
        self.assertRefusedWith(UNAUTH, "missing", anonymous.CreateRoom,
                               pb.CreateRoomRequest(room_id=self.unique("no")), ["no credentials"])
        player = self.client(PKI.creds(), token=mint(PKI.ed, sub="carol", rooms=[rid]))
        self.assertEqual(player.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)

    def test_certificates_when_given(self):
        gs = self.client(PKI.creds(PKI.game_server))
        rid = self.unique("req-cert-room")
        gs.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        self.assertIn(rid, self.rooms())
        rp = self.client(PKI.creds(PKI.random_player))
        self.assertRefusedWith(DENIED, "certificate", rp.GetRoom, pb.GetRoomRequest(room_id=rid),
                               ["'random-player'", "not a backend's"])
        # Asked for, a certificate of another CA is checked and refused.
        self.assertNoConnection(PKI.creds(PKI.impostor), "certificate verify failed")


class ServerTlsTokensTest(TlsCase):
    """TLS with the server's certificate only, and --auth-keys: tokens over
    TLS, sent as grpc's own call credentials."""

    def test_tokens_over_tls(self):
        rid = self.unique("tls-room")
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid))
        token = self.remember(mint(PKI.ed, sub="carol", rooms=[rid]))
        creds = grpc.composite_channel_credentials(PKI.creds(),
                                                   grpc.access_token_call_credentials(token))
        player = pb_grpc.RotsyncServiceStub(self.server.channel(creds))
        self.assertEqual(player.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)
        self.assertRefusedWith(DENIED, "permission_denied", player.CreateRoom,
                               pb.CreateRoomRequest(room_id=self.unique("no")), ["backends only"])
        reader = FrameReader(player.Subscribe(pb.SubscribeRequest(room_id=rid)))
        self.addCleanup(reader.call.cancel)
        self.assertEqual(reader.next().kind, pb.FRAME_KIND_SNAPSHOT)

    def test_no_token_refused(self):
        self.assertRefusedWith(UNAUTH, "missing", self.client(PKI.creds()).ListRooms,
                               pb.ListRoomsRequest(), ["no credentials"])
        # A client certificate the server did not ask for makes no backend.
        self.assertRefusedWith(UNAUTH, "missing", self.client(PKI.creds(PKI.game_server)).ListRooms,
                               pb.ListRoomsRequest(), ["no credentials"])

    def test_plaintext_refused(self):
        self.assertNoConnection(None, "wrong version number")


class CertificateRotationTest(TlsCase):
    """The server's certificate and key replaced on disk while clients stay
    connected (--tls-reload-interval 1s)."""

    @classmethod
    def setUpClass(cls):
        # Files of its own, copies of the module's: this class replaces them.
        cls.tmp = tempfile.TemporaryDirectory(prefix="rotsync-rotate-")
        cls.cert = os.path.join(cls.tmp.name, "server.pem")
        cls.key = os.path.join(cls.tmp.name, "server.key")
        for src, dst in ((PKI.server.cert, cls.cert), (PKI.server.key, cls.key)):
            with open(src, "rb") as f, open(dst, "wb") as g:
                g.write(f.read())
        os.chmod(cls.key, 0o600)
        cls.sent = []
        cls.server = Rotsyncd(*cls.BASE_FLAGS, "--tls-cert", cls.cert, "--tls-key", cls.key,
                              "--tls-client-ca", PKI.ca.cert, "--tls-client-auth", "require",
                              "--auth-backend-principals", "game-server",
                              "--tls-reload-interval", "1s").start()
        cls.stub = pb_grpc.RotsyncServiceStub(cls.server.channel(PKI.creds(PKI.game_server)))

    @classmethod
    def tearDownClass(cls):
        try:
            super().tearDownClass()
        finally:
            cls.tmp.cleanup()

    def test_rotation(self):
        rid = self.room()
        self.obj(rid, "a")
        first = PKI.server.serial
        self.assertEqual(peer_serial(self.server, PKI.game_server), first)
        # A connection and a stream opened before the rotation.
        before = pb_grpc.RotsyncServiceStub(self.server.channel(PKI.creds(PKI.game_server)))
        before.GetRoom(pb.GetRoomRequest(room_id=rid))
        stream = FrameReader(before.Subscribe(pb.SubscribeRequest(room_id=rid)))
        self.addCleanup(stream.call.cancel)
        self.assertEqual(stream.next().kind, pb.FRAME_KIND_SNAPSHOT)

        rotated = PKI.ca.server("server-rotated", cn="localhost-rotated")
        self.assertNotEqual(rotated.serial, first)
        self.assertEqual(serial_of(rotated.cert), rotated.serial)
        for src, dst, mode in ((rotated.key, self.key, 0o600), (rotated.cert, self.cert, 0o644)):
            tmp = dst + ".new"
            with open(src, "rb") as f, open(tmp, "wb") as g:
                g.write(f.read())
            os.chmod(tmp, mode)
            os.replace(tmp, dst)

        def served():
            try:
                return peer_serial(self.server, PKI.game_server) == rotated.serial
            except (OSError, ssl.SSLError):
                return False  # e.g. read between the key's and the cert's rename
        wait_for(served, 10, "new connections to be served the rotated certificate",
                 interval=0.1)
        # New connections, from grpc too, get it and work.
        after = pb_grpc.RotsyncServiceStub(self.server.channel(PKI.creds(PKI.game_server)))
        self.assertEqual(after.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)
        # The connection opened before goes on: its calls and its stream.
        self.assertEqual(before.GetRoom(pb.GetRoomRequest(room_id=rid)).room.room_id, rid)
        last = stream.next().tick
        self.assertGreater(stream.next().tick, last)
        self.assertFalse(stream.done.is_set(), (stream.code, stream.details))
        self.assertNotIn("rotsyncd: cannot", self.server.stderr())


class CertificateFileFaultsTest(unittest.TestCase):
    """Certificate files that go bad on disk under a running server
    (--tls-reload-interval 1s): a server of its own per test."""

    WINDOW = 3.0  # s: three reload intervals

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rotsync-certfault-")
        self.addCleanup(self.tmp.cleanup)
        self.cert = os.path.join(self.tmp.name, "server.pem")
        self.key = os.path.join(self.tmp.name, "server.key")
        for src, dst in ((PKI.server.cert, self.cert), (PKI.server.key, self.key)):
            with open(src, "rb") as f, open(dst, "wb") as g:
                g.write(f.read())
        os.chmod(self.key, 0o600)
        self.server = Rotsyncd("--tls-cert", self.cert, "--tls-key", self.key,
                               "--tls-client-ca", PKI.ca.cert, "--tls-client-auth", "require",
                               "--auth-backend-principals", "game-server",
                               "--tls-reload-interval", "1s").start()
        self.addCleanup(self.server.kill)
        self.before = pb_grpc.RotsyncServiceStub(self.server.channel(PKI.creds(PKI.game_server)))
        self.before.CreateRoom(pb.CreateRoomRequest(room_id="kept"))
        self.assertEqual(peer_serial(self.server, PKI.game_server), PKI.server.serial)

    def assertKeepsServing(self):
        """For WINDOW seconds, every new connection is served the
        certificate in use and the server stays up; then calls, on the old
        connection and a new one, still work."""
        deadline = time.monotonic() + self.WINDOW
        while time.monotonic() < deadline:
            self.assertIsNone(self.server.proc.poll(),
                              f"rotsyncd died\n{self.server.stderr()[-2000:]}")
            try:
                serial = peer_serial(self.server, PKI.game_server)
            except (OSError, ssl.SSLError) as e:
                self.fail(f"a new connection failed: {e!r}\n{self.server.stderr()[-2000:]}")
            self.assertEqual(serial, PKI.server.serial)
            time.sleep(0.2)  # pacing the probes, not waiting for an event
        self.assertEqual(self.before.GetRoom(pb.GetRoomRequest(room_id="kept")).room.room_id,
                         "kept")
        fresh = pb_grpc.RotsyncServiceStub(self.server.channel(PKI.creds(PKI.game_server)))
        self.assertEqual(fresh.GetRoom(pb.GetRoomRequest(room_id="kept")).room.room_id, "kept")

    # An empty certificate file (what `cp` or `>` leaves for a moment during
    # a rotation) never reaches gRPC, whose 1.51 provider would abort the
    # process on it: rotsyncd checks what it reads (TlsFiles) and keeps the
    # certificate in use.
    def test_empty_certificate_file_keeps_the_server_up(self):
        open(self.cert, "w").close()  # what `cp new.pem server.pem` leaves for a moment
        self.assertKeepsServing()

    # A certificate file that does not parse (half a PEM) keeps the one in
    # use, as a bad key file keeps the keys in use: new connections go on.
    def test_unparsable_certificate_keeps_the_one_in_use(self):
        with open(PKI.server.cert) as f:
            pem = f.read()
        tmp = self.cert + ".new"
        with open(tmp, "w") as f:
            f.write(pem[:len(pem) // 2])
        os.replace(tmp, self.cert)
        self.assertKeepsServing()


class TlsSettingsTest(unittest.TestCase):
    """TLS files rotsyncd must refuse to start with, naming the flag."""

    def assertRefused(self, flags, words):
        code, out, err = start_outcome(*flags)
        self.assertIsNotNone(code, f"rotsyncd started with {flags}\n{err}")
        self.assertNotEqual(code, 0, err)
        self.assertNotIn('"ready"', out)
        for w in words:
            self.assertIn(w, err)

    def test_key_not_matching_the_certificate(self):
        self.assertRefused(("--tls-cert", PKI.server.cert, "--tls-key", PKI.game_server.key),
                           ["--tls-key", PKI.game_server.key, "does not match"])

    def test_unreadable_files(self):
        missing = os.path.join(PKI.tmp.name, "missing.pem")
        self.assertRefused(("--tls-cert", missing, "--tls-key", PKI.server.key),
                           ["--tls-cert", missing])
        self.assertRefused(("--tls-cert", PKI.server.cert, "--tls-key", PKI.server.cert),
                           ["--tls-key", "private key"])
        self.assertRefused(("--tls-cert", PKI.server.key, "--tls-key", PKI.server.key),
                           ["--tls-cert", "certificate"])

    def test_require_without_client_ca(self):
        self.assertRefused(("--tls-cert", PKI.server.cert, "--tls-key", PKI.server.key,
                            "--tls-client-auth", "require"), ["--tls-client-ca"])


if __name__ == "__main__":
    unittest.main()
