"""Soak (label "soak", not in the default run): many subscribe/cancel and
Sync cycles on one server; streams all close and memory stays bounded."""
import unittest

import grpc

from rotsyncd import FrameReader, Rotsyncd, metric, pb, wait_for

CYCLES = 300


class SoakTest(unittest.TestCase):
    def test_stream_churn(self):
        server = Rotsyncd().start()
        try:
            stub = server.stub()
            stub.CreateRoom(pb.CreateRoomRequest(room_id="soak", tick_hz=240))
            for i in range(200):
                stub.CreateObject(pb.CreateObjectRequest(room_id="soak", object_id=f"o{i}",
                                                         max_speed_rad_per_s=0.1))
            rss = []
            for cycle in range(CYCLES):
                readers = [FrameReader(stub.Subscribe(pb.SubscribeRequest(room_id="soak")))
                           for _ in range(5)]
                for r in readers:
                    self.assertEqual(r.next().kind, pb.FRAME_KIND_SNAPSHOT)
                for r in readers:
                    r.call.cancel()
                    self.assertEqual(r.wait_end()[0], grpc.StatusCode.CANCELLED)
                if cycle % 50 == 0:
                    rss.append(server.rss_kb())
            wait_for(lambda: metric(server.metrics(), "rotsync_open_streams",
                                    kind="subscribe") == 0, 10, "all streams closed")
            # After warm-up, no growth per cycle beyond allocator noise.
            self.assertLess(rss[-1] - rss[1], 20 * 1024, rss)
            self.assertEqual(server.terminate(), 0)
        finally:
            server.kill()


if __name__ == "__main__":
    unittest.main()
