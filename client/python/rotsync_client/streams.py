"""The three streams: Subscription (frames), TargetPusher (targets in),
SyncStream (both on one bidirectional stream).

Each is a context manager and bounded by its caller: leaving the `with`
block (or calling cancel()/close()) ends the call. Iterating a stream
blocks for the next frame; pass `timeout` to next_frame() to bound a wait.
Thread-safety: send() may be called from any thread; iterate a stream from
one thread at a time.

COMPACT and SEGMENTS frames are decoded as they are read (next_frame(),
iteration), by the stream's decoder (`decoder`: a CompactDecoder, or a
SegmentsDecoder for encoding="segments"), so its state is always that of
the last frame returned, and a malformed frame fails the read it would
have been returned by.
"""
import queue
import threading

import grpc

from ._stubs import pb
from .auth import check_token
from .compact import CompactDecoder, CompactFrameError
from .errors import RotsyncError, from_rpc_error
from .types import Frame

_KIND_NAMES = {v.number: v.name.removeprefix("FRAME_KIND_")
               for v in pb.FrameKind.DESCRIPTOR.values}
_END = object()


class _Frames:
    """Frames from a server stream, read on a thread so that a wait can be
    bounded (a gRPC response iterator only blocks). The thread queues the
    messages; they become Frames (COMPACT ones decoded) in next_frame()."""

    def __init__(self, call, decoder=None):
        self._call = call
        self._queue = queue.Queue()
        self._cancelled = False
        self._failure = None  # a CompactFrameError that ended the stream
        # A SEGMENTS stream's SegmentsDecoder, or a resumed stream's copy of
        # the previous one's decoder; else a CompactDecoder (which passes
        # PROTO frames through).
        self.decoder = CompactDecoder() if decoder is None else decoder
        self.last_frame = None  # the last Frame next_frame() returned
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        try:
            for response in self._call:
                self._queue.put(response.frame)
            self._queue.put(_END)
        except grpc.RpcError as e:
            if self._cancelled and e.code() == grpc.StatusCode.CANCELLED:
                self._queue.put(_END)
            else:
                self._queue.put(from_rpc_error(e))

    def next_frame(self, timeout=None):
        """The next frame; None when the stream ended with OK (or was
        cancelled). Raises RotsyncError for the status that ended it, and
        TimeoutError when no frame came within `timeout` seconds. A COMPACT
        or SEGMENTS frame that cannot be decoded raises CompactFrameError
        (SegmentsFrameError for SEGMENTS) and cancels the call; later calls
        raise it again."""
        if self._failure is not None:
            raise self._failure
        try:
            item = self._queue.get(timeout=timeout)
        except queue.Empty:
            raise TimeoutError(f"no frame within {timeout} s") from None
        if item is _END or isinstance(item, RotsyncError):
            self._queue.put(item)  # every later call sees the end too
        if item is _END:
            return None
        if isinstance(item, RotsyncError):
            raise item
        try:
            frame = Frame.from_message(item, _KIND_NAMES, self.decoder)
        except CompactFrameError as e:
            self._failure = e
            self.cancel()
            raise
        self.last_frame = frame
        return frame

    def __iter__(self):
        while True:
            frame = self.next_frame()
            if frame is None:
                return
            yield frame

    def cancel(self):
        self._cancelled = True
        self._call.cancel()
        self._thread.join(timeout=10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.cancel()


class Subscription(_Frames):
    """A room's frames (Subscribe): a snapshot, then the changes.

    `decoder` is the stream's CompactDecoder (its index table, and the
    precision of its last COMPACT frame) or, with encoding="segments", its
    SegmentsDecoder (also every object's motion: decoder.orientations_at
    (tick)); `last_frame` the last Frame returned, whose tick and
    server_time_ns a new stream may resume from (a COMPACT or SEGMENTS one
    with decoder=this.decoder)."""


class _Requests:
    """A request iterator fed by send(); close() ends it (half-close)."""

    def __init__(self, first=None):
        self._queue = queue.Queue()
        self._closed = False
        self._lock = threading.Lock()
        if first is not None:
            self._queue.put(first)

    def put(self, request):
        with self._lock:
            if self._closed:
                raise ValueError("the stream is closed")
            self._queue.put(request)

    def close(self):
        with self._lock:
            if not self._closed:
                self._closed = True
                self._queue.put(_END)

    def __iter__(self):
        while True:
            item = self._queue.get()
            if item is _END:
                return
            yield item


def object_targets(targets):
    """[ObjectTarget] from {object_id: Target} or [(object_id, Target)]."""
    items = targets.items() if hasattr(targets, "items") else targets
    return [pb.ObjectTarget(object_id=object_id, target=t.message) for object_id, t in items]


class TargetPusher:
    """PushTargets: send() targets as they come; close() returns how many
    the server accepted. A bad target ends the stream: close() then raises
    its status (the targets before it stay accepted)."""

    def __init__(self, stub, room_id, metadata=()):
        self._room_id = room_id
        self._requests = _Requests()
        self._future = stub.PushTargets.future(iter(self._requests), metadata=metadata)

    def send(self, targets):
        """Queues {object_id: Target} or [(object_id, Target)] as one message."""
        self._requests.put(pb.PushTargetsRequest(room_id=self._room_id,
                                                 targets=object_targets(targets)))

    def close(self, timeout=None):
        self._requests.close()
        try:
            return self._future.result(timeout=timeout).accepted_count
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is None:
            self.close()
        else:
            self._requests.close()
            self._future.cancel()


class SyncStream(_Frames):
    """Sync: frames in (as Subscription) and targets out on one stream.
    close() half-closes; the server then ends the stream with OK.

    A stream opened with a token ends with UNAUTHENTICATED when that token
    expires (its exp plus the server's leeway), unless refresh_token()
    sends a fresh one, for the same principal, before then."""

    def __init__(self, stub, subscribe_request, metadata=(), token=None, decoder=None):
        self._token = token
        self._requests = _Requests(pb.SyncRequest(subscribe=subscribe_request))
        super().__init__(stub.Sync(iter(self._requests), metadata=metadata), decoder)

    def refresh_token(self, token=None):
        """Sends a fresh bearer token on the stream (SyncRequest.bearer_token):
        a str, or a callable returning one; None asks the Client's token
        (its callable again). It must be for the same issuer and subject
        and allow Sync on the room, or the server ends the stream with
        UNAUTHENTICATED or PERMISSION_DENIED."""
        if token is None:
            if self._token is None:
                raise ValueError("refresh_token(): no token given, and the Client has none")
            value = self._token()
        else:
            value = check_token(token() if callable(token) else token)
        self._requests.put(pb.SyncRequest(bearer_token=value))

    def send(self, targets):
        """Pushes {object_id: Target} or [(object_id, Target)], in order."""
        self._requests.put(pb.SyncRequest(targets=pb.SyncTargets(targets=object_targets(targets))))

    def close(self):
        self._requests.close()

    def cancel(self):
        self._requests.close()
        super().cancel()
