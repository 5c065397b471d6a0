#!/usr/bin/python3
"""Tests of the rotsync subcommands that talk to a server (build/bin/rotsync
create-room, set-target, watch, ...), run as subprocesses against a real
rotsyncd.

Usage: cli_rpc_test.py PATH_TO_ROTSYNC PATH_TO_ROTSYNCD [unittest options]

The server is started the way tests/support does it: `rotsyncd --listen
127.0.0.1:0 --metrics-listen 127.0.0.1:0`, then its ready line (one JSON
object on stdout: {"event":"ready","listen":...}) is awaited with select(),
for at most 10 s.

Expected numbers come from closed forms (90 degrees about Y is
(0, sin 45, 0, cos 45)), never from the program's own output. Every error
run checks the exit status, that stdout is empty and that stderr is one line
naming the field (local errors, exit 2) or "rotsync CMD: CODE: message"
(server errors: 1, or 3 for UNAVAILABLE).
"""

import datetime
import json
import math
import re
import signal
import subprocess
import sys
import time
import unittest

from rotsyncd_child import Rotsyncd, read_line

if len(sys.argv) < 3:
    sys.exit("usage: cli_rpc_test.py PATH_TO_ROTSYNC PATH_TO_ROTSYNCD "
             "[unittest options]")
ROTSYNC = sys.argv.pop(1)
ROTSYNCD = sys.argv.pop(1)

S = math.sqrt(0.5)
Y90 = (0.0, S, 0.0, S)
IDENTITY = (0.0, 0.0, 0.0, 1.0)
# The server computes in single precision.
TOL = 1e-6

ROOM_KEYS = {"room_id", "tick_hz", "object_count", "moving_count",
             "last_tick", "missed_ticks", "create_time"}
OBJECT_KEYS = {"object_id", "orientation", "target", "at_target",
               "max_speed_rad_per_s", "owner", "position",
               "last_changed_tick"}
FRAME_KEYS = {"room_id", "tick", "server_time", "kind", "objects", "removed"}
RFC3339 = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$")
NON_FINITE = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


def quat_distance(a, b):
    """Distance between quaternions as orientations (q ~ -q)."""
    return min(max(abs(x - y) for x, y in zip(a, b)),
               max(abs(x + y) for x, y in zip(a, b)))


def quat_of(j):
    return (j["x"], j["y"], j["z"], j["w"])


def parse_time(text):
    return datetime.datetime.strptime(text, "%Y-%m-%dT%H:%M:%S.%fZ")


