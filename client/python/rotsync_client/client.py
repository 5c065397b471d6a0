"""Client: every rotsync.v1 call, with plain Python values in and out.

    with Client("127.0.0.1:50051") as c:
        c.create_room("arena", tick_hz=60)
        c.create_object("arena", "ship", max_speed=1.5)
        c.set_target("arena", "ship", Target.euler("YXZ", 90, 0, 0, degrees=True))
        with c.subscribe("arena") as frames:
            for frame in frames: ...

    # A server with authentication: TLS and a bearer token (or a callable
    # returning one, asked again for every call and stream start).
    Client("rotsync.example:50051", root_certificates=ca_pem, token=mint)

Every call takes an optional `timeout` (seconds; default the client's,
10 s) and raises RotsyncError on failure. One Client holds one channel;
it is thread-safe, as gRPC channels are.
"""
import grpc

from ._stubs import health_pb2, health_pb2_grpc, pb, pb_grpc
from .auth import bearer_metadata, is_loopback_target, refuse_plaintext_token, token_source
from .compact import CompactDecoder
from .errors import from_rpc_error
from .segments import SegmentsDecoder
from .streams import Subscription, SyncStream, TargetPusher, object_targets
from .targets import quaternion_message
from .types import ObjectInfo, RoomInfo, quat_tuple


_ENCODINGS = {"proto": pb.FRAME_ENCODING_PROTO, "compact": pb.FRAME_ENCODING_COMPACT,
              "segments": pb.FRAME_ENCODING_SEGMENTS}
# The encodings whose streams need a decoder's state, and its class.
_DECODERS = {pb.FRAME_ENCODING_COMPACT: CompactDecoder,
             pb.FRAME_ENCODING_SEGMENTS: SegmentsDecoder}


def _encoding(value):
    """FrameEncoding from None, "proto", "compact", "segments" (any case)
    or the enum."""
    if value is None:
        return pb.FRAME_ENCODING_UNSPECIFIED
    if isinstance(value, str):
        key = value.lower().removeprefix("frame_encoding_")
        if key in _ENCODINGS:
            return _ENCODINGS[key]
    elif isinstance(value, int) and not isinstance(value, bool) and \
            value in pb.FrameEncoding.values():
        return value
    raise ValueError(f"encoding must be 'proto', 'compact' or 'segments' (or a "
                     f"rotsync.v1.FrameEncoding), not {value!r}")


def subscribe_request(room_id, object_ids=(), euler_sequence="", *, frame_interval_ticks=0,
                      encoding=None, max_error_deg=0.0, resume_from_tick=0,
                      resume_tick_time=None):
    """The rotsync.v1.SubscribeRequest of subscribe() and sync() (their
    arguments are documented there). The server checks the values; this
    only checks what the request could not carry: the encoding's name and
    the time's type."""
    request = pb.SubscribeRequest(room_id=room_id, object_ids=list(object_ids),
                                  euler_sequence=euler_sequence,
                                  frame_interval_ticks=frame_interval_ticks,
                                  encoding=_encoding(encoding), max_error_deg=max_error_deg,
                                  resume_from_tick=resume_from_tick)
    if resume_tick_time is not None:
        if isinstance(resume_tick_time, bool) or not isinstance(resume_tick_time, int):
            raise TypeError("resume_tick_time must be nanoseconds since the Unix epoch (int, "
                            "a Frame's server_time_ns), not "
                            f"{type(resume_tick_time).__name__}")
        seconds, nanos = divmod(resume_tick_time, 1_000_000_000)
        request.resume_tick_time.seconds = seconds
        request.resume_tick_time.nanos = nanos
    return request


