"""Per-principal limits (docs/SECURITY.md, "Limits"), seen from outside.

Each class runs one rotsyncd with --auth-keys and small limits; principals
are token subjects (two subjects, two principals), fresh per test so that
every bucket starts full at the principal's first call.

* RPC rate: the call after the burst is RESOURCE_EXHAUSTED naming
  --limit-rpcs-per-s, stream starts included; another principal is
  unaffected at that moment; the bucket refills (no sooner than its rate
  allows); rotsync_rate_limited_total{limit="rpcs"} counts each refusal.
* Targets: a unary batch over the burst, or over the rate, is refused and
  applies nothing; a stream over the rate is held back and loses nothing
  (and takes at least (sent - burst) / rate); a message over the burst ends
  the stream naming it; a stream held back longer than
  --limit-stream-throttle ends (PushTargets and Sync).
* Updates (--limit-updates-per-s): a principal's streams are sent no more
  than its budget, as coalesced catch-ups, and lose nothing; another
  principal's stream of the same room gets every tick.
* Streams (--limit-streams), rooms (--limit-rooms), a room's queue
  (--max-pending-commands, --max-pending-commands-per-principal).
* Fairness: a flooding principal (its own process) is limited while
  another's subscriber gets every tick, uncoalesced, and its targets land
  at the next tick.

Timing: the machine is shared and noisy. Rates are asserted only as
bounds that noise cannot break (a refill never comes sooner than the rate
allows; the time a token bucket needs is a lower bound); where a refusal
depends on the clock (a bucket refills while we call), it is asserted only
when the call returned before the earliest time the bucket could refill.
"""
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import grpc

from rotsyncd import (FrameReader, Rotsyncd, ServerTestCase, angle_between, axis_angle_quat,
                      metric, pb, pb_grpc, q, qt, wait_for)
from tokens import Ed25519Key, mint, write_jwks

OK = grpc.StatusCode.OK
EXHAUSTED = grpc.StatusCode.RESOURCE_EXHAUSTED
IDENTITY = (0.0, 0.0, 0.0, 1.0)
Y90 = (0.0, 0.7071067811865476, 0.0, 0.7071067811865476)
X90 = (0.7071067811865476, 0.0, 0.0, 0.7071067811865476)


def call(fn, *args, **kwargs):
    """(status code, response or details) of a unary call."""
    try:
        return OK, fn(*args, **kwargs)
    except grpc.RpcError as e:
        return e.code(), e.details()


def targets(ids, quat, snap=True):
    return [pb.ObjectTarget(object_id=oid, target=pb.Target(quaternion=q(*quat), snap=snap))
            for oid in ids]


class AuthServerTestCase(ServerTestCase):
    """A rotsyncd with --auth-keys; self.stub is a backend ("admin")."""

    @classmethod
    def setUpClass(cls):
        cls._dir = tempfile.TemporaryDirectory()
        cls.key = Ed25519Key("limits-1")
        path = os.path.join(cls._dir.name, "keys.jwks")
        write_jwks(path, cls.key)
        cls.server = Rotsyncd(*cls.BASE_FLAGS, "--auth-keys", path, *cls.FLAGS).start()
        cls.stub = cls.client("admin")

    @classmethod
    def tearDownClass(cls):
        cls.server.kill()
        cls._dir.cleanup()

    @classmethod
    def token(cls, sub, role="backend", **claims):
        return mint(cls.key, sub=sub, role=role, ttl=3600, **claims)

    @classmethod
    def client(cls, sub, role="backend", **claims):
        """A stub on its own connection, every call carrying sub's token."""
        return pb_grpc.RotsyncServiceStub(
            cls.server.channel(token=cls.token(sub, role, **claims)))

    def limited(self, limit):
        return metric(self.server.metrics(), "rotsync_rate_limited_total", limit=limit)

    def accepted(self):
        return metric(self.server.metrics(), "rotsync_targets_accepted_total")

    def objects(self, rid, n, prefix="o", owner=""):
        return [self.obj(rid, f"{prefix}{i}", owner=owner) for i in range(n)]


