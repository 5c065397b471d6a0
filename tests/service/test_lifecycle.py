"""SIGTERM with open Subscribe and Sync streams: both end UNAVAILABLE, health
was SERVING before, rotsyncd exits 0 in time."""
import queue
import time
import unittest

import grpc

from rotsyncd import (SERVICE_NAME, FrameReader, Rotsyncd, health_pb2, health_pb2_grpc, pb)


class ShutdownTest(unittest.TestCase):
    def test_sigterm_ends_streams_unavailable(self):
        server = Rotsyncd("--shutdown-grace-ms", "3000").start()
        try:
            stub = server.stub()
            health = health_pb2_grpc.HealthStub(server._default_channel)
            for service in ("", SERVICE_NAME):
                self.assertEqual(health.Check(health_pb2.HealthCheckRequest(service=service),
                                              timeout=5).status,
                                 health_pb2.HealthCheckResponse.SERVING)
            stub.CreateRoom(pb.CreateRoomRequest(room_id="s"))
            stub.CreateObject(pb.CreateObjectRequest(room_id="s", object_id="a"))
            sub = FrameReader(stub.Subscribe(pb.SubscribeRequest(room_id="s")))
            requests = queue.Queue()

            def gen():
                while (item := requests.get()) is not None:
                    yield item
            sync = FrameReader(stub.Sync(gen()))
            requests.put(pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id="s")))
            for r in (sub, sync):
                self.assertEqual(r.next().kind, pb.FRAME_KIND_SNAPSHOT)
                r.next()
            start = time.monotonic()
            code = server.terminate(timeout=10)
            elapsed = time.monotonic() - start
            self.assertEqual(code, 0, server.stderr())
            self.assertLess(elapsed, 3.0 + 2.0, "exit within --shutdown-grace-ms (+ slack)")
            # The streams were ended at once, not cancelled at the grace's end.
            self.assertLess(elapsed, 2.0, "open streams held the shutdown to its grace")
            for name, r in (("subscribe", sub), ("sync", sync)):
                code, details = r.wait_end(5)
                self.assertEqual(code, grpc.StatusCode.UNAVAILABLE, f"{name}: {details}")
            requests.put(None)
        finally:
            server.kill()

    def test_sigterm_idle_exits_0(self):
        server = Rotsyncd().start()
        try:
            self.assertEqual(server.terminate(timeout=10), 0, server.stderr())
        finally:
            server.kill()


if __name__ == "__main__":
    unittest.main()
