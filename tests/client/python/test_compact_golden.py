"""Golden COMPACT frames from the server's C++ encoder
(tests/data/wire/compact_frames.json) through rotsync_client's decoder and
RoomState. No server.

The file: {"streams": [{"name": str, "frames": [{"hex": serialized
rotsync.v1.SubscribeResponse, "state": {object id: [x, y, z, w]}}]}]},
"state" being the server's exact orientation of every object the stream
holds after that frame. Each stream is decoded in order by one decoder;
after every frame the ids must be exactly the state's, and each
orientation within the frame's compact.max_error_deg (+ 1e-9) of the
server's, the angle being 2 acos(|dot|) in degrees.

Environment (CMake sets it): ROTSYNC_PYTHON_STUBS (the generated stubs).
The file's path may be overridden with ROTSYNC_COMPACT_GOLDEN.
"""
import json
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, HERE)

from compact_encoder import angle_deg  # noqa: E402
from rotsync_client import CompactDecoder, RoomState  # noqa: E402
from rotsync_client._stubs import pb  # noqa: E402

GOLDEN = os.environ.get("ROTSYNC_COMPACT_GOLDEN",
                        os.path.join(ROOT, "tests", "data", "wire", "compact_frames.json"))


class CompactGoldenTest(unittest.TestCase):
    def test_golden_streams_decode_to_the_servers_state(self):
        if not os.path.exists(GOLDEN):
            self.fail(f"golden file missing: {GOLDEN} (the server's encoder writes it)")
        with open(GOLDEN) as f:
            golden = json.load(f)
        streams = golden.get("streams")
        self.assertTrue(streams, f"{GOLDEN}: no streams")
        frames_checked = 0
        for s_index, stream in enumerate(streams):
            name = stream.get("name", f"stream {s_index}")
            self.assertTrue(stream.get("frames"), f"{name}: no frames")
            decoder, state = CompactDecoder(), RoomState()
            for f_index, entry in enumerate(stream["frames"]):
                where = f"{name}, frame {f_index}"
                with self.subTest(stream=name, frame=f_index):
                    response = pb.SubscribeResponse.FromString(bytes.fromhex(entry["hex"]))
                    self.assertTrue(response.frame.HasField("compact"),
                                    f"{where}: not a COMPACT frame")
                    frame = decoder.decode(response.frame)
                    state.apply(frame)
                    expected = entry["state"]
                    self.assertEqual(sorted(state.objects), sorted(expected),
                                     f"{where} (tick {frame.tick}, {frame.kind}): ids")
                    tolerance = frame.max_error_deg + 1e-9
                    for object_id, q in expected.items():
                        got = state.get(object_id).orientation
                        error = angle_deg(got, tuple(q))
                        self.assertLessEqual(
                            error, tolerance,
                            f"{where} (tick {frame.tick}): {object_id} decoded {got}, server "
                            f"{q}: {error:.6f} deg > max_error_deg {frame.max_error_deg}")
                    frames_checked += 1
        self.assertGreater(frames_checked, 0)


if __name__ == "__main__":
    unittest.main()
