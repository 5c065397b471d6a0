"""Fixture for the service tests: a real rotsyncd process, its stubs, and
helpers (bounded waits, frame readers, metrics, quaternion maths).

Environment: ROTSYNCD (the binary), ROTSYNC_TEST_STUBS (generated Python
stubs: rotsync/v1, grpc/health/v1, grpc/reflection/v1alpha). CMake sets both.
"""
import math
import os
import queue
import re
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import urllib.request

import grpc

ROTSYNCD = os.environ.get("ROTSYNCD", "")
STUBS = os.environ.get("ROTSYNC_TEST_STUBS", "")
if not ROTSYNCD or not STUBS:
    sys.exit("set ROTSYNCD and ROTSYNC_TEST_STUBS (ctest does)")
sys.path.insert(0, STUBS)
# The generated grpc/health/v1 and grpc/reflection/v1alpha live under a
# "grpc" directory; grpc itself is a regular package, so extend its path.
grpc.__path__.append(os.path.join(STUBS, "grpc"))

from rotsync.v1 import rotsync_pb2 as pb  # noqa: E402
from rotsync.v1 import rotsync_pb2_grpc as pb_grpc  # noqa: E402
from grpc.health.v1 import health_pb2, health_pb2_grpc  # noqa: E402
from grpc.reflection.v1alpha import reflection_pb2, reflection_pb2_grpc  # noqa: E402

READY_TIMEOUT = 10.0
SERVICE_NAME = "rotsync.v1.RotsyncService"