class RpcRateTest(AuthServerTestCase):
    # One token every 2 s: the window in which a refusal is certain is wide.
    RATE = 0.5
    BURST = 5
    FLAGS = ("--limit-rpcs-per-s", str(RATE), "--limit-rpc-burst", str(BURST))

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.rid = "rpc-room"
        cls.stub.CreateRoom(pb.CreateRoomRequest(room_id=cls.rid))  # admin's one call

    def burn(self, stub):
        """Calls until the first refusal (bounded); returns (successes,
        details of the refusal, monotonic time before the first call, the
        earliest time the bucket can give another token)."""
        t_before = time.monotonic()
        ok = 0
        for _ in range(self.BURST + 10):
            code, details = call(stub.ListRooms, pb.ListRoomsRequest())
            if code == OK:
                ok += 1
                continue
            self.assertEqual(code, EXHAUSTED, details)
            t_refused = time.monotonic()
            # The bucket starts full at the principal's first call, after
            # t_before: BURST at once, then at most RATE per second since.
            self.assertGreaterEqual(ok, self.BURST)
            self.assertLessEqual(ok, self.BURST + self.RATE * (t_refused - t_before))
            # ok + 1 tokens are there no sooner than this.
            return ok, details, t_before, t_before + (ok + 1 - self.BURST) / self.RATE
        self.fail(f"no refusal within {self.BURST + 10} calls")

    def test_over_the_burst_refused_others_unaffected_then_refilled(self):
        a = self.client(self.unique("a"))
        b = self.client(self.unique("b"))
        before = self.limited("rpcs")
        ok, details, _, t_earliest = self.burn(a)
        refusals = 1
        self.assertIn("--limit-rpcs-per-s", details)
        self.assertIn("calls per second", details)

        # Another principal at the same moment: its own bucket, full.
        for _ in range(self.BURST):
            code, resp = call(b.ListRooms, pb.ListRoomsRequest())
            self.assertEqual(code, OK, resp)
        # And A is still refused (asserted only while its bucket cannot
        # have refilled: the call returned before the earliest refill).
        code, details = call(a.ListRooms, pb.ListRoomsRequest())
        if code != OK:
            refusals += 1
        if time.monotonic() < t_earliest:
            self.assertEqual(code, EXHAUSTED, details)

        # The bucket refills: poll (refusals take nothing), bounded.
        deadline = t_earliest + 10
        while True:
            code, details = call(a.ListRooms, pb.ListRoomsRequest())
            t_returned = time.monotonic()
            if code == OK:
                break
            self.assertEqual(code, EXHAUSTED, details)
            refusals += 1
            self.assertLess(t_returned, deadline, "A's bucket never refilled")
            time.sleep(0.05)  # pacing the poll, not synchronising
        # Never sooner than the rate allows.
        self.assertGreaterEqual(t_returned, t_earliest)
        # Each refusal counted once, under limit="rpcs".
        self.assertEqual(self.limited("rpcs") - before, refusals)

    def test_stream_starts_are_charged(self):
        c = self.client(self.unique("c"))
        _, _, _, t_earliest = self.burn(c)
        sub = c.Subscribe(pb.SubscribeRequest(room_id=self.rid))
        code, details = call(next, sub)
        push_code, push_details = call(c.PushTargets, iter([]))
        if time.monotonic() < t_earliest:
            self.assertEqual(code, EXHAUSTED, details)
            self.assertIn("--limit-rpcs-per-s", details)
            self.assertEqual(push_code, EXHAUSTED, push_details)
            self.assertIn("--limit-rpcs-per-s", push_details)
        sub.cancel()


class TargetBurstTest(AuthServerTestCase):
    # 10 targets a second: 20 targets take 2 s to come back.
    RATE = 10
    BURST = 50
    FLAGS = ("--limit-targets-per-s", str(RATE), "--limit-target-burst", str(BURST),
             "--limit-stream-throttle", "1m")

    def test_unary_batch_over_the_burst_or_the_rate_applies_nothing(self):
        rid = self.room()
        ids = self.objects(rid, self.BURST + 1)
        p = self.client(self.unique("p"))
        before = self.limited("targets")
        t_before = time.monotonic()

        # More than the burst: never possible, refused, nothing applied.
        code, details = call(p.BatchSetTargets, pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids, Y90)))
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn(f"{self.BURST + 1} targets at once", details)
        self.assertIn(f"--limit-target-burst {self.BURST}", details)
        refusals = 1

        # Exactly the burst: the refused batch took nothing from the bucket.
        code, resp = call(p.BatchSetTargets, pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids[:self.BURST], Y90)))
        self.assertEqual(code, OK, resp)
        self.assertEqual(resp.accepted_count, self.BURST)

        # Then 20 more: over the rate until 2 s after the first call.
        code, details = call(p.BatchSetTargets, pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids[:20], X90)))
        rate_refused = code == EXHAUSTED
        if time.monotonic() < t_before + 20 / self.RATE:
            self.assertEqual(code, EXHAUSTED, details)
            self.assertIn("--limit-targets-per-s", details)
        refusals += rate_refused

        self.wait_ticks(rid, 2)
        for oid in ids[:self.BURST]:
            o = self.get(rid, oid)
            expected = X90 if (oid in ids[:20] and not rate_refused) else Y90
            self.assertSameRotation(qt(o.orientation), expected, msg=oid)
            self.assertSameRotation(qt(o.target), expected, msg=oid)
        last = self.get(rid, ids[-1])
        self.assertSameRotation(qt(last.orientation), IDENTITY)
        self.assertSameRotation(qt(last.target), IDENTITY)
        self.assertEqual(self.limited("targets") - before, refusals)

    def test_push_message_over_the_burst_ends_the_stream(self):
        rid = self.room()
        oid = self.obj(rid)
        p = self.client(self.unique("p"))
        messages = [pb.PushTargetsRequest(room_id=rid, targets=targets([oid], Y90)),
                    pb.PushTargetsRequest(room_id=rid,
                                          targets=targets([oid] * (self.BURST + 1), X90))]
        code, details = call(p.PushTargets, iter(messages), timeout=10)
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("message 1", details)
        self.assertIn("--limit-target-burst", details)
        self.wait_ticks(rid, 2)
        # Message 0 stays; message 1 applied nothing.
        self.assertSameRotation(qt(self.get(rid, oid).orientation), Y90)

    def test_sync_message_over_the_burst_ends_the_stream(self):
        rid = self.room()
        oid = self.obj(rid)
        p = self.client(self.unique("p"))
        done = threading.Event()

        def requests():
            yield pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=rid))
            yield pb.SyncRequest(targets=pb.SyncTargets(targets=targets([oid], Y90)))
            yield pb.SyncRequest(targets=pb.SyncTargets(
                targets=targets([oid] * (self.BURST + 1), X90)))
            done.wait(10)  # keep our side open: the server must end it

        reader = FrameReader(p.Sync(requests()))
        code, details = reader.wait_end(10)
        done.set()
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("message 2", details)
        self.assertIn("--limit-target-burst", details)
        self.wait_ticks(rid, 2)
        self.assertSameRotation(qt(self.get(rid, oid).orientation), Y90)


