"""A small raw HTTP/2 client for attacking rotsyncd from the outside: frames
written by hand (RFC 9113, section 4 and 6), header blocks by hpack (Debian's
python3-hpack), so that it can do what a well-behaved HTTP/2 library refuses
to: open streams past the peer's SETTINGS_MAX_CONCURRENT_STREAMS, flood
PINGs, reset streams as fast as it opens them, send a preface byte by byte.

A reader thread parses the server's frames into a list (and answers its
SETTINGS and PINGs unless told not to) and notes when the connection closes.
Everything goes to loopback.
"""
import socket
import struct
import threading
import time

import hpack

PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"

# Frame types (RFC 9113, section 6).
DATA, HEADERS, PRIORITY, RST_STREAM, SETTINGS, PUSH_PROMISE, PING, GOAWAY, \
    WINDOW_UPDATE, CONTINUATION = range(10)
TYPE_NAMES = {DATA: "DATA", HEADERS: "HEADERS", PRIORITY: "PRIORITY", RST_STREAM: "RST_STREAM",
              SETTINGS: "SETTINGS", PUSH_PROMISE: "PUSH_PROMISE", PING: "PING",
              GOAWAY: "GOAWAY", WINDOW_UPDATE: "WINDOW_UPDATE", CONTINUATION: "CONTINUATION"}

# Flags.
END_STREAM = 0x1
ACK = 0x1
END_HEADERS = 0x4

# Error codes (RFC 9113, section 7).
NO_ERROR = 0x0
PROTOCOL_ERROR = 0x1
INTERNAL_ERROR = 0x2
FLOW_CONTROL_ERROR = 0x3
REFUSED_STREAM = 0x7
CANCEL = 0x8
ENHANCE_YOUR_CALM = 0xB
ERROR_NAMES = {0x0: "NO_ERROR", 0x1: "PROTOCOL_ERROR", 0x2: "INTERNAL_ERROR",
               0x3: "FLOW_CONTROL_ERROR", 0x4: "SETTINGS_TIMEOUT", 0x5: "STREAM_CLOSED",
               0x6: "FRAME_SIZE_ERROR", 0x7: "REFUSED_STREAM", 0x8: "CANCEL",
               0x9: "COMPRESSION_ERROR", 0xA: "CONNECT_ERROR", 0xB: "ENHANCE_YOUR_CALM",
               0xC: "INADEQUATE_SECURITY", 0xD: "HTTP_1_1_REQUIRED"}

# Settings (RFC 9113, section 6.5.2).
SETTINGS_HEADER_TABLE_SIZE = 0x1
SETTINGS_ENABLE_PUSH = 0x2
SETTINGS_MAX_CONCURRENT_STREAMS = 0x3
SETTINGS_INITIAL_WINDOW_SIZE = 0x4
SETTINGS_MAX_FRAME_SIZE = 0x5
SETTINGS_MAX_HEADER_LIST_SIZE = 0x6


def error_name(code):
    return ERROR_NAMES.get(code, hex(code))


def frame(ftype, flags, stream_id, payload=b""):
    """One frame's bytes: 24-bit length, type, flags, 31-bit stream id, payload."""
    n = len(payload)
    return struct.pack(">BHBBI", n >> 16, n & 0xFFFF, ftype, flags, stream_id & 0x7FFFFFFF) + \
        payload


def settings_frame(settings=(), ack=False):
    payload = b"".join(struct.pack(">HI", k, v) for k, v in settings)
    return frame(SETTINGS, ACK if ack else 0, 0, payload)


def ping_frame(opaque=b"\0" * 8, ack=False):
    assert len(opaque) == 8
    return frame(PING, ACK if ack else 0, 0, opaque)


def rst_stream_frame(stream_id, code=CANCEL):
    return frame(RST_STREAM, 0, stream_id, struct.pack(">I", code))


def window_update_frame(stream_id, increment):
    return frame(WINDOW_UPDATE, 0, stream_id, struct.pack(">I", increment))


def grpc_message(payload):
    """A gRPC length-prefixed message (uncompressed)."""
    return b"\0" + struct.pack(">I", len(payload)) + payload


