"""Golden SEGMENTS frames from the server's C++ encoder
(tests/data/wire/segments_frames.json) through rotsync_client's
SegmentsDecoder. No server.

The file: {"about": str, "streams": [{"name": str, "frames": [{"hex":
serialized rotsync.v1.SubscribeResponse, "evaluations": [{"tick": int,
"state": {object id: [x, y, z, w]}}]}]}]}, each evaluation being the
server's exact orientation of every object the stream holds at that tick
after applying that frame (ticks from the frame's tick up to before the
next frame's). Each stream is decoded in order by one decoder; after every
frame, at each evaluation's tick, the objects the decoder holds must be
exactly the state's ids, and each orientation it evaluates within the
frame's segments.max_error_deg (+ 1e-9) degrees of the server's (1e-5 rad
for component_bits 32), the angle being 2 acos(|dot|).

Fails (does not skip) while the file is missing. Environment (CMake sets
it): ROTSYNC_PYTHON_STUBS (the generated stubs). The file's path may be
overridden with ROTSYNC_SEGMENTS_GOLDEN.
"""
import json
import math
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))
sys.path.insert(0, HERE)

from compact_encoder import angle_deg  # noqa: E402
from rotsync_client import SegmentsDecoder  # noqa: E402
from rotsync_client._stubs import pb  # noqa: E402

GOLDEN = os.environ.get("ROTSYNC_SEGMENTS_GOLDEN",
                        os.path.join(ROOT, "tests", "data", "wire", "segments_frames.json"))
FLOAT_BITS = 32
FLOAT_TOLERANCE_DEG = math.degrees(1e-5)


class SegmentsGoldenTest(unittest.TestCase):
    def test_golden_streams_evaluate_to_the_servers_orientations(self):
        if not os.path.exists(GOLDEN):
            self.fail(f"golden file missing: {GOLDEN} (the server's encoder writes it)")
        with open(GOLDEN) as f:
            golden = json.load(f)
        streams = golden.get("streams")
        self.assertTrue(streams, f"{GOLDEN}: no streams")
        evaluations = 0
        bits_seen, kinds_seen = set(), set()
        for s_index, stream in enumerate(streams):
            name = stream.get("name", f"stream {s_index}")
            self.assertTrue(stream.get("frames"), f"{name}: no frames")
            decoder = SegmentsDecoder()
            for f_index, entry in enumerate(stream["frames"]):
                where = f"{name}, frame {f_index}"
                with self.subTest(stream=name, frame=f_index):
                    response = pb.SubscribeResponse.FromString(bytes.fromhex(entry["hex"]))
                    self.assertTrue(response.frame.HasField("segments"),
                                    f"{where}: not a SEGMENTS frame")
                    frame = decoder.decode(response.frame)
                    bits_seen.add(frame.component_bits)
                    kinds_seen.add(frame.kind)
                    tolerance = (FLOAT_TOLERANCE_DEG if frame.component_bits == FLOAT_BITS
                                 else frame.max_error_deg + 1e-9)
                    for evaluation in entry["evaluations"]:
                        tick = evaluation["tick"]
                        expected = evaluation["state"]
                        got = decoder.orientations_at(tick)
                        self.assertEqual(sorted(got), sorted(expected),
                                         f"{where} (frame tick {frame.tick}, {frame.kind}), "
                                         f"tick {tick}: ids")
                        worst_id, worst = None, 0.0
                        for object_id, q in expected.items():
                            error = angle_deg(got[object_id], tuple(q))
                            if error > worst:
                                worst_id, worst = object_id, error
                        self.assertLessEqual(
                            worst, tolerance,
                            f"{where}, tick {tick}: {worst_id} evaluated "
                            f"{got.get(worst_id)}, server {expected.get(worst_id)}: "
                            f"{worst:.7f} deg > {tolerance:.7f} (component_bits "
                            f"{frame.component_bits})")
                        evaluations += 1
        self.assertGreater(evaluations, 0, "no evaluations in the golden file")
        print(f"\n{GOLDEN}: {len(streams)} streams, {evaluations} evaluations, "
              f"component_bits {sorted(bits_seen)}, kinds {sorted(kinds_seen)}",
              file=sys.stderr)


if __name__ == "__main__":
    unittest.main()