def turn(m, i):
    """A target distinct per message m and object i."""
    return axis_angle_quat((0, 1, 0), 0.02 * (m + 1) + 0.1 * i)


class StreamPacingTest(AuthServerTestCase):
    RATE = 100
    BURST = 50
    MESSAGES = 30
    PER_MESSAGE = 10  # 300 targets: (300 - 50) / 100 = 2.5 s at least
    # Long enough that the throttle never ends these streams.
    FLAGS = ("--limit-targets-per-s", str(RATE), "--limit-target-burst", str(BURST),
             "--limit-stream-throttle", "1m")

    def min_seconds(self):
        return (self.MESSAGES * self.PER_MESSAGE - self.BURST) / self.RATE

    def message_targets(self, ids, m):
        return [pb.ObjectTarget(object_id=ids[i % len(ids)],
                                target=pb.Target(quaternion=q(*turn(m, i % len(ids)))))
                for i in range(self.PER_MESSAGE)]

    def check_last_targets(self, rid, ids):
        self.wait_ticks(rid, 2)
        for i, oid in enumerate(ids):
            self.assertSameRotation(qt(self.get(rid, oid).target),
                                    turn(self.MESSAGES - 1, i), msg=oid)

    def test_push_targets_over_the_rate_is_held_back_and_loses_nothing(self):
        rid = self.room()
        ids = self.objects(rid, 5)
        p = self.client(self.unique("p"))
        accepted_before = self.accepted()
        limited_before = self.limited("targets")
        messages = [pb.PushTargetsRequest(room_id=rid, targets=self.message_targets(ids, m))
                    for m in range(self.MESSAGES)]
        t0 = time.monotonic()
        resp = p.PushTargets(iter(messages), timeout=60)
        elapsed = time.monotonic() - t0
        sent = self.MESSAGES * self.PER_MESSAGE
        self.assertEqual(resp.accepted_count, sent)
        self.assertEqual(self.accepted() - accepted_before, sent)
        # A lower bound only (the bucket is exact; 50 ms for clock reading).
        self.assertGreaterEqual(elapsed, self.min_seconds() - 0.05)
        # Held-back messages are counted.
        self.assertGreater(self.limited("targets"), limited_before)
        self.check_last_targets(rid, ids)

    def test_sync_over_the_rate_is_held_back_loses_nothing_and_keeps_its_frames(self):
        rid = self.room()
        ids = self.objects(rid, 5)
        p = self.client(self.unique("p"))
        accepted_before = self.accepted()
        missed_before = self.missed_ticks(rid)

        def requests():
            yield pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=rid))
            for m in range(self.MESSAGES):
                yield pb.SyncRequest(targets=pb.SyncTargets(targets=self.message_targets(ids, m)))

        t0 = time.monotonic()
        frames = [r.frame for r in p.Sync(requests(), timeout=60)]  # ends OK: we closed
        elapsed = time.monotonic() - t0
        self.assertEqual(self.accepted() - accepted_before, self.MESSAGES * self.PER_MESSAGE)
        self.assertGreaterEqual(elapsed, self.min_seconds() - 0.05)
        self.check_last_targets(rid, ids)
        # While its reads were held back, its frames kept coming, every tick.
        self.assertEqual(frames[0].kind, pb.FRAME_KIND_SNAPSHOT)
        self.assertGreater(frames[-1].tick - frames[0].tick, 60)
        self.assertContiguous(frames[1:], self.missed_ticks(rid) - missed_before)


