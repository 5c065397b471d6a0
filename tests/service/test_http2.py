"""HTTP/2 and connection protections (docs/SECURITY.md, "HTTP/2 and
connections"), attacked with raw HTTP/2 (raw_http2.py) from outside.

Each class runs one rotsyncd (with --auth-keys) with one protection set
small, and every test runs its attack while a normal subscriber, on its own
connection, watches a 60 Hz room: it must keep every tick (contiguous DELTA
frames, no COALESCED one, but for ticks the server reports as missed) and
still be receiving after the attack.

* ping flood (--min-ping-interval, --max-ping-strikes): GOAWAY
  ENHANCE_YOUR_CALM and the connection closed; spaced pings are no strikes.
* stream-open flood (--max-concurrent-streams): SETTINGS advertise the
  limit; streams past it are refused; a rapid-reset flood (HEADERS then
  RST_STREAM, thousands) leaves the server up and the subscriber whole.
* slow-loris (--handshake-timeout): connections that never finish their
  preface are closed in bounded time; a normal client still connects.
* oversized metadata (--max-header-bytes): refused, the server stays up.
* --max-connection-idle: an idle connection gets GOAWAY; an open stream
  keeps its connection.

What gRPC 1.51 (Debian's) does where it differs from the documentation is
an expected failure here, with what it does instead.
"""
import sys
import threading
import time
import unittest

import grpc

import raw_http2 as h
from rotsyncd import FrameReader, metric, pb, wait_for
from test_limits import AuthServerTestCase, call

OK = grpc.StatusCode.OK
SUBSCRIBE = "/rotsync.v1.RotsyncService/Subscribe"
GET_ROOM = "/rotsync.v1.RotsyncService/GetRoom"


def note(text):
    """What the server did, for the report (visible with -v)."""
    sys.stderr.write(f"\n  [{text}] ")


class Http2TestCase(AuthServerTestCase):
    def setUp(self):
        self.rid = self.room(tick_hz=60.0)
        self.missed_before = self.missed_ticks(self.rid)
        self.watcher = FrameReader(self.client("watcher").Subscribe(
            pb.SubscribeRequest(room_id=self.rid)))
        first = self.watcher.next(5)
        self.assertEqual(first.kind, pb.FRAME_KIND_SNAPSHOT)
        self.raws = []

    def tearDown(self):
        self.watcher.call.cancel()
        for c in self.raws:
            c.close()

    def raw(self, handshake=True, **kw):
        c = h.RawH2(self.server.listen, **kw)
        self.raws.append(c)
        if handshake:
            c.handshake()
            # Our SETTINGS acknowledged: the server has read our preface;
            # the server's SETTINGS answered (auto_ack) before we go on.
            c.wait(lambda c: c.find(h.SETTINGS, h.ACK), 5, "the server's SETTINGS ACK")
            c.server_settings()
        return c

    def assertWatcherUnaffected(self, min_span=0):
        """Every tick since the watcher's snapshot (taken before the attack),
        and one more after now (after it)."""
        frames = []
        while not self.watcher.frames.empty():
            frames.append(self.watcher.frames.get_nowait())
        frames.append(self.watcher.next(5))  # still receiving
        self.assertFalse(self.watcher.done.is_set(),
                         f"{self.watcher.code} {self.watcher.details}")
        self.assertGreaterEqual(frames[-1].tick - frames[0].tick, min_span)
        self.assertContiguous(frames, self.missed_ticks(self.rid) - self.missed_before)

    def assertServing(self):
        """The server is up and a new connection gets served."""
        self.assertIsNone(self.server.proc.poll(), self.server.stderr()[-2000:])
        fresh = self.client(self.unique("fresh"))
        self.assertEqual(fresh.GetRoom(pb.GetRoomRequest(room_id=self.rid),
                                       timeout=10).room.room_id, self.rid)


