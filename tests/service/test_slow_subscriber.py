"""A subscriber that stops reading never slows the others, costs bounded
memory, and gets a COALESCED frame when it resumes."""
import os
import threading
import time
import unittest

from rotsyncd import Rotsyncd, axis_angle_quat, metric, pb, q, wait_for

OBJECTS = 1000
HZ = 120.0
FRAMES = int(os.environ.get("ROTSYNC_SLOW_FRAMES", "480"))  # 4 s at 120 Hz
ID_PAD = "x" * 100  # ~150-byte objects in frames: ~150 KB per frame


def varint(b, i):
    shift = value = 0
    while True:
        c = b[i]
        i += 1
        value |= (c & 0x7F) << shift
        shift += 7
        if c < 0x80:
            return value, i


def tick_and_kind(raw):
    """Frame.tick and Frame.kind from a serialised SubscribeResponse, reading
    only the fields before the objects (the reader must stay cheap)."""
    tag, i = varint(raw, 0)
    assert tag == (1 << 3) | 2, tag
    _, i = varint(raw, i)
    tick = kind = 0
    while i < len(raw):
        tag, i = varint(raw, i)
        field, wire = tag >> 3, tag & 7
        if field >= 5:
            break
        if wire == 0:
            value, i = varint(raw, i)
            if field == 2:
                tick = value
            elif field == 4:
                kind = value
        elif wire == 2:
            n, i = varint(raw, i)
            i += n
        else:
            raise AssertionError(f"unexpected wire type {wire}")
    return tick, kind, len(raw)


class SlowSubscriberTest(unittest.TestCase):
    def test_slow_subscriber(self):
        server = Rotsyncd().start()  # default --max-queued-frames
        try:
            self.run_scenario(server)
        finally:
            server.kill()

    def run_scenario(self, server):
        stub = server.stub()
        stub.CreateRoom(pb.CreateRoomRequest(room_id="big", tick_hz=HZ))
        ids = [f"obj-{i:04d}-{ID_PAD}" for i in range(OBJECTS)]
        for oid in ids:
            stub.CreateObject(pb.CreateObjectRequest(room_id="big", object_id=oid,
                                                     max_speed_rad_per_s=0.25))
        # About 3 rad away at 0.25 rad/s: all turn for ~12 s, past the test.
        target = pb.Target(quaternion=q(*axis_angle_quat((0.3, 1, 0.2), 3.0)))
        stub.BatchSetTargets(pb.BatchSetTargetsRequest(room_id="big", targets=[
            pb.ObjectTarget(object_id=oid, target=target) for oid in ids]))
        request = pb.SubscribeRequest(room_id="big")

        # The slow one: its own connection, no BDP probing (so its flow
        # control window stays small), started and never read.
        slow_channel = server.channel(**{"grpc.http2.bdp_probe": 0,
                                         "grpc.max_receive_message_length": -1})
        slow = pb_stub(slow_channel).Subscribe(request)

        # The reader: its own connection, cheap raw-bytes parsing.
        reader_channel = server.channel(**{"grpc.max_receive_message_length": -1})
        raw_subscribe = reader_channel.unary_stream(
            "/rotsync.v1.RotsyncService/Subscribe",
            request_serializer=pb.SubscribeRequest.SerializeToString,
            response_deserializer=None)
        frames = []
        done = threading.Event()
        warm = threading.Event()

        def read():
            try:
                for raw in raw_subscribe(request):
                    frames.append(tick_and_kind(raw))
                    if len(frames) == 20:
                        warm.set()
                    if len(frames) >= FRAMES + 20:
                        break
            finally:
                done.set()
        t = threading.Thread(target=read, daemon=True)
        t.start()
        self.assertTrue(warm.wait(15), "reader got no frames")
        rss_before = server.rss_kb()
        missed_before = stub.GetRoom(pb.GetRoomRequest(room_id="big")).room.missed_ticks
        self.assertTrue(done.wait(FRAMES / HZ * 4 + 20), f"reader got {len(frames)} frames")
        rss_after = server.rss_kb()
        missed = stub.GetRoom(pb.GetRoomRequest(room_id="big")).room.missed_ticks - missed_before

        self.assertEqual(frames[0][1], pb.FRAME_KIND_SNAPSHOT)
        measured = frames[20:]
        gaps = 0
        for (t0, _, _), (t1, kind, _) in zip(measured, measured[1:]):
            self.assertEqual(kind, pb.FRAME_KIND_DELTA, f"reader frame at tick {t1}")
            gaps += t1 - t0 - 1
        self.assertLessEqual(gaps, missed, "the reader's frames are contiguous")
        # Memory: the slow stream holds at most --max-queued-frames + 1
        # frames (shared bytes). Were frames queued without bound it would
        # hold every one of the FRAMES frames: frame_bytes * FRAMES. The
        # bound, a third of that, still leaves room for allocator noise and
        # the gRPC buffers (window, socket) of both connections.
        frame_bytes = sum(n for _, _, n in measured) / len(measured)
        unbounded_kb = frame_bytes * FRAMES / 1024
        bound_kb = unbounded_kb / 3
        self.assertGreater(bound_kb, 16 * 1024, "frames too small for a meaningful bound")
        self.assertLess(rss_after - rss_before, bound_kb,
                        f"RSS grew {rss_after - rss_before} kB (before {rss_before} kB); "
                        f"unbounded queueing would be ~{unbounded_kb:.0f} kB")

        # The slow one resumes: snapshot, the few frames buffered, then a
        # COALESCED frame that jumps ahead.
        deadline = time.monotonic() + 15
        prev = None
        coalesced = None
        for response in slow:
            f = response.frame
            if prev is None:
                self.assertEqual(f.kind, pb.FRAME_KIND_SNAPSHOT)
            elif f.kind == pb.FRAME_KIND_COALESCED:
                coalesced = (prev.tick, f.tick, len(f.objects))
                break
            prev = f
            self.assertLess(time.monotonic(), deadline, "no COALESCED frame")
        slow.cancel()
        self.assertIsNotNone(coalesced)
        self.assertGreater(coalesced[1] - coalesced[0], 1, coalesced)
        self.assertEqual(coalesced[2], OBJECTS, "every object changed since")
        wait_for(lambda: metric(server.metrics(), "rotsync_coalesced_frames_total") > 0, 5,
                 "rotsync_coalesced_frames_total > 0")


def pb_stub(channel):
    from rotsyncd import pb_grpc
    return pb_grpc.RotsyncServiceStub(channel)


if __name__ == "__main__":
    unittest.main()