class Frame:
    __slots__ = ("type", "flags", "stream_id", "payload", "time", "headers")

    def __init__(self, ftype, flags, stream_id, payload, t):
        self.type = ftype
        self.flags = flags
        self.stream_id = stream_id
        self.payload = payload
        self.time = t
        self.headers = None  # decoded header list, for HEADERS

    @property
    def error_code(self):
        """RST_STREAM's or GOAWAY's error code."""
        if self.type == RST_STREAM:
            return struct.unpack(">I", self.payload[:4])[0]
        if self.type == GOAWAY:
            return struct.unpack(">I", self.payload[4:8])[0]
        return None

    @property
    def last_stream_id(self):
        assert self.type == GOAWAY
        return struct.unpack(">I", self.payload[:4])[0] & 0x7FFFFFFF

    @property
    def debug_data(self):
        assert self.type == GOAWAY
        return self.payload[8:]

    def settings(self):
        assert self.type == SETTINGS
        return {k: v for k, v in (struct.unpack(">HI", self.payload[i:i + 6])
                                  for i in range(0, len(self.payload), 6))}

    def __repr__(self):
        extra = ""
        if self.type in (RST_STREAM, GOAWAY):
            extra = f" {error_name(self.error_code)}"
        if self.type == GOAWAY:
            extra += f" last={self.last_stream_id} {self.debug_data!r}"
        if self.headers is not None:
            extra = f" {self.headers}"
        return f"<{TYPE_NAMES.get(self.type, self.type)} flags={self.flags:#x} " \
               f"stream={self.stream_id}{extra}>"