class PingFloodTest(Http2TestCase):
    STRIKES = 2
    FLAGS = ("--min-ping-interval", "1s", "--max-ping-strikes", str(STRIKES))

    def assertCalmGoaway(self, c):
        g = c.goaway()
        self.assertIsNotNone(g, c.summary())
        self.assertEqual(h.error_name(g.error_code), "ENHANCE_YOUR_CALM")
        return g

    def test_ping_flood_gets_goaway_enhance_your_calm(self):
        c = self.raw()
        t0 = time.monotonic()
        sent = 0
        # Back to back, ten a write, until the server closes (bounded).
        while c.closed_at is None and sent < 5000 and time.monotonic() < t0 + 5:
            if not c.send(b"".join(h.ping_frame((sent + k).to_bytes(8, "big"))
                                   for k in range(10))):
                break
            sent += 10
        closed = c.wait_closed(5)
        g = self.assertCalmGoaway(c)
        self.assertEqual(g.debug_data, b"too_many_pings")
        self.assertLess(closed - t0, 5)
        note(f"ping flood: {sent} PINGs sent, {len(c.find(h.PING, h.ACK))} ACKed, then {g}, "
             f"closed after {closed - t0:.3f} s")
        self.assertWatcherUnaffected()
        self.assertServing()

    def test_strikes_are_pings_closer_than_the_interval(self):
        c = self.raw()
        # One at a time, each ACKed: the first is free, then STRIKES strikes
        # are tolerated. (A slow machine can only make pings farther apart,
        # i.e. fewer strikes: the GOAWAY may come later, never sooner.)
        for i in range(self.STRIKES + 1):
            self.assertTrue(c.barrier(), f"closed at ping {i + 1}: {c.summary()}")
        self.assertIsNone(c.goaway())
        for i in range(self.STRIKES + 1, 30):
            if not c.barrier():
                break
        c.wait_closed(5)
        self.assertCalmGoaway(c)
        note(f"GOAWAY ENHANCE_YOUR_CALM at ping {i + 1} (--max-ping-strikes {self.STRIKES})")
        self.assertWatcherUnaffected()

    def test_pings_spaced_by_the_interval_are_no_strikes(self):
        c = self.raw()
        for i in range(self.STRIKES + 2):  # enough strikes for a GOAWAY, were they strikes
            if i:
                time.sleep(1.2)  # the stimulus: pings 1.2 s apart (> --min-ping-interval)
            self.assertTrue(c.barrier(), f"closed at ping {i + 1}: {c.summary()}")
        # A SETTINGS round trip (no strike): a GOAWAY for the last ping
        # would have been written before its ACK.
        n = len(c.find(h.SETTINGS, h.ACK))
        c.send(h.settings_frame())
        c.wait(lambda c: len(c.find(h.SETTINGS, h.ACK)) > n, 5, "SETTINGS ACK")
        self.assertIsNone(c.goaway(), c.summary())
        self.assertIsNone(c.closed_at)
        self.assertWatcherUnaffected()