def wait_for(condition, timeout=5.0, message="condition", interval=0.01):
    """Polls condition() until truthy; returns its value. Fails at the deadline."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {message}")
        time.sleep(interval)


class Rotsyncd:
    """One rotsyncd process on 127.0.0.1 with ephemeral ports."""

    def __init__(self, *flags, env=None):
        self.flags = list(flags)
        # Settings also come from ROTSYNC_* variables: keep the test hermetic.
        self.env = {k: v for k, v in os.environ.items() if not k.startswith("ROTSYNC_")}
        if env:
            self.env.update(env)
        self.proc = None
        self.listen = None
        self.metrics_listen = None
        self.pid = None
        self._stderr = tempfile.TemporaryFile()
        self._channels = []

    def start(self):
        args = [ROTSYNCD, "--listen", "127.0.0.1:0", "--metrics-listen", "127.0.0.1:0"]
        args += self.flags
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=self._stderr,
                                     env=self.env)
        line = self._read_line(READY_TIMEOUT)
        import json
        try:
            ready = json.loads(line)
        except ValueError:
            self.kill()
            raise AssertionError(f"rotsyncd's first line is not JSON: {line!r}\n{self.stderr()}")
        assert ready.get("event") == "ready", ready
        self.listen = ready["listen"]
        self.metrics_listen = ready["metrics_listen"]
        self.pid = ready["pid"]
        assert self.pid == self.proc.pid, (self.pid, self.proc.pid)
        assert re.fullmatch(r"127\.0\.0\.1:\d+", self.listen), self.listen
        return self

    def _read_line(self, timeout):
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        data = b""
        while b"\n" not in data:
            left = deadline - time.monotonic()
            if left <= 0:
                self.kill()
                raise AssertionError(f"rotsyncd not ready within {timeout} s\n{self.stderr()}")
            ready, _, _ = select.select([fd], [], [], left)
            if not ready:
                continue
            chunk = os.read(fd, 4096)
            if not chunk:
                code = self.proc.wait(timeout=5)
                raise AssertionError(f"rotsyncd exited ({code}) before ready\n{self.stderr()}")
            data += chunk
        return data.split(b"\n", 1)[0].decode()

    def stderr(self):
        if self._stderr.closed:
            return ""
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")

    def wait_stderr(self, text, timeout=5.0):
        """Waits (bounded) until rotsyncd's stderr contains `text`, or
        matches it when it is a compiled pattern; returns the stderr."""
        def found():
            err = self.stderr()
            hit = text.search(err) if hasattr(text, "search") else text in err
            return err if hit else None
        return wait_for(found, timeout, f"{text!r} in rotsyncd's stderr")

    def channel(self, credentials=None, token=None, target=None, wait=True, **options):
        """A new channel (its own connection). `credentials`: TLS channel
        credentials (plaintext without); `token`: every call carries
        `authorization: Bearer <token>`; `target` instead of the listen
        address (e.g. localhost:PORT to match a certificate)."""
        opts = [("grpc.use_local_subchannel_pool", 1)]
        opts += list(options.items())
        address = target or self.listen
        if credentials is None:
            ch = grpc.insecure_channel(address, options=opts)
        else:
            ch = grpc.secure_channel(address, credentials, options=opts)
        if wait:
            grpc.channel_ready_future(ch).result(timeout=10)
        self._channels.append(ch)
        if token is not None:
            ch = grpc.intercept_channel(ch, BearerToken(token))
        return ch

    def stub(self, channel=None):
        if not hasattr(self, "_stub"):
            self._default_channel = self.channel()
            self._stub = pb_grpc.RotsyncServiceStub(self._default_channel)
        if channel is None:
            return self._stub
        return pb_grpc.RotsyncServiceStub(channel)

    def metrics(self):
        """The /metrics page as {'name{labels}': value}."""
        url = f"http://{self.metrics_listen}/metrics"
        with urllib.request.urlopen(url, timeout=5) as r:
            return parse_prometheus(r.read().decode())

    def rss_kb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        raise AssertionError("no VmRSS")

    def terminate(self, timeout=10.0):
        """SIGTERM, then wait (bounded); returns the exit code."""
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"rotsyncd did not exit within {timeout} s of SIGTERM\n"
                                 f"{self.stderr()}")

    def kill(self):
        for ch in self._channels:
            ch.close()
        self._channels = []
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)
        if self.proc and self.proc.stdout:
            self.proc.stdout.close()
        self._stderr.close()


def run_rotsyncd(*flags, timeout=10.0, env=None):
    """Runs rotsyncd until it exits (for settings it must refuse), on
    127.0.0.1:0 unless `flags` say otherwise; returns the CompletedProcess
    (text). Kills it and fails if it is still running after `timeout`."""
    environment = {"PATH": "/usr/bin:/bin"}
    environment.update(env or {})
    args = [ROTSYNCD, "--listen", "127.0.0.1:0", "--metrics-listen", "127.0.0.1:0", *flags]
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=timeout,
                              env=environment)
    except subprocess.TimeoutExpired as e:
        raise AssertionError(f"rotsyncd {flags} still running after {timeout} s "
                             f"(it should have refused to start)\n{e.stderr}")


def start_outcome(*flags, timeout=10.0):
    """Starts rotsyncd (127.0.0.1:0 unless `flags` say otherwise) and returns
    (exit code, stdout, stderr) once it exits, or (None, ready line, stderr)
    once it is ready (then it is stopped at once): a refusal to start that
    does not happen fails fast instead of hanging."""
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen([ROTSYNCD, "--listen", "127.0.0.1:0", "--metrics-listen",
                                 "127.0.0.1:0", *flags], stdout=subprocess.PIPE, stderr=err,
                                env={"PATH": "/usr/bin:/bin"})
        try:
            readable, _, _ = select.select([proc.stdout], [], [], timeout)
            if not readable:
                raise AssertionError(f"rotsyncd {flags}: neither ready nor exited in {timeout} s")
            out = proc.stdout.readline().decode()
            if out:  # the ready line: it started
                assert '"ready"' in out, out
                proc.send_signal(signal.SIGTERM)
                proc.wait(timeout=10)
                code = None
            else:  # end of file: it is exiting
                code = proc.wait(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
            proc.stdout.close()
        err.seek(0)
        return code, out, err.read().decode(errors="replace")


class BearerToken(grpc.UnaryUnaryClientInterceptor, grpc.UnaryStreamClientInterceptor,
                  grpc.StreamUnaryClientInterceptor, grpc.StreamStreamClientInterceptor):
    """Adds `authorization: Bearer <token>` to every call of a channel
    (over plaintext too, which grpc's call credentials refuse). `token` may
    be a string or a function returning one (read at each call)."""

    def __init__(self, token):
        self.token = token

    def _details(self, details):
        token = self.token() if callable(self.token) else self.token
        metadata = list(details.metadata or []) + [("authorization", f"Bearer {token}")]
        return details._replace(metadata=metadata) if hasattr(details, "_replace") else \
            _CallDetails(details.method, details.timeout, metadata, details.credentials,
                         getattr(details, "wait_for_ready", None),
                         getattr(details, "compression", None))

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._details(details), request)

    def intercept_unary_stream(self, continuation, details, request):
        return continuation(self._details(details), request)

    def intercept_stream_unary(self, continuation, details, request_iterator):
        return continuation(self._details(details), request_iterator)

    def intercept_stream_stream(self, continuation, details, request_iterator):
        return continuation(self._details(details), request_iterator)


import collections  # noqa: E402

_CallDetails = collections.namedtuple(
    "_CallDetails", ("method", "timeout", "metadata", "credentials", "wait_for_ready",
                     "compression"))


class _ClientCallDetails(_CallDetails, grpc.ClientCallDetails):
    pass


_CallDetails = _ClientCallDetails


def parse_prometheus(text):
    out = {}
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        if "}" in line:
            end = line.rindex("}") + 1
            key, value = line[:end], line[end:].split()[0]
        else:
            key, value = line.split()[:2]
        out[key] = float(value)
    return out


def metric(metrics, name, **labels):
    """The value of one series (labels in any order), 0 when absent."""
    for key, value in metrics.items():
        if key == name and not labels:
            return value
        if key.startswith(name + "{"):
            got = dict(re.findall(r'(\w+)="((?:[^"\\]|\\.)*)"', key[len(name):]))
            if got == {k: str(v) for k, v in labels.items()}:
                return value
    return 0.0


class FrameReader:
    """Reads a server stream (Subscribe or Sync) on a thread into a queue."""

    def __init__(self, call):
        self.call = call
        self.frames = queue.Queue()
        self.code = None
        self.details = None
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        try:
            for response in self.call:
                self.frames.put(response.frame)
            self.code = grpc.StatusCode.OK
        except grpc.RpcError as e:
            self.code = e.code()
            self.details = e.details()
        finally:
            self.done.set()

    def next(self, timeout=5.0):
        try:
            return self.frames.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"no frame within {timeout} s (stream ended: "
                                 f"{self.code} {self.details})")

    def next_with(self, object_id, timeout=5.0):
        """The next frame that carries object_id (skipping others)."""
        deadline = time.monotonic() + timeout
        while True:
            f = self.next(max(0.01, deadline - time.monotonic()))
            if any(o.object_id == object_id for o in f.objects):
                return f

    def wait_end(self, timeout=5.0):
        if not self.done.wait(timeout):
            raise AssertionError(f"stream did not end within {timeout} s")
        return self.code, self.details


# --- quaternion maths (double precision; x, y, z, w as scipy) ---

def q(x, y, z, w):
    return pb.Quaternion(x=x, y=y, z=z, w=w)


def qt(m):
    """(x, y, z, w) of a Quaternion message."""
    return (m.x, m.y, m.z, m.w)


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qconj(a):
    return (-a[0], -a[1], -a[2], a[3])


def qnormalize(a):
    n = math.sqrt(sum(c * c for c in a))
    return tuple(c / n for c in a)


def angle_between(a, b):
    """True 3D angle between two orientations (q and -q alike), robust near 0."""
    a = qnormalize(a)
    b = qnormalize(b)
    r = qmul(qconj(a), b)
    v = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    return 2 * math.atan2(v, abs(r[3]))


def rotate(qa, v):
    p = qmul(qmul(qa, (v[0], v[1], v[2], 0.0)), qconj(qa))
    return p[:3]


def axis_angle_quat(axis, angle):
    n = math.sqrt(sum(c * c for c in axis))
    s = math.sin(angle / 2) / n
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


def ticks_to_arrive(angle, step):
    return math.ceil(angle / step)


def ts_nanos(ts):
    return ts.seconds * 1_000_000_000 + ts.nanos


class ServerTestCase(unittest.TestCase):
    """A test class sharing one rotsyncd (FLAGS) for its tests."""

    # A deep per-stream queue: on a loaded test machine the Python reader may
    # lag a few ticks; that must not turn into coalesced frames here (the
    # slow-subscriber test covers those with the default depth).
    # An empty frame every tick (not the default heartbeat): these tests read
    # tick by tick; IdleFramesTest checks the default.
    BASE_FLAGS = ("--max-queued-frames", "64", "--idle-frame-interval-ms", "0")
    FLAGS = ()
    _counter = 0

    @classmethod
    def setUpClass(cls):
        cls.server = Rotsyncd(*cls.BASE_FLAGS, *cls.FLAGS).start()
        cls.stub = cls.server.stub()

    @classmethod
    def tearDownClass(cls):
        cls.server.kill()

    def unique(self, prefix="r"):
        ServerTestCase._counter += 1
        return f"{prefix}{ServerTestCase._counter}"

    def room(self, tick_hz=60.0):
        rid = self.unique("room")
        self.stub.CreateRoom(pb.CreateRoomRequest(room_id=rid, tick_hz=tick_hz))
        return rid

    def obj(self, room_id, object_id=None, speed=1.0, orientation=None, position=None,
            owner=""):
        oid = object_id or self.unique("obj")
        req = pb.CreateObjectRequest(room_id=room_id, object_id=oid, max_speed_rad_per_s=speed,
                                     owner=owner)
        if orientation is not None:
            req.orientation.CopyFrom(q(*orientation))
        if position is not None:
            req.position.CopyFrom(pb.Vector3(x=position[0], y=position[1], z=position[2]))
        self.stub.CreateObject(req)
        return oid

    def get(self, room_id, object_id):
        return self.stub.GetObject(pb.GetObjectRequest(room_id=room_id,
                                                       object_id=object_id)).object

    def wait_ticks(self, room_id, n=2, timeout=5.0):
        """Waits until the room has run n more ticks; returns its last tick."""
        start = self.stub.GetRoom(pb.GetRoomRequest(room_id=room_id)).room.last_tick
        return wait_for(lambda: (lambda t: t if t >= start + n else 0)(
            self.stub.GetRoom(pb.GetRoomRequest(room_id=room_id)).room.last_tick),
            timeout, f"{n} ticks of {room_id}")

    def missed_ticks(self, room_id):
        return self.stub.GetRoom(pb.GetRoomRequest(room_id=room_id)).room.missed_ticks

    def assertContiguous(self, frames, allowed_gaps=0):
        """Ticks of consecutive frames differ by 1, but for allowed_gaps
        ticks the server reported as missed; every frame a DELTA."""
        skipped = 0
        for a, b in zip(frames, frames[1:]):
            self.assertEqual(b.kind, pb.FRAME_KIND_DELTA, f"frame at tick {b.tick}")
            self.assertGreater(b.tick, a.tick)
            skipped += b.tick - a.tick - 1
        self.assertLessEqual(skipped, allowed_gaps,
                             f"ticks {[f.tick for f in frames]}, missed {allowed_gaps}")

    def assertRpcError(self, code, fn, *args, contains=(), **kwargs):
        with self.assertRaises(grpc.RpcError) as cm:
            fn(*args, **kwargs)
        e = cm.exception
        self.assertEqual(e.code(), code, e.details())
        for text in contains:
            self.assertIn(text, e.details())
        return e.details()

    def assertSameRotation(self, a, b, tol=1e-6, msg=None):
        ang = angle_between(a, b)
        self.assertLess(ang, tol, msg or f"{a} vs {b}: {ang} rad apart")

    def subscribe(self, room_id, object_ids=(), euler_sequence="", stub=None):
        call = (stub or self.stub).Subscribe(pb.SubscribeRequest(
            room_id=room_id, object_ids=list(object_ids), euler_sequence=euler_sequence))
        return FrameReader(call)