class ThrottleTest(AuthServerTestCase):
    RATE = 100
    BURST = 50
    FLAGS = ("--limit-targets-per-s", str(RATE), "--limit-target-burst", str(BURST),
             "--limit-stream-throttle", "1s")
    # 35 messages of 10: held back for (350 - 50) / 100 = 3 s, 3 x the throttle.
    MESSAGES = 35

    def push_messages(self, rid, oid, stop=None):
        for _ in range(self.MESSAGES):
            if stop is not None and stop.is_set():
                return
            yield pb.PushTargetsRequest(room_id=rid, targets=targets([oid] * 10, Y90, snap=False))

    def assertThrottled(self, code, details):
        self.assertEqual(code, EXHAUSTED, details)
        self.assertRegex(details, r"^message \d+: ")
        self.assertIn("--limit-targets-per-s", details)
        self.assertIn("--limit-stream-throttle", details)

    # A single stream pushing over the rate for good: each message passes
    # only after its timer, so the stream is held back without a break and
    # ends after --limit-stream-throttle.
    def test_throttle_ends_a_push_stream_held_back_too_long(self):
        rid = self.room()
        oid = self.obj(rid)
        p = self.client(self.unique("p"))
        code, details = call(p.PushTargets, self.push_messages(rid, oid), timeout=30)
        self.assertThrottled(code, details)

    # The same on a Sync stream.
    def test_throttle_ends_a_sync_stream_held_back_too_long(self):
        rid = self.room()
        oid = self.obj(rid)
        p = self.client(self.unique("p"))

        def requests():
            yield pb.SyncRequest(subscribe=pb.SubscribeRequest(room_id=rid))
            for m in self.push_messages(rid, oid):
                yield pb.SyncRequest(targets=pb.SyncTargets(targets=m.targets))

        reader = FrameReader(p.Sync(requests(), timeout=30))
        code, details = reader.wait_end(30)
        self.assertThrottled(code, details)

    def test_throttle_ends_a_stream_starved_by_its_own_principal(self):
        """Unary calls of the same principal take each token as it comes
        back, so the stream's 10-target messages keep being refused at their
        retry: held back without a break, the stream ends."""
        rid = self.room()
        oid, other = self.obj(rid), self.obj(rid)
        sub = self.unique("p")
        p, sniper = self.client(sub), self.client(sub)
        stop = threading.Event()
        sniped = []

        def snipe():
            deadline = time.monotonic() + 20
            req = pb.SetTargetRequest(room_id=rid, object_id=other,
                                      target=pb.Target(quaternion=q(*X90)))
            while not stop.is_set() and time.monotonic() < deadline:
                sniped.append(call(sniper.SetTarget, req)[0])

        t = threading.Thread(target=snipe, daemon=True)
        t.start()
        try:
            t0 = time.monotonic()
            code, details = call(p.PushTargets, self.push_messages(rid, oid, stop), timeout=15)
            elapsed = time.monotonic() - t0
        finally:
            stop.set()
            t.join(10)
        self.assertThrottled(code, details)
        self.assertIn(OK, sniped)  # the sniper did take tokens
        self.assertGreaterEqual(elapsed, 1.0)  # held back for the throttle at least


class StreamLimitTest(AuthServerTestCase):
    FLAGS = ("--limit-streams", "2")

    def open_subscribe(self, stub, rid):
        """A Subscribe that got its snapshot (so it is open), or the status
        of its refusal."""
        reader = FrameReader(stub.Subscribe(pb.SubscribeRequest(room_id=rid)))
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            if not reader.frames.empty():
                return reader, None
            if reader.done.is_set():
                return reader, (reader.code, reader.details)
            time.sleep(0.01)
        self.fail("a Subscribe neither opened nor ended within 5 s")

    def test_third_stream_refused_others_open_and_a_closed_one_frees_its_slot(self):
        rid = self.room()
        sub = self.unique("a")
        a = self.client(sub)
        before = self.limited("streams")
        first, err = self.open_subscribe(a, rid)
        self.assertIsNone(err)
        second, err = self.open_subscribe(a, rid)
        self.assertIsNone(err)

        _, err = self.open_subscribe(a, rid)
        self.assertEqual(err[0], EXHAUSTED, err)
        self.assertIn("--limit-streams", err[1])
        refusals = 1
        # Every kind of stream counts; a second connection of A too.
        a2 = self.client(sub)
        code, details = call(a2.PushTargets, iter([]), timeout=5)
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("--limit-streams", details)
        refusals += 1
        sync = FrameReader(a2.Sync(iter([pb.SyncRequest(
            subscribe=pb.SubscribeRequest(room_id=rid))])))
        code, details = sync.wait_end(5)
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("--limit-streams", details)
        refusals += 1

        # Another principal opens one at the same moment.
        b_reader, err = self.open_subscribe(self.client(self.unique("b")), rid)
        self.assertIsNone(err)

        # One of A's ends: a new one opens (the slot is freed as the server
        # sees the cancel: retried, bounded).
        first.call.cancel()
        deadline = time.monotonic() + 5
        while True:
            third, err = self.open_subscribe(a, rid)
            if err is None:
                break
            self.assertEqual(err[0], EXHAUSTED, err)
            refusals += 1
            self.assertLess(time.monotonic(), deadline, "the cancelled stream's slot never freed")
            time.sleep(0.02)
        self.assertEqual(self.limited("streams") - before, refusals)
        # The two open ones still get frames.
        second.next(5)
        third.next(5)
        for r in (second, third, b_reader):
            r.call.cancel()


