"""The Python client over TLS and mTLS against real rotsyncd processes.

Certificates come from the openssl command line at test time: a CA (P-256,
two days) issuing the server's certificate (localhost, 127.0.0.1) and the
clients' (CN and SAN their name). Covered: TLS checked against a root CA
(another CA's client is refused), a token over TLS, the PEM files helper,
a channel of your own, and mTLS with a backend client certificate
(--tls-client-auth require --auth-backend-principals): its name makes it a
backend; a certificate not listed is PERMISSION_DENIED; none at all fails
the handshake.

Environment (CMake sets it): ROTSYNCD, ROTSYNC_TEST_STUBS and
ROTSYNC_PYTHON_STUBS.
"""
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "service"))
sys.path.insert(0, HERE)

import grpc  # noqa: E402
from rotsyncd import Rotsyncd  # noqa: E402
import rotsync_client as rc  # noqa: E402
from rotsync_client import Target  # noqa: E402
from trust import Ed25519Key, Pki, read, write_jwks  # noqa: E402

# A refused handshake is retried by gRPC until the deadline: keep it short.
REFUSED_TIMEOUT = 3.0


class _Tls(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="rotsync-py-tls-")
        cls.pki = Pki(cls.tmp.name)
        cls.server_cert, cls.server_key = cls.pki.server()
        cls.ca = read(cls.pki.ca_cert)
        cls.servers = []

    @classmethod
    def tearDownClass(cls):
        for s in cls.servers:
            s.kill()
        cls.tmp.cleanup()

    @classmethod
    def start(cls, *flags):
        s = Rotsyncd("--tls-cert", cls.server_cert, "--tls-key", cls.server_key, *flags).start()
        cls.servers.append(s)
        return s

    def client(self, address, **kw):
        c = rc.Client(address, **kw)
        self.addCleanup(c.close)
        return c

    def localhost(self, server):
        return "localhost:" + server.listen.rsplit(":", 1)[1]

    def unique(self, prefix):
        type(self).counter = getattr(type(self), "counter", 0) + 1
        return f"{prefix}-{self.counter}"


class TlsTest(_Tls):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.key = Ed25519Key("tls-1")
        jwks = write_jwks(os.path.join(cls.tmp.name, "keys.jwks"), cls.key)
        cls.rotsyncd = cls.start("--auth-keys", jwks)
        cls.backend_token = cls.key.mint(sub="match-server", role="backend")

    def test_a_token_over_tls_checked_against_the_root_ca(self):
        for address in (self.localhost(self.rotsyncd), self.rotsyncd.listen):
            c = self.client(address, root_certificates=self.ca, token=self.backend_token)
            self.assertTrue(c.tls)
            room = self.unique("tls")
            self.assertEqual(c.create_room(room).room_id, room)
            with c.sync(room) as stream:
                self.assertEqual(stream.next_frame(timeout=10).kind, "SNAPSHOT")
        # PEM as str works too.
        c = self.client(self.rotsyncd.listen, root_certificates=self.ca.decode(),
                        token=self.backend_token)
        self.assertEqual(c.health(), "SERVING")

    def test_tls_files_reads_the_pem_files(self):
        c = self.client(self.localhost(self.rotsyncd),
                        **rc.tls_files(root_certificates=self.pki.ca_cert),
                        token=self.backend_token)
        room = self.unique("files")
        self.assertEqual(c.create_room(room).room_id, room)

    def test_a_server_certificate_from_another_ca_is_refused(self):
        other = Pki(tempfile.mkdtemp(dir=self.tmp.name), "other-ca")
        c = self.client(self.rotsyncd.listen, root_certificates=read(other.ca_cert),
                        token=self.backend_token, timeout=REFUSED_TIMEOUT)
        with self.assertRaises(rc.RotsyncError) as e:
            c.get_room("any")
        self.assertIn(e.exception.code, (grpc.StatusCode.UNAVAILABLE,
                                         grpc.StatusCode.DEADLINE_EXCEEDED))

    def test_plaintext_to_a_tls_server_fails(self):
        c = self.client(self.rotsyncd.listen, token=self.backend_token, timeout=REFUSED_TIMEOUT)
        with self.assertRaises(rc.RotsyncError) as e:
            c.get_room("any")
        self.assertIn(e.exception.code, (grpc.StatusCode.UNAVAILABLE,
                                         grpc.StatusCode.DEADLINE_EXCEEDED))

    def test_a_tls_channel_of_your_own_beyond_loopback_takes_a_token(self):
        credentials = grpc.ssl_channel_credentials(root_certificates=self.ca)
        channel = grpc.secure_channel(self.localhost(self.rotsyncd), credentials)
        self.addCleanup(channel.close)
        # The address only serves the plaintext check; tls=True says it is TLS.
        c = rc.Client.from_channel(channel, address="rotsync.example:443", tls=True,
                                   token=self.backend_token)
        self.assertEqual(c.health(), "SERVING")
        room = self.unique("own")
        self.assertEqual(c.create_room(room).room_id, room)


class MtlsTest(_Tls):
    BACKEND = "match-server-1"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.rotsyncd = cls.start("--tls-client-ca", cls.pki.ca_cert, "--tls-client-auth",
                                 "require", "--auth-backend-principals", cls.BACKEND)
        cls.backend_cert, cls.backend_key = cls.pki.client(cls.BACKEND)
        cls.other_cert, cls.other_key = cls.pki.client("player-7")

    def test_a_backend_certificate_is_a_backend(self):
        c = self.client(self.localhost(self.rotsyncd), root_certificates=self.ca,
                        private_key=read(self.backend_key),
                        certificate_chain=read(self.backend_cert))
        room = self.unique("mtls")
        self.assertEqual(c.create_room(room).room_id, room)
        c.create_object(room, "turret", max_speed=2.0)
        c.set_target(room, "turret", Target.euler("YXZ", 45, 0, 0, degrees=True))
        with c.subscribe(room) as frames:
            self.assertEqual(frames.next_frame(timeout=10).kind, "SNAPSHOT")
        c = self.client(self.rotsyncd.listen, **rc.tls_files(self.pki.ca_cert, self.backend_key,
                                                             self.backend_cert))
        self.assertIn(room, [r.room_id for r in c.list_rooms()])

    def test_a_certificate_not_listed_is_permission_denied(self):
        c = self.client(self.rotsyncd.listen, root_certificates=self.ca,
                        private_key=read(self.other_key), certificate_chain=read(self.other_cert))
        with self.assertRaises(rc.PermissionDeniedError) as e:
            c.create_room(self.unique("mtls"))
        self.assertIn("player-7", e.exception.details)

    def test_no_client_certificate_fails_the_handshake(self):
        c = self.client(self.rotsyncd.listen, root_certificates=self.ca,
                        timeout=REFUSED_TIMEOUT)
        with self.assertRaises(rc.RotsyncError) as e:
            c.create_room(self.unique("mtls"))
        self.assertIn(e.exception.code, (grpc.StatusCode.UNAVAILABLE,
                                         grpc.StatusCode.DEADLINE_EXCEEDED))


if __name__ == "__main__":
    unittest.main()