def resume_decoder(request, decoder):
    """The decoder a stream of `request` (a SubscribeRequest) starts with:
    a copy of `decoder` (the previous stream's, for a COMPACT or SEGMENTS
    resume), or None for a new one (stream_decoder). Raises ValueError for
    a COMPACT or SEGMENTS resume without a decoder (its first frame,
    COALESCED, is only decodable with the previous stream's index table,
    and for SEGMENTS its motions) and for a decoder with PROTO; TypeError
    for a decoder that is not the encoding's (CompactDecoder for COMPACT,
    SegmentsDecoder for SEGMENTS)."""
    kind = _DECODERS.get(request.encoding)
    name = pb.FrameEncoding.Name(request.encoding).removeprefix("FRAME_ENCODING_") \
        if kind is not None else None
    if decoder is None:
        if kind is not None and request.resume_from_tick:
            raise ValueError(f"a {name} resume (resume_from_tick) needs decoder=: the previous "
                             f"stream's decoder (its state at that tick), e.g. "
                             f"decoder=previous.decoder")
        return None
    if not isinstance(decoder, (CompactDecoder, SegmentsDecoder)):
        raise TypeError(f"decoder must be a CompactDecoder or a SegmentsDecoder (a stream's "
                        f".decoder), not {type(decoder).__name__}")
    if kind is None:
        raise ValueError("decoder= is for COMPACT and SEGMENTS streams (encoding='compact' or "
                         "'segments') only")
    if not isinstance(decoder, kind):
        raise TypeError(f"a {name} stream's decoder must be a {kind.__name__}, not "
                        f"{type(decoder).__name__}")
    return decoder.copy()


def stream_decoder(request, decoder):
    """The decoder a stream of `request` uses: resume_decoder's copy, else a
    new one for the encoding (a SegmentsDecoder for SEGMENTS), or None (the
    stream's own CompactDecoder, which passes PROTO frames through)."""
    start = resume_decoder(request, decoder)
    if start is None and request.encoding == pb.FRAME_ENCODING_SEGMENTS:
        start = SegmentsDecoder()
    return start


def _pem(value, name):
    if value is None or isinstance(value, bytes):
        return value
    if isinstance(value, str):
        return value.encode()
    raise TypeError(f"{name} must be PEM bytes or str, not {type(value).__name__}")