class RawH2:
    """One TCP connection to `address` ("127.0.0.1:PORT") speaking HTTP/2
    by hand. `auto_ack`: answer the server's SETTINGS and PINGs (as any
    client must); `auto_window`: give back the flow-control window of DATA
    received (connection and stream)."""

    def __init__(self, address, auto_ack=True, auto_window=True, timeout=10.0):
        host, port = address.rsplit(":", 1)
        assert host in ("127.0.0.1", "localhost"), address  # loopback only
        self.address = address
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.auto_ack = auto_ack
        self.auto_window = auto_window
        self.frames = []
        self.closed_at = None  # monotonic time the server closed the connection
        self.close_reason = None
        self.opened_at = time.monotonic()
        self._cond = threading.Condition()
        self._send_lock = threading.Lock()
        self._decoder = hpack.Decoder()
        self._encoder = hpack.Encoder()
        self._next_stream = 1
        self._header_block = None  # (first frame, bytes) while CONTINUATIONs come
        # Nothing is answered before the client's preface is out (an early
        # SETTINGS ACK would be a protocol error); SETTINGS received before
        # it are answered by handshake().
        self._preface_sent = False
        self._unacked_settings = 0
        self._barriers = 0
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    # --- sending ---

    def send(self, data):
        """Sends raw bytes; False if the connection is gone."""
        try:
            with self._send_lock:
                self.sock.sendall(data)
            return True
        except OSError:
            return False

    def handshake(self, settings=()):
        """The client preface and a SETTINGS frame (then the ACKs of the
        server's SETTINGS received so far, when auto_ack)."""
        with self._cond:
            ok = self.send(PREFACE + settings_frame(settings))
            self._preface_sent = True
            if self.auto_ack:
                for _ in range(self._unacked_settings):
                    ok = ok and self.send(settings_frame(ack=True))
            self._unacked_settings = 0
        return ok

    def ping(self, opaque=b"\0" * 8):
        return self.send(ping_frame(opaque))

    def new_stream_id(self):
        sid = self._next_stream
        self._next_stream += 2
        return sid

    def headers_block(self, path, extra=(), authority=None):
        """A request's header block (HPACK), as gRPC clients send it."""
        headers = [(":method", "POST"), (":scheme", "http"), (":path", path),
                   (":authority", authority or self.address),
                   ("content-type", "application/grpc"), ("te", "trailers")]
        headers += list(extra)
        return self._encoder.encode(headers)

    def headers_frame(self, stream_id, path, extra=(), end_stream=False):
        flags = END_HEADERS | (END_STREAM if end_stream else 0)
        return frame(HEADERS, flags, stream_id, self.headers_block(path, extra))

    def open_stream(self, path, extra=(), message=None):
        """HEADERS for `path` on a new stream; with `message` (serialised
        protobuf) one DATA frame carrying it and END_STREAM. Returns the id."""
        sid = self.new_stream_id()
        data = self.headers_frame(sid, path, extra)
        if message is not None:
            data += frame(DATA, END_STREAM, sid, grpc_message(message))
        self.send(data)
        return sid

    def reset(self, stream_id, code=CANCEL):
        return self.send(rst_stream_frame(stream_id, code))

    def close(self):
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()

    # --- receiving ---

    def _read(self):
        buf = b""
        try:
            while True:
                try:
                    chunk = self.sock.recv(65536)
                except socket.timeout:
                    continue
                if not chunk:
                    self._closed("EOF")
                    return
                buf += chunk
                while len(buf) >= 9:
                    hi, lo, ftype, flags, sid = struct.unpack(">BHBBI", buf[:9])
                    n = (hi << 16) | lo
                    if len(buf) < 9 + n:
                        break
                    payload, buf = buf[9:9 + n], buf[9 + n:]
                    self._on_frame(Frame(ftype, flags, sid & 0x7FFFFFFF, payload,
                                         time.monotonic()))
        except OSError as e:
            self._closed(f"{type(e).__name__}: {e}")

    def _closed(self, reason):
        with self._cond:
            if self.closed_at is None:
                self.closed_at = time.monotonic()
                self.close_reason = reason
            self._cond.notify_all()

    def _on_frame(self, f):
        if f.type in (HEADERS, CONTINUATION):
            # The decoder's table depends on every block, in order.
            block = f.payload
            if f.type == HEADERS:
                pad = 0
                if f.flags & 0x8:  # PADDED
                    pad = block[0]
                    block = block[1:]
                if f.flags & 0x20:  # PRIORITY
                    block = block[5:]
                if pad:
                    block = block[:-pad]
                self._header_block = (f, block)
            else:
                first, so_far = self._header_block
                self._header_block = (first, so_far + block)
            if f.flags & END_HEADERS:
                first, whole = self._header_block
                self._header_block = None
                first.headers = [(k.decode() if isinstance(k, bytes) else k,
                                  v.decode() if isinstance(v, bytes) else v)
                                 for k, v in self._decoder.decode(whole, raw=True)]
        with self._cond:
            if self.auto_ack and f.type == SETTINGS and not f.flags & ACK:
                if self._preface_sent:
                    self.send(settings_frame(ack=True))
                else:
                    self._unacked_settings += 1
            if self.auto_ack and self._preface_sent and f.type == PING and not f.flags & ACK:
                self.send(ping_frame(f.payload, ack=True))
            if self.auto_window and f.type == DATA and f.payload:
                self.send(window_update_frame(0, len(f.payload)) +
                          window_update_frame(f.stream_id, len(f.payload)))
            self.frames.append(f)
            self._cond.notify_all()

    def wait(self, predicate, timeout, message="condition"):
        """Waits (bounded) until predicate(self) is truthy; returns its value.
        Fails at the deadline."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                value = predicate(self)
                if value:
                    return value
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"timed out after {timeout} s waiting for {message}; "
                                         f"frames {self.summary()}, closed "
                                         f"{self.close_reason}")
                self._cond.wait(left)

    def find(self, ftype, flags_set=0, stream_id=None):
        """Frames received of a type (with these flags, on this stream)."""
        with self._cond:
            return [f for f in self.frames if f.type == ftype and
                    (f.flags & flags_set) == flags_set and
                    (stream_id is None or f.stream_id == stream_id)]

    def wait_frame(self, ftype, timeout, flags_set=0, stream_id=None):
        """The first frame of a type (and flags, stream) received; waits for it."""
        return self.wait(lambda c: c.find(ftype, flags_set, stream_id), timeout,
                         f"a {TYPE_NAMES.get(ftype, ftype)} frame")[0]

    def messages(self, stream_id):
        """The gRPC messages (payload bytes) received on a stream so far."""
        data = b"".join(f.payload for f in self.find(DATA, stream_id=stream_id))
        out = []
        i = 0
        while i + 5 <= len(data):
            n = struct.unpack(">I", data[i + 1:i + 5])[0]
            if i + 5 + n > len(data):
                break
            out.append(data[i + 5:i + 5 + n])
            i += 5 + n
        return out

    def barrier(self, timeout=10.0):
        """Sends a PING and waits for its ACK: the server has processed
        every frame sent before it. (A PING without data may count as a
        strike against the client; see --min-ping-interval.)"""
        self._barriers += 1
        opaque = b"barr" + struct.pack(">I", self._barriers)
        self.ping(opaque)
        self.wait(lambda c: c.closed_at or [f for f in c.find(PING, ACK) if f.payload == opaque],
                  timeout, "the PING barrier's ACK")
        return self.closed_at is None

    def wait_closed(self, timeout):
        """Waits until the server closes the connection; returns when (monotonic)."""
        return self.wait(lambda c: c.closed_at, timeout, "the server to close the connection")

    def goaway(self):
        """The first GOAWAY received, or None."""
        g = self.find(GOAWAY)
        return g[0] if g else None

    def server_settings(self, timeout=5.0):
        """The server's first (non-ACK) SETTINGS, as {id: value}."""
        return self.wait(lambda c: [f for f in c.find(SETTINGS) if not f.flags & ACK],
                         timeout, "the server's SETTINGS")[0].settings()

    def summary(self, limit=20):
        with self._cond:
            counts = {}
            for f in self.frames:
                counts[TYPE_NAMES.get(f.type, f.type)] = \
                    counts.get(TYPE_NAMES.get(f.type, f.type), 0) + 1
            return f"{counts} first {self.frames[:limit]}"