class CliRpcTest(unittest.TestCase):
    server = None

    @classmethod
    def setUpClass(cls):
        cls.server = Rotsyncd(ROTSYNCD)

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.terminate()
        log = cls.server.stderr_text()
        cls.server.stderr.close()
        assert rc == 0, f"rotsyncd exit status {rc}:\n{log}"

    def setUp(self):
        # One room per test, named after it.
        self.room = self.id().rsplit(".", 1)[-1].replace("_", "-")

    # --- running the CLI ----------------------------------------------------

    def run_cli(self, *args, server=True, timeout=30):
        cmd = [ROTSYNC, *args]
        if server:
            cmd += ["--server", self.server.address]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr

    def ok(self, *args):
        rc, out, err = self.run_cli(*args)
        self.assertEqual(rc, 0, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(err, "", args)
        self.assertNotRegex(out, NON_FINITE, args)
        return out

    def ok_json(self, *args):
        out = self.ok(*args, "--json")
        self.assertEqual(out.count("\n"), 1, out)
        return json.loads(out)

    def usage_error(self, *args, field):
        """Bad input caught by the CLI: exit 2, one line naming the field."""
        rc, out, err = self.run_cli(*args)
        self.assertEqual(rc, 2, f"{args}: rc {rc}, stderr {err!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith(f"rotsync {args[0]}: "), err)
        self.assertIn(field, err)
        return err

    def server_error(self, *args, code, field=None, rc=1, server=True):
        """The server refused: "rotsync CMD: CODE: message", exit 1 (3)."""
        got_rc, out, err = self.run_cli(*args, server=server)
        self.assertEqual(got_rc, rc, f"{args}: rc {got_rc}, stderr {err!r}")
        self.assertEqual(out, "", args)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith(f"rotsync {args[0]}: {code}: "), err)
        if field:
            self.assertIn(field, err)
        return err

    def make_room(self, hz="100"):
        return self.ok_json("create-room", self.room, "--tick-hz", hz)

    def make_object(self, oid, *args):
        return self.ok_json("create-object", self.room, oid, *args)

    def watch(self, *args):
        """A running `rotsync watch`, stdout piped."""
        return subprocess.Popen(
            [ROTSYNC, "watch", *args, "--server", self.server.address],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def assert_quat(self, got, want, tol=TOL):
        self.assertLessEqual(quat_distance(got, want), tol, (got, want))

    # --- rooms ----------------------------------------------------------------

    def test_room_lifecycle(self):
        before = datetime.datetime.utcnow()
        room = self.ok_json("create-room", self.room, "--tick-hz", "30")
        self.assertEqual(set(room), ROOM_KEYS)
        self.assertEqual(room["room_id"], self.room)
        self.assertEqual(room["tick_hz"], 30)
        self.assertEqual(room["object_count"], 0)
        self.assertRegex(room["create_time"], RFC3339)
        created = parse_time(room["create_time"])
        self.assertLess(abs((created - before).total_seconds()), 5)

        got = self.ok_json("get-room", self.room)
        self.assertEqual(got["room_id"], self.room)
        self.assertEqual(got["create_time"], room["create_time"])
        human = self.ok("get-room", self.room)
        self.assertTrue(human.startswith(f"room {self.room}: 30 Hz, 0 objects"),
                        human)

        listed = self.ok_json("list-rooms")
        self.assertEqual(set(listed), {"rooms"})
        ids = [r["room_id"] for r in listed["rooms"]]
        self.assertIn(self.room, ids)
        self.assertEqual(ids, sorted(ids))
        self.assertIn(f"room {self.room}: ", self.ok("list-rooms"))

        self.assertEqual(self.ok_json("delete-room", self.room),
                         {"room_id": self.room, "deleted": True})
        self.server_error("get-room", self.room, code="NOT_FOUND")
        self.server_error("delete-room", self.room, code="NOT_FOUND")

    def test_create_room_human(self):
        out = self.ok("create-room", self.room)
        self.assertRegex(out, rf"^room {self.room}: [\d.]+ Hz, 0 objects ")

    def test_create_room_errors(self):
        self.make_room()
        self.server_error("create-room", self.room, code="ALREADY_EXISTS")
        self.server_error("create-room", self.room + "x", "--tick-hz", "1000",
                          code="INVALID_ARGUMENT", field="tick_hz")
        self.usage_error("create-room", "x", "--tick-hz", "fast",
                         field="--tick-hz")
        self.usage_error("create-room", "x", "--tick-hz", "nan",
                         field="--tick-hz")
        self.usage_error("create-room", field="id")
        self.server_error("create-room", "", code="INVALID_ARGUMENT",
                          field="room_id")

    # --- objects --------------------------------------------------------------

    def test_object_lifecycle(self):
        self.make_room()
        obj = self.make_object("ship", "--quat", "0", repr(S), "0", repr(S),
                               "--max-speed-rad", "2.5", "--owner", "alice",
                               "--position", "1", "2", "3")
        self.assertEqual(set(obj), OBJECT_KEYS)
        self.assertEqual(obj["object_id"], "ship")
        self.assert_quat(quat_of(obj["orientation"]), Y90)
        self.assert_quat(quat_of(obj["target"]), Y90)
        self.assertTrue(obj["at_target"])
        self.assertEqual(obj["max_speed_rad_per_s"], 2.5)
        self.assertEqual(obj["owner"], "alice")
        self.assertEqual(obj["position"], [1, 2, 3])

        rock = self.make_object("rock", "--max-speed-deg", "180")
        # Relative 1e-7: the server keeps speeds in single precision.
        self.assertAlmostEqual(rock["max_speed_rad_per_s"], math.pi,
                               delta=math.pi * 1e-7)
        self.assertIsNone(rock["position"])
        self.assert_quat(quat_of(rock["orientation"]), IDENTITY)

        got = self.ok_json("get", self.room, "ship")
        self.assertEqual(got["owner"], "alice")
        human = self.ok("get", self.room, "ship")
        self.assertIn("object ship in room", human)
        self.assertIn("owner: alice", human)

        listed = self.ok_json("list", self.room)
        self.assertEqual(set(listed), {"room_id", "objects"})
        self.assertEqual([o["object_id"] for o in listed["objects"]],
                         ["rock", "ship"])
        lines = self.ok("list", self.room).splitlines()
        self.assertEqual(len(lines), 2)
        self.assertTrue(lines[0].startswith("rock ("), lines)

        self.assertEqual(self.ok_json("delete", self.room, "ship"),
                         {"room_id": self.room, "object_id": "ship",
                          "deleted": True})
        self.server_error("get", self.room, "ship", code="NOT_FOUND")
        self.server_error("delete", self.room, "ship", code="NOT_FOUND")

    def test_create_object_errors(self):
        self.make_room()
        self.make_object("a")
        self.server_error("create-object", self.room, "a",
                          code="ALREADY_EXISTS")
        self.server_error("create-object", "no-such-room", "a",
                          code="NOT_FOUND")
        self.usage_error("create-object", self.room, "b", "--quat", "0", "0",
                         "0", "2", field="--quat")
        self.usage_error("create-object", self.room, "b", "--quat", "1", "0",
                         field="--quat")
        self.usage_error("create-object", self.room, "b", "--max-speed-rad",
                         "-1", field="--max-speed-rad")
        self.usage_error("create-object", self.room, "b", "--max-speed-deg",
                         "-1", field="--max-speed-deg")
        self.usage_error("create-object", self.room, "b", "--max-speed-rad",
                         "1", "--max-speed-deg", "1", field="--max-speed-rad")
        # A speed's unit is in the option's name: bare --max-speed is refused.
        err = self.usage_error("create-object", self.room, "b", "--max-speed",
                               "3", field="--max-speed")
        self.assertEqual(err, "rotsync create-object: --max-speed needs a "
                              "unit: use --max-speed-rad or --max-speed-deg\n")
        self.usage_error("create-object", self.room, "b", "--position", "1",
                         "x", "3", field="--position")
        self.assertEqual(len(self.ok_json("list", self.room)["objects"]), 1)

    def test_set_speed(self):
        self.make_room()
        self.make_object("a")
        self.assertEqual(self.ok_json("set-speed", self.room, "a", "1.5",
                                      "--radians"),
                         {"room_id": self.room, "object_id": "a",
                          "max_speed_rad_per_s": 1.5})
        out = self.ok("set-speed", self.room, "a", "90", "--degrees")
        self.assertIn("1.57079632679 rad/s", out)
        got = self.ok_json("get", self.room, "a")
        self.assertAlmostEqual(got["max_speed_rad_per_s"], math.pi / 2,
                               delta=1e-7)
        self.usage_error("set-speed", self.room, "a", "-1", "--radians",
                         field="speed")
        self.usage_error("set-speed", self.room, "a", "quick", "--degrees",
                         field="speed")
        self.server_error("set-speed", self.room, "zz", "1", "--radians",
                          code="NOT_FOUND")

    def test_set_speed_needs_a_unit(self):
        self.make_room()
        self.make_object("a", "--max-speed-rad", "0.5")
        err = self.usage_error("set-speed", self.room, "a", "90",
                               field="speed")
        self.assertEqual(err, "rotsync set-speed: speed needs a unit: add "
                              "--degrees or --radians\n")
        err = self.usage_error("set-speed", self.room, "a", "90", "--degrees",
                               "--radians", field="--degrees or --radians")
        self.assertIn("not both", err)
        # Nothing was sent: the speed stays (applied at a tick, so wait one).
        self.wait_ticks(2)
        self.assertEqual(self.ok_json("get", self.room, "a")[
            "max_speed_rad_per_s"], 0.5)

    # --- targets --------------------------------------------------------------

    def test_set_target_every_form(self):
        self.make_room()
        self.make_object("a", "--position", "0", "0", "0")
        cases = [
            (["--quat", "0", repr(S), "0", repr(S)], Y90),
            (["--euler", "YXZ", "90", "0", "0", "--degrees"], Y90),
            (["--euler", "xyz", "0", repr(math.pi / 2), "0", "--radians"],
             Y90),
            (["--axis-angle", "0", "1", "0", repr(math.pi / 2), "--radians"],
             Y90),
            (["--axis-angle", "0", "3", "0", "90", "--degrees"], Y90),
            (["--relative-quat", "0", repr(S), "0", repr(S), "--local"], Y90),
            (["--relative-euler", "YXZ", "90", "0", "0", "--degrees"], Y90),
            (["--relative-axis-angle", "0", "1", "0", repr(math.pi / 2),
              "--world", "--radians"], Y90),
            (["--relative-euler", "YXZ", repr(math.pi / 2), "0", "0",
              "--radians"], Y90),
            (["--relative-axis-angle", "0", "1", "0", "90", "--degrees"],
             Y90),
            (["--look-at-dir", "1", "0", "0"], Y90),
            (["--look-at-dir", "1", "0", "0", "--forward", "-z"],
             (0.0, -S, 0.0, S)),
            (["--look-at-dir", "1", "0", "0", "--up", "0", "1", "0"], Y90),
            (["--look-at-point", "5", "0", "0"], Y90),
            (["--quat", "0", repr(S), "0", repr(S), "--snap"], Y90),
        ]
        for args, want in cases:
            with self.subTest(args=args):
                doc = self.ok_json("set-target", self.room, "a", *args)
                self.assertEqual(set(doc), {"room_id", "object_id", "resolved",
                                            "relative", "snap"})
                self.assert_quat(quat_of(doc["resolved"]), want)
                self.assertEqual(doc["relative"], "--relative" in args[0])
                self.assertEqual(doc["snap"], "--snap" in args)
        human = self.ok("set-target", self.room, "a", "--quat", "0", "0", "0",
                        "1")
        self.assertEqual(human, "target (x y z w): 0 0 0 1\n")
        human = self.ok("set-target", self.room, "a", "--relative-quat", "0",
                        "0", "0", "1")
        self.assertTrue(human.startswith("rotation (x y z w): 0 0 0 1"), human)

    def test_set_target_snap_sets_at_once(self):
        self.make_room()
        self.make_object("a")  # speed 0: only a snap can turn it
        self.ok("set-target", self.room, "a", "--euler", "YXZ", "90", "0", "0",
                "--degrees", "--snap")
        deadline = time.monotonic() + 5
        while True:
            got = self.ok_json("get", self.room, "a")
            if quat_distance(quat_of(got["orientation"]), Y90) <= TOL:
                break
            self.assertLess(time.monotonic(), deadline, got)
            time.sleep(0.02)
        self.assertTrue(got["at_target"])

    def test_set_target_errors(self):
        self.make_room()
        self.make_object("a")  # no position
        room = self.room
        self.usage_error("set-target", room, "a", field="exactly one target")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "1",
                         "--look-at-dir", "1", "0", "0", field="--quat and")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "2",
                         field="--quat")
        self.usage_error("set-target", room, "a", "--euler", "XXY", "1", "2",
                         "3", "--radians", field="--euler")
        self.usage_error("set-target", room, "a", "--euler", "YXZ", "1", "2",
                         "--radians", field="--euler")
        self.usage_error("set-target", room, "a", "--axis-angle", "0", "0",
                         "0", "1", "--degrees", field="--axis-angle")
        self.usage_error("set-target", room, "a", "--look-at-dir", "0", "0",
                         "0", field="--look-at-dir")
        self.usage_error("set-target", room, "a", "--look-at-dir", "1", "0",
                         "0", "--up", "0", "0", "0", field="--up")
        self.usage_error("set-target", room, "a", "--look-at-dir", "1", "0",
                         "0", "--forward", "x", field="--forward")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "1",
                         "--up", "0", "1", "0", field="--up")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "1",
                         "--local", field="--local")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "1",
                         "--degrees", field="--degrees")
        self.usage_error("set-target", room, "a", "--quat", "0", "0", "0", "1",
                         "--radians", field="--radians")
        self.usage_error("set-target", room, "a", "--look-at-dir", "1", "0",
                         "0", "--radians", field="--radians")
        self.usage_error("set-target", room, "a", "--relative-quat", "0", "0",
                         "0", "1", "--local", "--world", field="--local")
        # The server's refusals.
        rc, out, err = self.run_cli("set-target", room, "a", "--look-at-point",
                                    "1", "0", "0")
        self.assertEqual(rc, 1, err)
        self.assertRegex(err, r"^rotsync set-target: "
                              r"(INVALID_ARGUMENT|FAILED_PRECONDITION): ")
        self.server_error("set-target", room, "zz", "--quat", "0", "0", "0",
                          "1", code="NOT_FOUND")
        self.server_error("set-target", "no-such-room", "a", "--quat", "0",
                          "0", "0", "1", code="NOT_FOUND")

    def test_set_target_angles_need_a_unit(self):
        """Each form with an angle, without --degrees or --radians: exit 2,
        one line naming the option, and nothing sent."""
        self.make_room()
        self.make_object("a", "--max-speed-rad", "1")
        forms = [
            ["--euler", "YXZ", "90", "0", "0"],
            ["--axis-angle", "0", "1", "0", "90"],
            ["--relative-euler", "YXZ", "90", "0", "0"],
            ["--relative-axis-angle", "0", "1", "0", "90"],
        ]
        for form in forms:
            with self.subTest(form=form[0]):
                for extra in ([], ["--snap"], ["--local"]):
                    if extra == ["--local"] and "relative" not in form[0]:
                        continue
                    err = self.usage_error("set-target", self.room, "a",
                                           *form, *extra, field=form[0])
                    self.assertEqual(err, f"rotsync set-target: {form[0]} "
                                          "needs a unit: add --degrees or "
                                          "--radians\n")
                err = self.usage_error("set-target", self.room, "a", *form,
                                       "--degrees", "--radians",
                                       field="--degrees or --radians")
                self.assertIn("not both", err)
        # The refusals are local: the object never got a target.
        self.wait_ticks(2)
        got = self.ok_json("get", self.room, "a")
        self.assert_quat(quat_of(got["target"]), IDENTITY)
        self.assertTrue(got["at_target"])
        self.assert_quat(quat_of(got["orientation"]), IDENTITY)

    def wait_ticks(self, n):
        """Waits (bounded) until the room has run n more ticks."""
        start = self.ok_json("get-room", self.room)["last_tick"]
        deadline = time.monotonic() + 5
        while self.ok_json("get-room", self.room)["last_tick"] < start + n:
            self.assertLess(time.monotonic(), deadline, "the room's ticks")
            time.sleep(0.01)

    # --- watch ----------------------------------------------------------------

    def test_watch_json_lines(self):
        self.make_room("50")
        self.make_object("a", "--max-speed-rad", "3")
        self.make_object("b")
        # 90 degrees at 3 rad/s is about 26 ticks at 50 Hz; 40 frames see
        # the turn start whatever empty frames come first.
        p = self.watch(self.room, "--count", "40", "--json")
        first = json.loads(read_line(p.stdout, 10))
        self.ok("set-target", self.room, "a", "--axis-angle", "0", "1", "0",
                "90", "--degrees")
        out, err = p.communicate(timeout=20)
        self.assertEqual(p.returncode, 0, err)
        frames = [first] + [json.loads(line) for line in out.splitlines()]
        self.assertEqual(len(frames), 40)
        for f in frames:
            self.assertEqual(set(f), FRAME_KEYS)
            self.assertEqual(f["room_id"], self.room)
            self.assertRegex(f["server_time"], RFC3339)
            self.assertIn(f["kind"], ("snapshot", "delta", "coalesced"))
            for o in f["objects"]:
                self.assertEqual(set(o), {"id", "quat"})
                self.assertEqual(set(o["quat"]), {"x", "y", "z", "w"})
        self.assertEqual(frames[0]["kind"], "snapshot")
        self.assertEqual(sorted(o["id"] for o in frames[0]["objects"]),
                         ["a", "b"])
        ticks = [f["tick"] for f in frames]
        self.assertEqual(ticks, sorted(set(ticks)))
        # Only a turns; b never appears after the snapshot.
        moved = [f for f in frames[1:] if f["objects"]]
        self.assertTrue(moved, frames)
        for f in moved:
            self.assertEqual([o["id"] for o in f["objects"]], ["a"])

    def test_watch_segments_shows_each_turn_once_with_its_arrival(self):
        self.make_room("50")
        self.make_object("a", "--max-speed-rad", "3")
        p = self.watch(self.room, "--encoding", "segments", "--json")
        try:
            first = json.loads(read_line(p.stdout, 10))
            self.assertEqual(first["kind"], "snapshot")
            self.assertEqual(first["component_bits"], 11)  # 0.3 degrees at every tick
            self.assertLess(first["max_error_deg"], 0.3)
            self.ok("set-target", self.room, "a", "--axis-angle", "0", "1", "0",
                    "90", "--degrees")
            deadline = time.monotonic() + 10
            while True:
                line = read_line(p.stdout, max(0.1, deadline - time.monotonic()))
                self.assertTrue(line, "no frame with the turn")
                objects = json.loads(line)["objects"]
                if objects and "turn" in objects[0]:
                    break
            turn = objects[0]["turn"]
            # 90 degrees at 3 rad/s and 50 Hz: 27 steps (26.2, rounded up).
            self.assertEqual(turn["arrival_tick"] - turn["origin_tick"], 27)
            s = math.sqrt(0.5)
            for got, want in zip((turn["target"][k] for k in "xyzw"), (0, s, 0, s)):
                self.assertAlmostEqual(abs(got), want, delta=0.003)
        finally:
            p.send_signal(signal.SIGINT)
            p.communicate(timeout=10)
        self.assertEqual(p.returncode, 0)
        self.usage_error("watch", self.room, "--max-error-deg", "0.1", field="--max-error-deg")
        self.server_error("watch", self.room, "--encoding", "segments", "--max-error-deg",
                          "0.0001", code="INVALID_ARGUMENT", field="max_error_deg")

    def test_watch_human(self):
        self.make_room()
        self.make_object("a")
        self.make_object("b")
        out = self.ok("watch", self.room, "--count", "1")
        self.assertRegex(
            out, r"^tick \d+ snapshot 2 objects: a \(0 0 0 1\) b \(0 0 0 1\)\n$")

    def test_watch_filter_and_euler(self):
        self.make_room()
        self.make_object("a", "--quat", "0", repr(S), "0", repr(S))
        self.make_object("b")
        lines = self.ok("watch", self.room, "--objects", "a", "--euler", "YXZ",
                        "--count", "1", "--json").splitlines()
        frame = json.loads(lines[0])
        self.assertEqual([o["id"] for o in frame["objects"]], ["a"])
        euler = frame["objects"][0]["euler"]
        self.assertEqual(set(euler), {"sequence", "angles", "gimbal_lock",
                                      "unit"})
        self.assertEqual(euler["sequence"], "YXZ")
        self.assertEqual(euler["unit"], "degrees")
        for got, want in zip(euler["angles"], (90, 0, 0)):
            self.assertAlmostEqual(got, want, delta=1e-3)
        human = self.ok("watch", self.room, "--objects", "a,b", "--euler",
                        "YXZ", "--count", "1")
        self.assertRegex(human, r"^tick \d+ snapshot 2 objects: a \(.*\) "
                                r"YXZ\(90 0 0\) b \(0 0 0 1\) YXZ\(0 0 0\)\n$")

    def test_watch_shows_removed_objects(self):
        self.make_room()
        self.make_object("a")
        p = self.watch(self.room, "--json")
        try:
            json.loads(read_line(p.stdout, 10))
            self.ok("delete", self.room, "a")
            deadline = time.monotonic() + 10
            while True:
                line = read_line(p.stdout, max(0.1, deadline - time.monotonic()))
                self.assertTrue(line, "no frame with the removal")
                if "a" in json.loads(line)["removed"]:
                    break
        finally:
            p.send_signal(signal.SIGINT)
            p.communicate(timeout=10)
        self.assertEqual(p.returncode, 0)

    def test_watch_duration(self):
        self.make_room()
        start = time.monotonic()
        out = self.ok("watch", self.room, "--duration", "0.5")
        elapsed = time.monotonic() - start
        self.assertGreaterEqual(elapsed, 0.5)
        self.assertLess(elapsed, 5)
        self.assertTrue(out.startswith("tick "), out)

    def test_watch_sigint_and_sigterm_end_cleanly(self):
        self.make_room()
        for sig in (signal.SIGINT, signal.SIGTERM):
            with self.subTest(sig=sig):
                p = self.watch(self.room)
                self.assertTrue(read_line(p.stdout, 10).startswith("tick "))
                p.send_signal(sig)
                _, err = p.communicate(timeout=10)
                self.assertEqual(p.returncode, 0, err)
                self.assertEqual(err, b"")

    def test_watch_ends_when_the_room_is_deleted(self):
        self.make_room()
        p = self.watch(self.room)
        self.assertTrue(read_line(p.stdout, 10).startswith("tick "))
        self.ok("delete-room", self.room)
        _, err = p.communicate(timeout=10)
        self.assertEqual(p.returncode, 1, err)
        self.assertTrue(err.decode().startswith("rotsync watch: NOT_FOUND: "),
                        err)

    def test_watch_errors(self):
        self.make_room()
        self.usage_error("watch", self.room, "--count", "0", field="--count")
        self.usage_error("watch", self.room, "--count", "-3", field="--count")
        self.usage_error("watch", self.room, "--duration", "0",
                         field="--duration")
        self.usage_error("watch", self.room, "--duration", "soon",
                         field="--duration")
        self.usage_error("watch", self.room, "--euler", "QQQ", field="--euler")
        self.server_error("watch", "no-such-room", "--count", "1",
                          code="NOT_FOUND")

    # --- health ---------------------------------------------------------------

    def test_health(self):
        self.assertEqual(self.run_cli("health"), (0, "SERVING\n", ""))
        rc, out, err = self.run_cli("health", "--service", "rotsync.v1.RotsyncService", "--json")
        self.assertEqual(rc, 0, err)
        self.assertEqual(json.loads(out),
                         {"service": "rotsync.v1.RotsyncService", "status": "SERVING"})
        # A service the server does not know: the server's NOT_FOUND, exit 1.
        rc, out, err = self.run_cli("health", "--service", "no.such.Service")
        self.assertEqual(rc, 1)
        self.assertEqual(out, "")
        self.assertTrue(err.startswith("rotsync health: NOT_FOUND: "), err)

    # --- everything -------------------------------------------------------------

    def test_unreachable_server_is_exit_3(self):
        # A port nobody listens on: a server's, after it stopped.
        other = Rotsyncd(ROTSYNCD)
        address = other.address
        self.assertEqual(other.terminate(), 0)
        other.stderr.close()
        for args in (["list-rooms"], ["get-room", "x"],
                     ["watch", "x", "--count", "1"], ["health"]):
            with self.subTest(args=args):
                rc, out, err = self.run_cli(*args, "--server", address,
                                            server=False)
                self.assertEqual(rc, 3, err)
                self.assertEqual(out, "")
                self.assertTrue(
                    err.startswith(f"rotsync {args[0]}: UNAVAILABLE: "), err)
        self.usage_error("list-rooms", "--server", "", field="--server")

    def test_help(self):
        for cmd in ("create-room", "get-room", "list-rooms", "delete-room",
                    "create-object", "get", "list", "delete", "set-speed",
                    "set-target", "watch", "health"):
            with self.subTest(cmd=cmd):
                rc, out, err = self.run_cli(cmd, "--help", server=False)
                self.assertEqual(rc, 0, err)
                self.assertIn("--server", out)
                self.assertIn("--json", out)
                self.assertIn("Exit status", out)
        rc, out, _ = self.run_cli("--help", server=False)
        self.assertEqual(rc, 0)
        for cmd in ("create-room", "set-target", "watch"):
            self.assertIn(cmd, out)


if __name__ == "__main__":
    unittest.main()