class StreamFloodTest(Http2TestCase):
    LIMIT = 10
    FLAGS = ("--max-concurrent-streams", str(LIMIT))

    def test_settings_advertise_the_limit(self):
        c = self.raw()
        self.assertEqual(c.server_settings()[h.SETTINGS_MAX_CONCURRENT_STREAMS], self.LIMIT)

    def open_past_the_limit(self, c, extra=10):
        """LIMIT streams (HEADERS, never ending), a barrier, then `extra`
        more; returns (the first LIMIT ids, the others)."""
        first = [c.open_stream(SUBSCRIBE) for _ in range(self.LIMIT)]
        self.assertTrue(c.barrier(), f"closed within the limit: {c.summary()}")
        self.assertEqual(c.find(h.RST_STREAM), [])
        more = [c.open_stream(SUBSCRIBE) for _ in range(extra)]
        return first, more

    def refused(self, c, ids):
        """RST_STREAMs on `ids`, or the connection closed."""
        return c.closed_at or [f for f in c.find(h.RST_STREAM) if f.stream_id in ids]

    def test_streams_past_the_limit_are_refused(self):
        c = self.raw()
        first, more = self.open_past_the_limit(c)
        c.wait(lambda c: self.refused(c, more), 5, "the streams past the limit refused")
        rst = [f for f in c.find(h.RST_STREAM) if f.stream_id in more]
        # Nothing of the streams past the limit was served.
        self.assertEqual([f for f in c.find(h.HEADERS) if f.stream_id in more
                          and f.headers and ("grpc-status", "0") in f.headers], [])
        trailers = [f.headers for f in c.find(h.HEADERS) if f.stream_id in first]
        note(f"streams past --max-concurrent-streams: RST_STREAM "
             f"{sorted({h.error_name(f.error_code) for f in rst})} on them; connection "
             f"{'closed (' + c.close_reason + ')' if c.closed_at else 'open'}, GOAWAY "
             f"{c.goaway()}; the {self.LIMIT} open streams got {trailers[:1]} x{len(trailers)}")
        self.assertWatcherUnaffected()
        self.assertServing()

    # DOC MISMATCH / gRPC 1.51: docs/SECURITY.md says streams past
    # --max-concurrent-streams "are refused with REFUSED_STREAM" (RFC 9113
    # 5.1.2: a stream error, PROTOCOL_ERROR or REFUSED_STREAM). gRPC 1.51
    # treats the 11th HEADERS as a connection error instead: it ends the 10
    # open streams with grpc-status 14 "Failed parsing HTTP/2" (+ RST_STREAM
    # NO_ERROR) and closes the TCP connection without a GOAWAY. No stream is
    # refused alone.
    @unittest.expectedFailure
    def test_streams_past_the_limit_get_refused_stream_and_the_others_live_on(self):
        c = self.raw()
        first, more = self.open_past_the_limit(c, extra=1)
        rst = c.wait(lambda c: self.refused(c, more), 5, "the 11th stream refused")
        self.assertIsNone(c.closed_at, f"the connection was closed: {c.summary()}")
        self.assertEqual(h.error_name(rst[0].error_code), "REFUSED_STREAM")
        self.assertTrue(c.barrier())
        self.assertEqual([f for f in c.find(h.HEADERS) if f.stream_id in first], [])

    # SERVER BUG (gRPC 1.51): the limit holds only once the client has ACKed
    # the server's SETTINGS (chttp2 checks the *acked* value; until then the
    # RFC default, unlimited, applies), and there is no SETTINGS timeout. A
    # client that never ACKs opens as many streams as it likes on one
    # connection: 20,000 HEADERS-only streams here grew rotsyncd's RSS from
    # 19 MB to 256 MB, and real Subscribe calls on streams past the 10th
    # were served. RFC 9113 6.5.3 lets the server close such a connection
    # (SETTINGS_TIMEOUT); rotsyncd does neither.
    @unittest.expectedFailure
    def test_the_limit_holds_for_a_client_that_never_acks_settings(self):
        c = self.raw(handshake=False, auto_ack=False)
        c.handshake()
        c.server_settings()
        ids = [c.open_stream(SUBSCRIBE) for _ in range(3 * self.LIMIT)]
        c.barrier()  # the server has read every HEADERS
        c.wait(lambda c: self.refused(c, ids[self.LIMIT:]), 2,
               "streams past the limit refused, or the connection closed")

    def test_rapid_reset_flood(self):
        """HEADERS (a whole Subscribe call, with a token) then RST_STREAM at
        once, thousands of times on one connection."""
        c = self.raw()
        token = self.token(self.unique("attacker"))
        message = pb.SubscribeRequest(room_id=self.rid).SerializeToString()
        before = {k: metric(self.server.metrics(), "rotsync_rate_limited_total", limit=k)
                  for k in ("rpcs", "streams")}
        cpu_before = self.cpu_seconds()
        n = 10000
        t0 = time.monotonic()
        batch = []
        for i in range(n):
            sid = c.new_stream_id()
            batch.append(c.headers_frame(sid, SUBSCRIBE,
                                         extra=[("authorization", f"Bearer {token}")]))
            batch.append(h.frame(h.DATA, h.END_STREAM, sid, h.grpc_message(message)))
            batch.append(h.rst_stream_frame(sid, h.CANCEL))
            if len(batch) >= 300 or i == n - 1:
                if not c.send(b"".join(batch)) or time.monotonic() > t0 + 20:
                    break
                batch = []
        sent = i + 1
        t_sent = time.monotonic() - t0
        alive = c.barrier(timeout=60)
        t_done = time.monotonic() - t0
        cpu = self.cpu_seconds() - cpu_before
        after = {k: metric(self.server.metrics(), "rotsync_rate_limited_total", limit=k)
                 for k in ("rpcs", "streams")}
        note(f"rapid reset: {sent} HEADERS+DATA+RST_STREAM in {t_sent:.2f} s, all processed "
             f"after {t_done:.2f} s, server CPU {cpu:.2f} s; connection "
             f"{'open' if alive else 'closed: ' + str(c.close_reason)}, GOAWAY {c.goaway()}; "
             f"the attacker's calls refused: rpcs +{after['rpcs'] - before['rpcs']:.0f}, "
             f"streams +{after['streams'] - before['streams']:.0f}")
        self.assertWatcherUnaffected()
        self.assertServing()
        # The reset calls hold no stream slot for long: only the watcher's
        # stream stays open (the attacker's are all cancelled).
        wait_for(lambda: metric(self.server.metrics(), "rotsync_open_streams",
                                kind="subscribe") == 1, 10, "the reset streams to close")

    def cpu_seconds(self):
        with open(f"/proc/{self.server.pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / 100.0  # utime + stime, USER_HZ 100


class SlowLorisTest(Http2TestCase):
    FLAGS = ("--handshake-timeout", "1s")

    def test_slow_loris_connections_are_closed(self):
        good = self.raw()  # a finished handshake: not subject to the timeout
        silent = [self.raw(handshake=False, auto_ack=False) for _ in range(3)]
        trickling = [self.raw(handshake=False, auto_ack=False) for _ in range(3)]
        stop = threading.Event()

        def trickle(c):
            for b in h.PREFACE:  # bounded: 24 bytes, one every 0.2 s
                if stop.wait(0.2) or c.closed_at is not None or not c.send(bytes([b])):
                    return

        threads = [threading.Thread(target=trickle, args=(c,), daemon=True) for c in trickling]
        for t in threads:
            t.start()
        try:
            # While they hang on: a normal client connects and is served.
            self.assertServing()
            for c in silent + trickling:
                closed = c.wait_closed(10)
                held = closed - c.opened_at
                # Closed by the timeout: not before it (much), in bounded time.
                self.assertGreater(held, 0.5, c.summary())
                self.assertLess(held, 1 + 5, c.summary())
        finally:
            stop.set()
            for t in threads:
                t.join(5)
        held = [round(c.closed_at - c.opened_at, 2) for c in silent + trickling]
        note(f"slow-loris: closed after {held} s; GOAWAY {silent[0].goaway()}")
        # The finished one outlived them all.
        self.assertTrue(good.barrier(), good.summary())
        self.assertIsNone(good.goaway())
        self.assertWatcherUnaffected()
        self.assertServing()


class OversizedMetadataTest(Http2TestCase):
    FLAGS = ("--max-header-bytes", "4096")

    def test_oversized_metadata_is_refused(self):
        big = self.client(self.unique("big"))
        code, details = call(big.GetRoom, pb.GetRoomRequest(room_id=self.rid),
                             metadata=[("x-padding", "a" * 8000)], timeout=10)
        self.assertEqual(code, grpc.StatusCode.RESOURCE_EXHAUSTED, details)
        note(f"oversized metadata (grpcio): {code.name} {details!r}")
        # Well under the limit is fine (the limit is the flag's, 4 KiB).
        code, _ = call(self.client(self.unique("small")).GetRoom,
                       pb.GetRoomRequest(room_id=self.rid),
                       metadata=[("x-padding", "a" * 1000)], timeout=10)
        self.assertEqual(code, OK)

        # Raw: one HEADERS block of 20 kB.
        c = self.raw()
        sid = c.open_stream(GET_ROOM, extra=[("x-padding", "a" * 20000)],
                            message=pb.GetRoomRequest(room_id=self.rid).SerializeToString())
        trailers = c.wait(lambda c: [f for f in c.find(h.HEADERS, stream_id=sid)
                                     if f.flags & h.END_STREAM], 5, "the call's trailers")
        status = dict(trailers[0].headers).get("grpc-status")
        self.assertEqual(status, str(grpc.StatusCode.RESOURCE_EXHAUSTED.value[0]))
        note(f"oversized metadata (raw): trailers {trailers[0].headers}; then "
             f"{c.summary()} closed: {c.close_reason}")
        self.assertWatcherUnaffected()
        self.assertServing()

    # SERVER BUG (gRPC 1.51): a call over --max-header-bytes brings down its
    # whole connection: the server ends every other stream on it with the
    # oversized call's status (RESOURCE_EXHAUSTED "received initial metadata
    # size exceeds limit") and closes the connection. A client's own
    # Subscribe dies with a status that is not its own, and its next call
    # may fail UNAVAILABLE "Socket closed".
    @unittest.expectedFailure
    def test_an_oversized_call_ends_only_itself(self):
        stub = self.client(self.unique("mixed"))
        mine = FrameReader(stub.Subscribe(pb.SubscribeRequest(room_id=self.rid)))
        mine.next(5)
        code, _ = call(stub.GetRoom, pb.GetRoomRequest(room_id=self.rid),
                       metadata=[("x-padding", "a" * 8000)], timeout=10)
        self.assertEqual(code, grpc.StatusCode.RESOURCE_EXHAUSTED)
        try:
            # Its Subscribe on the same connection goes on.
            deadline = time.monotonic() + 1
            while time.monotonic() < deadline:
                mine.next(2)
            self.assertFalse(mine.done.is_set(), f"{mine.code} {mine.details}")
        finally:
            mine.call.cancel()


class IdleConnectionTest(Http2TestCase):
    FLAGS = ("--max-connection-idle", "1s")

    def test_an_idle_connection_gets_goaway(self):
        c = self.raw()
        g = c.wait_frame(h.GOAWAY, 10)
        idle = g.time - c.opened_at
        self.assertGreater(idle, 0.5)
        self.assertLess(idle, 1 + 5)
        c.wait_closed(5)
        note(f"idle: {g} after {idle:.2f} s, then closed")
        self.assertWatcherUnaffected()

    def test_an_open_stream_keeps_its_connection(self):
        c = self.raw()
        token = self.token(self.unique("raw-watcher"))
        sid = c.open_stream(SUBSCRIBE, extra=[("authorization", f"Bearer {token}")],
                            message=pb.SubscribeRequest(room_id=self.rid).SerializeToString())

        def ticks(c):
            msgs = c.messages(sid)
            return [pb.SubscribeResponse.FromString(m).frame.tick for m in msgs]

        first = c.wait(lambda c: ticks(c), 5, "the raw subscriber's first frame")[0]
        # Three times the idle limit, counted in the room's ticks.
        c.wait(lambda c: c.closed_at or ticks(c)[-1] >= first + 180, 15, "180 ticks")
        self.assertIsNone(c.goaway(), c.summary())
        self.assertIsNone(c.closed_at)
        # The stream ends: the connection is idle, and goes.
        c.reset(sid)
        t_reset = time.monotonic()
        g = c.wait_frame(h.GOAWAY, 10)
        self.assertLess(g.time - t_reset, 1 + 5)
        self.assertWatcherUnaffected(min_span=180)


if __name__ == "__main__":
    unittest.main()