class RoomLimitTest(AuthServerTestCase):
    FLAGS = ("--limit-rooms", "1")

    def create(self, stub, rid):
        return call(stub.CreateRoom, pb.CreateRoomRequest(room_id=rid))

    def test_second_room_refused_until_the_first_is_deleted(self):
        a = self.client(self.unique("a"))
        r1, r2 = self.unique("room"), self.unique("room")
        before = self.limited("rooms")
        self.assertEqual(self.create(a, r1)[0], OK)
        code, details = self.create(a, r2)
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("--limit-rooms", details)
        self.assertEqual(call(a.GetRoom, pb.GetRoomRequest(room_id=r2))[0],
                         grpc.StatusCode.NOT_FOUND)
        self.assertEqual(self.limited("rooms") - before, 1)
        # Another principal is not affected.
        b = self.client(self.unique("b"))
        r3 = self.unique("room")
        self.assertEqual(self.create(b, r3)[0], OK)
        a.DeleteRoom(pb.DeleteRoomRequest(room_id=r1))
        self.assertEqual(self.create(a, r2)[0], OK)
        for rid in (r2, r3):
            self.stub.DeleteRoom(pb.DeleteRoomRequest(room_id=rid))

    def test_a_failed_create_room_uses_no_slot(self):
        b = self.client(self.unique("b"))
        taken = self.unique("room")
        self.assertEqual(self.create(b, taken)[0], OK)
        a = self.client(self.unique("a"))
        for _ in range(3):
            self.assertEqual(self.create(a, taken)[0], grpc.StatusCode.ALREADY_EXISTS)
        code, _ = call(a.CreateRoom, pb.CreateRoomRequest(room_id=self.unique("room"),
                                                          tick_hz=1000))
        self.assertEqual(code, grpc.StatusCode.INVALID_ARGUMENT)
        mine = self.unique("room")
        code, details = self.create(a, mine)
        self.assertEqual(code, OK, details)
        for rid in (taken, mine):
            self.stub.DeleteRoom(pb.DeleteRoomRequest(room_id=rid))

    def test_a_room_deleted_by_another_backend_frees_its_creators_slot(self):
        a = self.client(self.unique("a"))
        r1, r2 = self.unique("room"), self.unique("room")
        self.assertEqual(self.create(a, r1)[0], OK)
        self.assertEqual(self.create(a, r2)[0], EXHAUSTED)
        self.client(self.unique("b")).DeleteRoom(pb.DeleteRoomRequest(room_id=r1))
        self.assertEqual(self.create(a, r2)[0], OK)
        self.stub.DeleteRoom(pb.DeleteRoomRequest(room_id=r2))