class Client:
    def __init__(self, address, timeout=10.0, channel=None, options=(), *,
                 root_certificates=None, private_key=None, certificate_chain=None, tls=None,
                 token=None, allow_plaintext_token=False):
        """`address` is HOST:PORT (or any gRPC target: dns:///..., unix:...).

        TLS: `root_certificates` (PEM, bytes or str: the CAs the server's
        certificate is checked against), and for mTLS `private_key` and
        `certificate_chain` (the client's); tls=True with none of them uses
        the system's roots. tls_files() reads them from files. Without any,
        the channel is plaintext.

        `token`: a bearer token (str) or a callable returning one, called
        for every call and every stream start; sent as `authorization:
        Bearer <token>` metadata. A token is refused (PlaintextTokenError,
        before connecting) on a plaintext channel to an address that is not
        loopback, unless allow_plaintext_token=True.

        `channel`: a grpc.Channel of your own instead (see from_channel);
        `address` then only serves that check. `options`: grpc channel
        options for the channel made here."""
        material = (root_certificates, private_key, certificate_chain)
        if (private_key is None) != (certificate_chain is None):
            raise ValueError("mTLS needs both private_key and certificate_chain")
        if tls is None:
            tls = any(m is not None for m in material)
        elif not tls and any(m is not None for m in material):
            raise ValueError("tls=False with TLS material (root_certificates, private_key, "
                             "certificate_chain)")
        if channel is not None and any(m is not None for m in material):
            raise ValueError("pass TLS material or a channel, not both "
                             "(a channel brings its own credentials)")
        self._token = token_source(token)
        if self._token is not None and not tls and not allow_plaintext_token and \
                not is_loopback_target(address):
            refuse_plaintext_token(address)
        if channel is None:
            if tls:
                credentials = grpc.ssl_channel_credentials(
                    root_certificates=_pem(root_certificates, "root_certificates"),
                    private_key=_pem(private_key, "private_key"),
                    certificate_chain=_pem(certificate_chain, "certificate_chain"))
                channel = grpc.secure_channel(address, credentials, options=list(options))
            else:
                channel = grpc.insecure_channel(address, options=list(options))
            self._owns_channel = True
        else:
            self._owns_channel = False
        self._channel = channel
        self._stub = pb_grpc.RotsyncServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)
        self.timeout = timeout
        self.tls = bool(tls)

    @classmethod
    def from_channel(cls, channel, *, address=None, tls=False, token=None,
                     allow_plaintext_token=False, timeout=10.0):
        """A Client over a grpc.Channel you made (its credentials, options,
        interceptors); close() leaves the channel open. gRPC does not tell
        whether a channel is TLS, so with a token say so: tls=True for a
        grpc.secure_channel; otherwise `address` (the channel's target)
        must be loopback, or allow_plaintext_token=True."""
        if token is not None and address is None and not tls and not allow_plaintext_token:
            refuse_plaintext_token("an unknown address (from_channel without address)")
        return cls(address, timeout, channel=channel, tls=tls, token=token,
                   allow_plaintext_token=allow_plaintext_token)

    def close(self):
        if self._owns_channel:
            self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def wait_ready(self, timeout=10.0):
        """Blocks until the channel connects; TimeoutError after `timeout`."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout)
        except grpc.FutureTimeoutError:
            raise TimeoutError(f"not connected within {timeout} s") from None

    def _metadata(self):
        """The call metadata: the token, asked for again (if it is a callable)."""
        return bearer_metadata(self._token)

    def _call(self, method, request, timeout):
        try:
            return method(request, timeout=self.timeout if timeout is None else timeout,
                          metadata=self._metadata())
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None

    # Rooms.
    def create_room(self, room_id, tick_hz=0.0, timeout=None):
        """tick_hz 0: the server's default."""
        r = self._call(self._stub.CreateRoom,
                       pb.CreateRoomRequest(room_id=room_id, tick_hz=tick_hz), timeout)
        return RoomInfo.from_message(r.room)

    def get_room(self, room_id, timeout=None):
        return RoomInfo.from_message(
            self._call(self._stub.GetRoom, pb.GetRoomRequest(room_id=room_id), timeout).room)

    def list_rooms(self, page_size=0, timeout=None):
        """Every room, fetching page after page as the iteration goes."""
        token = ""
        while True:
            r = self._call(self._stub.ListRooms,
                           pb.ListRoomsRequest(page_size=page_size, page_token=token), timeout)
            for room in r.rooms:
                yield RoomInfo.from_message(room)
            token = r.next_page_token
            if not token:
                return

    def delete_room(self, room_id, timeout=None):
        self._call(self._stub.DeleteRoom, pb.DeleteRoomRequest(room_id=room_id), timeout)

    # Objects.
    def create_object(self, room_id, object_id, orientation=(0.0, 0.0, 0.0, 1.0), max_speed=0.0,
                      owner="", position=None, timeout=None):
        """max_speed in rad/s (0 holds it still); position (x, y, z) is what
        look-at-point targets are seen from."""
        request = pb.CreateObjectRequest(room_id=room_id, object_id=object_id,
                                         orientation=quaternion_message(orientation),
                                         max_speed_rad_per_s=max_speed, owner=owner)
        if position is not None:
            x, y, z = (float(c) for c in position)
            request.position.CopyFrom(pb.Vector3(x=x, y=y, z=z))
        return ObjectInfo.from_message(self._call(self._stub.CreateObject, request, timeout).object)

    def get_object(self, room_id, object_id, timeout=None):
        request = pb.GetObjectRequest(room_id=room_id, object_id=object_id)
        return ObjectInfo.from_message(self._call(self._stub.GetObject, request, timeout).object)

    def list_objects(self, room_id, page_size=0, timeout=None):
        """Every object of the room, by id, page after page."""
        token = ""
        while True:
            r = self._call(self._stub.ListObjects,
                           pb.ListObjectsRequest(room_id=room_id, page_size=page_size,
                                                 page_token=token), timeout)
            for o in r.objects:
                yield ObjectInfo.from_message(o)
            token = r.next_page_token
            if not token:
                return

    def delete_object(self, room_id, object_id, timeout=None):
        self._call(self._stub.DeleteObject,
                   pb.DeleteObjectRequest(room_id=room_id, object_id=object_id), timeout)

    def set_speed(self, room_id, object_id, max_speed, timeout=None):
        self._call(self._stub.SetObjectSpeed,
                   pb.SetObjectSpeedRequest(room_id=room_id, object_id=object_id,
                                            max_speed_rad_per_s=max_speed), timeout)

    # Targets.
    def set_target(self, room_id, object_id, target, timeout=None):
        """Applies at the room's next tick. Returns the target resolved to a
        quaternion (for a relative target: the rotation)."""
        r = self._call(self._stub.SetTarget,
                       pb.SetTargetRequest(room_id=room_id, object_id=object_id,
                                           target=target.message), timeout)
        return quat_tuple(r.resolved)

    def batch_set_targets(self, room_id, targets, timeout=None):
        """All or nothing: {object_id: Target} or [(object_id, Target)].
        Returns how many were accepted."""
        r = self._call(self._stub.BatchSetTargets,
                       pb.BatchSetTargetsRequest(room_id=room_id, targets=object_targets(targets)),
                       timeout)
        return r.accepted_count

    def push_targets(self, room_id):
        """A TargetPusher (PushTargets stream): send() targets, close()."""
        return TargetPusher(self._stub, room_id, self._metadata())

    # Streams.
    def subscribe(self, room_id, object_ids=(), euler_sequence="", *, frame_interval_ticks=0,
                  encoding=None, max_error_deg=0.0, resume_from_tick=0, resume_tick_time=None,
                  decoder=None):
        """A Subscription: iterate it for Frames (a snapshot first).

        object_ids: only these objects (default: all, also later ones).
        euler_sequence ("YXZ"): frames also carry Euler angles in degrees
        (PROTO only). frame_interval_ticks: a frame only at ticks that are
        multiples of it (0 or 1: every tick with a change), carrying all
        changes since the stream's previous frame. encoding: "proto"
        (default), "compact" or "segments" (or a rotsync.v1.FrameEncoding);
        COMPACT frames are decoded into the same Frames, with
        component_bits and max_error_deg set; SEGMENTS frames into Frames
        with `motions`, and the stream's decoder (a SegmentsDecoder)
        evaluates every object at any tick. max_error_deg (COMPACT and
        SEGMENTS only; 0: 0.3): the largest error, in degrees, the
        orientations may have (SEGMENTS: at every tick; below about
        0.0061, 32-bit floats).
        resume_from_tick, resume_tick_time: the tick and server_time_ns of
        the last frame this client applied from a previous stream with the
        same options (Subscription.last_frame, if every frame read was
        applied), to get a COALESCED first frame (what changed since) instead
        of a SNAPSHOT when the server can; keep the RoomState.
        decoder (COMPACT and SEGMENTS only; required by their resume,
        ValueError before the call without it): the previous stream's
        CompactDecoder or SegmentsDecoder (previous.decoder), whose index
        table (and, for SEGMENTS, motions) the COALESCED first frame
        applies to; the new stream's decoder starts as a copy of it, so the
        previous stream cannot change it afterwards. A SNAPSHOT first frame
        (the server could not resume) replaces it anyway."""
        request = subscribe_request(
            room_id, object_ids, euler_sequence, frame_interval_ticks=frame_interval_ticks,
            encoding=encoding, max_error_deg=max_error_deg, resume_from_tick=resume_from_tick,
            resume_tick_time=resume_tick_time)
        start = stream_decoder(request, decoder)
        return Subscription(self._stub.Subscribe(request, metadata=self._metadata()), start)

    def sync(self, room_id, object_ids=(), euler_sequence="", *, frame_interval_ticks=0,
             encoding=None, max_error_deg=0.0, resume_from_tick=0, resume_tick_time=None,
             decoder=None):
        """A SyncStream: frames as subscribe() (the same options, decoder
        too), send() to
        push targets, and refresh_token() to keep it open past its token's
        exp."""
        request = subscribe_request(
            room_id, object_ids, euler_sequence, frame_interval_ticks=frame_interval_ticks,
            encoding=encoding, max_error_deg=max_error_deg, resume_from_tick=resume_from_tick,
            resume_tick_time=resume_tick_time)
        start = stream_decoder(request, decoder)
        return SyncStream(self._stub, request, self._metadata(), self._token, decoder=start)

    # Health.
    def health(self, service="", timeout=None):
        """The gRPC health status name: "SERVING", "NOT_SERVING", ... for the
        server (service "") or "rotsync.v1.RotsyncService"."""
        r = self._call(self._health.Check, health_pb2.HealthCheckRequest(service=service), timeout)
        return health_pb2.HealthCheckResponse.ServingStatus.Name(r.status)
