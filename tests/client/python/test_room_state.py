"""rotsync_client.RoomState: frames applied as rotsync.v1.Frame says,
removals first, then objects; a snapshot replaces the state. No server.

Environment (CMake sets it): ROTSYNC_PYTHON_STUBS (the generated stubs,
which importing rotsync_client needs).
"""
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "client", "python"))

from rotsync_client import Frame, ObjectState, RoomState  # noqa: E402


def yaw(s):
    """A quaternion tuple standing for some orientation (exact values do not
    matter here: the state keeps what frames carry)."""
    return (0.0, s, 0.0, 1.0)


def frame(kind, tick, objects=None, removed=()):
    return Frame("arena", tick, 0, kind,
                 {oid: ObjectState(q) for oid, q in (objects or {}).items()}, list(removed))


class RoomStateTest(unittest.TestCase):
    def test_starts_empty(self):
        s = RoomState()
        self.assertEqual(len(s), 0)
        self.assertEqual(s.tick, 0)
        self.assertFalse(s.has_snapshot)
        self.assertIsNone(s.get("a"))

    def test_snapshot_then_deltas(self):
        s = RoomState()
        s.apply(frame("SNAPSHOT", 5, {"a": yaw(0.1), "b": yaw(0.2)}))
        self.assertTrue(s.has_snapshot)
        self.assertEqual(s.tick, 5)
        self.assertEqual(sorted(s.objects), ["a", "b"])
        s.apply(frame("DELTA", 6, {"a": yaw(0.3), "c": yaw(0.4)}, ["b"]))
        self.assertEqual(sorted(s.objects), ["a", "c"])
        self.assertEqual(s.get("a").orientation, yaw(0.3))
        s.apply(frame("DELTA", 9))  # a heartbeat
        self.assertEqual(s.tick, 9)
        self.assertEqual(sorted(s.objects), ["a", "c"])

    def test_an_id_in_both_lists_was_deleted_and_created_again(self):
        s = RoomState()
        s.apply(frame("SNAPSHOT", 1, {"a": yaw(0.5)}))
        s.apply(frame("DELTA", 2, {"a": yaw(-1.0)}, ["a"]))
        self.assertIn("a", s)
        self.assertEqual(s.get("a").orientation, yaw(-1.0))
        self.assertEqual(len(s), 1)

    def test_only_removed_is_gone_even_if_never_seen(self):
        s = RoomState()
        s.apply(frame("SNAPSHOT", 1, {"a": yaw(0.5)}))
        s.apply(frame("DELTA", 2, {}, ["b", "a"]))
        self.assertEqual(len(s), 0)

    def test_a_coalesced_frame_is_applied_removals_first(self):
        s = RoomState()
        s.apply(frame("SNAPSHOT", 1, {"a": yaw(0.1), "b": yaw(0.2), "c": yaw(0.3)}))
        s.apply(frame("COALESCED", 40, {"c": yaw(0.7), "a": yaw(0.9), "d": yaw(1.1)},
                      ["a", "b"]))
        self.assertEqual(s.tick, 40)
        self.assertEqual(sorted(s.objects), ["a", "c", "d"])
        self.assertEqual(s.get("a").orientation, yaw(0.9))

    def test_a_snapshot_replaces_everything(self):
        s = RoomState()
        s.apply(frame("DELTA", 3, {"stale": yaw(0.1)}))
        self.assertFalse(s.has_snapshot)
        self.assertEqual(len(s), 1)
        s.apply(frame("SNAPSHOT", 4, {"a": yaw(0.2)}))
        self.assertEqual(sorted(s.objects), ["a"])
        s.apply(frame("SNAPSHOT", 8, {"b": yaw(0.3)}))
        self.assertEqual(sorted(s.objects), ["b"])
        s.clear()
        self.assertEqual((len(s), s.tick, s.has_snapshot), (0, 0, False))

    def test_objects_is_read_only(self):
        s = RoomState()
        s.apply(frame("SNAPSHOT", 1, {"a": yaw(0.5)}))
        with self.assertRaises(TypeError):
            s.objects["b"] = ObjectState(yaw(0.1))


if __name__ == "__main__":
    unittest.main()