class QueueShareTest(AuthServerTestCase):
    TOTAL = 15
    SHARE = 10
    FLAGS = ("--max-pending-commands", str(TOTAL),
             "--max-pending-commands-per-principal", str(SHARE))
    ATTEMPTS = 5  # a tick may fall inside the sequence: then it is redone

    def batch(self, stub, rid, ids, quat):
        return call(stub.BatchSetTargets, pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids, quat)))

    def test_a_principals_share_and_the_rooms_total(self):
        rid = self.room(tick_hz=1.0)  # a tick a second: the queue fills between
        a = self.client(self.unique("a"))
        b = self.client(self.unique("b"))
        reader = self.subscribe(rid)  # a frame every tick (empty ones too)
        reader.next(5)
        before = self.limited("pending")
        refusals = 0
        for attempt in range(self.ATTEMPTS):
            ids = self.objects(rid, 20, prefix=f"o{attempt}-")  # fresh, at the identity
            reader.next(5)  # a tick has just run: its queue is empty
            t0 = self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room.last_tick
            results = {
                "a_share": self.batch(a, rid, ids[:10], Y90),
                "a_over_share": self.batch(a, rid, ids[10:11], Y90),
                "b_within_total": self.batch(b, rid, ids[11:16], Y90),
                "b_over_total": self.batch(b, rid, ids[16:17], Y90),
                "a_over_total": self.batch(a, rid, ids[17:18], Y90),
            }
            refusals += sum(1 for code, _ in results.values() if code == EXHAUSTED)
            if self.stub.GetRoom(pb.GetRoomRequest(room_id=rid)).room.last_tick == t0:
                break
        else:
            self.fail(f"a tick fell inside each of {self.ATTEMPTS} sequences")
        self.assertEqual(results["a_share"][0], OK, results["a_share"][1])
        code, details = results["a_over_share"]
        self.assertEqual(code, EXHAUSTED, details)
        self.assertIn("(--max-pending-commands-per-principal)", details)
        self.assertIn("has 10 commands waiting", details)
        # Another principal still queues in the same room before the tick.
        self.assertEqual(results["b_within_total"][0], OK, results["b_within_total"][1])
        for key in ("b_over_total", "a_over_total"):
            code, details = results[key]
            self.assertEqual(code, EXHAUSTED, details)
            self.assertIn("(--max-pending-commands)", details)
            self.assertIn(f"has {self.TOTAL} commands waiting", details)
        self.assertEqual(self.limited("pending") - before, refusals)

        # After the tick: what was queued is applied, what was refused is not.
        self.wait_ticks(rid, 1)
        for i, oid in enumerate(ids):
            o = self.get(rid, oid)
            expected = Y90 if i < 10 or 11 <= i < 16 else IDENTITY
            self.assertSameRotation(qt(o.orientation), expected, msg=oid)
        # And the queue is free again: A queues its whole share.
        reader.next(5)
        code, details = self.batch(a, rid, ids[:10], X90)
        self.assertEqual(code, OK, details)
        reader.call.cancel()


# --- fairness: a flooder in its own process ---

def flood(address, token, room_id, object_ids, seconds, burst):
    """Principal A, as hard as a few threads can: unary SetTarget (two
    threads), PushTargets streams of 100-target messages (restarted when
    ended), and Subscribe streams opened up to its limit and never read.
    Prints its counts (JSON) when done."""
    from rotsyncd import BearerToken
    ch = grpc.intercept_channel(grpc.insecure_channel(address), BearerToken(token))
    stub = pb_grpc.RotsyncServiceStub(ch)
    stop = time.monotonic() + seconds
    counts = {"unary": {}, "push": {}, "streams_opened": 0, "streams_refused": {}}
    lock = threading.Lock()

    def count(kind, code):
        name = code if isinstance(code, str) else code.name
        with lock:
            counts[kind][name] = counts[kind].get(name, 0) + 1

    def unary(k):
        i = 0
        while time.monotonic() < stop:
            i += 1
            req = pb.SetTargetRequest(room_id=room_id, object_id=object_ids[i % len(object_ids)],
                                      target=pb.Target(quaternion=q(*axis_angle_quat(
                                          (1, 0, 0), 0.001 * i))))
            count("unary", call(stub.SetTarget, req, timeout=5)[0])

    def push():
        def messages():
            m = 0
            while time.monotonic() < stop:
                m += 1
                yield pb.PushTargetsRequest(room_id=room_id, targets=[
                    pb.ObjectTarget(object_id=object_ids[i % len(object_ids)],
                                    target=pb.Target(quaternion=q(*axis_angle_quat(
                                        (0, 0, 1), 0.001 * (m + i)))))
                    for i in range(100)])
        while time.monotonic() < stop:
            # Held back, a stream's buffered messages (its flow-control
            # window) outlast the flood: cut it at the end.
            left = stop - time.monotonic() + 0.5
            code, details = call(stub.PushTargets, messages(), timeout=left)
            # A start refused by the call rate was not started (not
            # charged): told apart, so that the test's bound on calls
            # started counts only the ones that were.
            rate = code == EXHAUSTED and "--limit-rpcs-per-s" in str(details)
            count("push", "RESOURCE_EXHAUSTED (call rate)" if rate else code)

    streams = []

    def subscribe():
        for _ in range(20):  # up to the limit, and a few refusals past it
            s = stub.Subscribe(pb.SubscribeRequest(room_id=room_id))
            streams.append(s)
            try:
                next(s)  # opened (its snapshot); then never read again
                with lock:
                    counts["streams_opened"] += 1
            except grpc.RpcError as e:
                count("streams_refused", e.code())

    # One batch larger than the burst is refused by construction, however
    # fast or slow the server is (the floods below may be too slow to drain
    # the bucket on an ASan build). It is the first call, so the call rate
    # cannot be what refuses it.
    over = pb.BatchSetTargetsRequest(room_id=room_id, targets=[
        pb.ObjectTarget(object_id=object_ids[i % len(object_ids)],
                        target=pb.Target(quaternion=q(*axis_angle_quat((0, 1, 0), 0.001 * i))))
        for i in range(burst + 1)])
    code, details = call(stub.BatchSetTargets, over, timeout=10)
    counts["over_burst"] = [code if isinstance(code, str) else code.name, str(details)]

    threads = [threading.Thread(target=unary, args=(k,)) for k in range(2)]
    threads += [threading.Thread(target=push), threading.Thread(target=subscribe)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(seconds + 10)
    for s in streams:
        s.cancel()
    print(json.dumps(counts), flush=True)


class UpdateBudgetTest(AuthServerTestCase):
    """--limit-updates-per-s: what the server writes to one principal's
    streams. A's three streams of a room of 4 turning objects would take
    720 updates/s (3 x 4 x 60); its budget is 300/s. B's one stream (240/s)
    is within its own budget, at the same time."""
    RATE = 300
    FLAGS = ("--limit-updates-per-s", str(RATE), "--limit-update-burst", str(RATE))
    WATCH_S = 2.0

    def test_a_principal_over_its_budget_gets_coalesced_frames_another_every_tick(self):
        rid = self.room(tick_hz=60.0)
        ids = [self.obj(rid, f"o{i}", speed=0.3) for i in range(4)]
        # About 10 s of turning: longer than the test watches.
        self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids, axis_angle_quat((0, 1, 0), 3.0), snap=False)))
        a = self.client(self.unique("a"), role="spectator", rooms=[rid])
        b = self.client(self.unique("b"), role="spectator", rooms=[rid])
        before = self.limited("updates")
        missed_before = self.missed_ticks(rid)

        t_open = time.monotonic()
        a_readers = [FrameReader(a.Subscribe(pb.SubscribeRequest(room_id=rid)))
                     for _ in range(3)]
        b_reader = FrameReader(b.Subscribe(pb.SubscribeRequest(room_id=rid)))
        a_frames = [[] for _ in a_readers]
        b_frames = []
        t_end = time.monotonic() + self.WATCH_S
        while time.monotonic() < t_end:
            b_frames.append(b_reader.next(5))
            for r, got in zip(a_readers, a_frames):
                got.extend(drain(r))
        t_last = time.monotonic()
        for r, got in zip(a_readers, a_frames):
            got.extend(drain(r))
            self.assertTrue(got, "each of A's streams got frames")

        # B: every tick, in order, never coalesced.
        self.assertContiguous(b_frames[1:], self.missed_ticks(rid) - missed_before)
        self.assertGreater(b_frames[-1].tick - b_frames[0].tick, 60)
        # A: never more than its burst plus its rate since its first stream
        # opened (a bound noise cannot break), though it asked for more than
        # twice that; the streams lagged and were caught up.
        sent = sum(len(f.objects) + len(f.removed_object_ids) for got in a_frames for f in got)
        self.assertLessEqual(sent, self.RATE + self.RATE * (t_last - t_open))
        kinds = [f.kind for got in a_frames for f in got]
        self.assertIn(pb.FRAME_KIND_COALESCED, kinds)
        self.assertGreater(self.limited("updates"), before)

        # Nothing is lost: once the objects stop, each of A's streams ends
        # up with every object's final orientation.
        self.stub.BatchSetTargets(pb.BatchSetTargetsRequest(
            room_id=rid, targets=targets(ids, X90, snap=True)))
        for r in a_readers:
            seen = {}
            deadline = time.monotonic() + 5
            while not all(oid in seen and angle_between(seen[oid], X90) < 1e-5 for oid in ids):
                self.assertLess(time.monotonic(), deadline, f"A's stream lost the stop: {seen}")
                for o in r.next(5).objects:
                    seen[o.object_id] = qt(o.orientation)
        for r in a_readers + [b_reader]:
            r.call.cancel()


class FairnessTest(AuthServerTestCase):
    FLOOD_SECONDS = 5.0
    FLAGS = ("--limit-rpcs-per-s", "100", "--limit-rpc-burst", "100",
             "--limit-targets-per-s", "1000", "--limit-target-burst", "1000",
             "--limit-streams", "3", "--limit-stream-throttle", "1s",
             "--max-pending-commands-per-principal", "500")

    def test_a_flooder_is_limited_and_another_player_keeps_every_tick(self):
        rid = self.room(tick_hz=60.0)
        a_sub, b_sub = self.unique("flooder"), self.unique("player")
        a_ids = self.objects(rid, 50, prefix="a", owner=a_sub)
        b_obj = self.obj(rid, "b-ship", owner=b_sub)
        b = self.client(b_sub, role="player", rooms=[rid])
        before = {k: self.limited(k) for k in ("rpcs", "targets", "streams", "pending")}
        missed_before = self.missed_ticks(rid)

        reader = FrameReader(b.Subscribe(pb.SubscribeRequest(room_id=rid)))
        frames = [reader.next(5)]
        self.assertEqual(frames[0].kind, pb.FRAME_KIND_SNAPSHOT)

        t_launch = time.monotonic()
        flooder = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), "--flood", self.server.listen,
             self.token(a_sub, role="player", rooms=[rid]), rid, ",".join(a_ids),
             str(self.FLOOD_SECONDS), self.FLAGS[self.FLAGS.index("--limit-target-burst") + 1]],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            # Let the flood start (its first refusals), then watch B.
            wait_for(lambda: self.limited("rpcs") > before["rpcs"] or
                     self.limited("targets") > before["targets"], 10, "the flood to start")
            frames = [f for f in drain(reader)] or frames
            first_watched = frames[-1].tick
            latencies = []
            t_end = time.monotonic() + self.FLOOD_SECONDS - 1.5
            next_push = time.monotonic()
            n = 0
            pending = None  # (orientation, tick before the target was set)
            while time.monotonic() < t_end or pending is not None:
                if pending is None and time.monotonic() >= next_push:
                    n += 1
                    target = axis_angle_quat((0, 1, 0), 0.25 * n)
                    b.SetTarget(pb.SetTargetRequest(room_id=rid, object_id=b_obj, target=pb.Target(
                        quaternion=q(*target), snap=True)))
                    t_set = b.GetRoom(pb.GetRoomRequest(room_id=rid)).room.last_tick
                    pending = (target, t_set)
                    next_push = time.monotonic() + 0.25
                f = reader.next(5)
                frames.append(f)
                if pending is not None:
                    for o in f.objects:
                        if o.object_id == b_obj and self._same(qt(o.orientation), pending[0]):
                            latencies.append(f.tick - pending[1])
                            pending = None
                            break
                    else:
                        # Set before tick t_set + 1 ran: it lands there (a
                        # few ticks of slack for ticks the server skips).
                        self.assertLess(f.tick, pending[1] + 4,
                                        f"B's target {n} not applied by tick {f.tick}")
            out, err = flooder.communicate(timeout=self.FLOOD_SECONDS + 30)
            t_flooded = time.monotonic() - t_launch
        finally:
            if flooder.poll() is None:
                flooder.kill()
                flooder.wait(10)
        self.assertEqual(flooder.returncode, 0, err.decode()[-2000:])
        counts = json.loads(out.decode().strip().splitlines()[-1])

        # A was limited, by every mechanism it ran into.
        self.assertGreater(counts["unary"].get("RESOURCE_EXHAUSTED", 0), 0, counts)
        self.assertEqual(counts["over_burst"][0], "RESOURCE_EXHAUSTED", counts)
        self.assertIn("--limit-target-burst", counts["over_burst"][1], counts)
        # Its push stream holds one of its 3 stream slots.
        self.assertIn(counts["streams_opened"], (2, 3), counts)
        self.assertGreater(counts["streams_refused"].get("RESOURCE_EXHAUSTED", 0), 0, counts)
        # Calls started: at most the burst plus the rate over the flood's
        # whole life (a bound noise cannot break).
        started = (counts["unary"].get("OK", 0) + counts["streams_opened"] +
                   sum(n for k, n in counts["push"].items() if k != "RESOURCE_EXHAUSTED (call rate)"))
        self.assertLessEqual(started, 100 + 100 * t_flooded, counts)
        self.assertGreater(self.limited("rpcs"), before["rpcs"])
        self.assertGreater(self.limited("targets"), before["targets"])
        self.assertGreater(self.limited("streams"), before["streams"])

        # B: every tick, in order, never coalesced, over the whole flood.
        watched = [f for f in frames if f.tick >= first_watched]
        self.assertGreater(watched[-1].tick - watched[0].tick, 120, "at least 2 s watched")
        self.assertContiguous(watched, self.missed_ticks(rid) - missed_before)
        self.assertGreaterEqual(len(latencies), 5)
        self.assertLessEqual(max(latencies), 3, latencies)
        reader.call.cancel()
        sys.stderr.write(f"\n  flooder: {counts}; B's target latencies (ticks): {latencies}; "
                         f"missed ticks {self.missed_ticks(rid) - missed_before} ")

    @staticmethod
    def _same(a, b):
        from rotsyncd import angle_between
        return angle_between(a, b) < 1e-5


def drain(reader):
    """The frames a FrameReader has queued, without waiting."""
    out = []
    while not reader.frames.empty():
        out.append(reader.frames.get_nowait())
    return out


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--flood":
        address, token, room_id, ids, seconds, burst = sys.argv[2:8]
        flood(address, token, room_id, ids.split(","), float(seconds), int(burst))
    else:
        unittest.main()
