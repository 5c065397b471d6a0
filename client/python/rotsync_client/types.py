"""What the client returns: plain, immutable values (no protobuf messages).

Quaternions are tuples (x, y, z, w); angles in frames' Euler angles are
degrees (what the server sends); ticks are ints; times are nanoseconds since
the Unix epoch (int).
"""
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

Quat = Tuple[float, float, float, float]
Vec3 = Tuple[float, float, float]


def quat_tuple(m) -> Quat:
    return (m.x, m.y, m.z, m.w)


def timestamp_nanos(ts) -> int:
    return ts.seconds * 1_000_000_000 + ts.nanos


@dataclass(frozen=True)
class RoomInfo:
    room_id: str
    tick_hz: float
    object_count: int
    moving_count: int
    last_tick: int
    missed_ticks: int
    create_time_ns: int

    @classmethod
    def from_message(cls, m):
        return cls(m.room_id, m.tick_hz, m.object_count, m.moving_count, m.last_tick,
                   m.missed_ticks, timestamp_nanos(m.create_time))


@dataclass(frozen=True)
class ObjectInfo:
    object_id: str
    orientation: Quat
    target: Quat
    at_target: bool
    max_speed: float  # rad/s
    owner: str
    position: Optional[Vec3]
    last_changed_tick: int

    @classmethod
    def from_message(cls, m):
        position = (m.position.x, m.position.y, m.position.z) if m.HasField("position") else None
        return cls(m.object_id, quat_tuple(m.orientation), quat_tuple(m.target), m.at_target,
                   m.max_speed_rad_per_s, m.owner, position, m.last_changed_tick)


@dataclass(frozen=True)
class EulerState:
    sequence: str
    angles: Tuple[float, float, float]  # degrees, in the order of the sequence
    gimbal_lock: bool


@dataclass(frozen=True)
class ObjectState:
    orientation: Quat
    euler: Optional[EulerState] = None


@dataclass(frozen=True)
class Frame:
    """One frame of a Subscribe or Sync stream.

    kind is "SNAPSHOT" (every watched object), "DELTA" (the objects changed
    since the stream's previous frame) or "COALESCED" (the same, after the
    server skipped frames this subscriber could not take in time). An empty
    DELTA is a heartbeat.

    A COMPACT frame (encoding="compact") is decoded into the same objects
    and removed ids; component_bits (4 to 16) and max_error_deg (degrees:
    the guaranteed bound between each orientation here and the server's)
    then say the precision the server chose. Both are None for a PROTO
    frame, whose orientations are the server's exactly (single precision).

    A SEGMENTS frame (encoding="segments") carries motions instead of
    orientations: `motions` is {object id: segments.Rest or segments.Turn}
    for the objects whose motion the frame gives (created, changed, or
    repeated as a keyframe), `objects` their orientations at this frame's
    tick, `removed` as for the others; component_bits is 4 to 16 or 32
    (floats) and max_error_deg the bound at every tick. An object turning
    since an earlier frame is in neither: evaluate the stream's decoder
    (SegmentsDecoder.orientations_at) or use an InterpolatedRoom.
    `motions` is None for PROTO and COMPACT frames."""
    room_id: str
    tick: int
    server_time_ns: int
    kind: str
    objects: Dict[str, ObjectState] = field(default_factory=dict)
    removed: List[str] = field(default_factory=list)
    component_bits: Optional[int] = None
    max_error_deg: Optional[float] = None
    motions: Optional[Dict[str, Any]] = None

    @classmethod
    def from_message(cls, m, kind_names=None, decoder=None):
        """From a rotsync.v1.Frame. A frame carrying `compact` needs the
        stream's decoder (compact.CompactDecoder), one carrying `segments`
        a segments.SegmentsDecoder, which it updates (the other kind
        raises that encoding's frame error: the stream is not what its
        decoder is for). kind_names: {enum number: name without
        FRAME_KIND_}; default, from the message's own descriptor."""
        from .compact import CompactDecoder, CompactFrameError
        from .segments import SegmentsDecoder, SegmentsFrameError
        if kind_names is None:
            values = m.DESCRIPTOR.fields_by_name["kind"].enum_type.values_by_number
            kind_names = {n: v.name.removeprefix("FRAME_KIND_") for n, v in values.items()}
        kind = kind_names.get(m.kind, str(m.kind))
        time_ns = timestamp_nanos(m.server_time)
        if m.HasField("compact"):
            if decoder is None:
                raise ValueError("a COMPACT frame needs the stream's CompactDecoder")
            if not isinstance(decoder, CompactDecoder):
                raise CompactFrameError(f"a COMPACT frame on a stream decoded by a "
                                        f"{type(decoder).__name__}")
            objects, removed, bits, max_error = decoder.apply(m)
            return cls(m.room_id, m.tick, time_ns, kind, objects, removed, bits, max_error)
        if m.HasField("segments"):
            if decoder is None:
                raise ValueError("a SEGMENTS frame needs the stream's SegmentsDecoder")
            if not isinstance(decoder, SegmentsDecoder):
                raise SegmentsFrameError(f"a SEGMENTS frame on a stream decoded by a "
                                         f"{type(decoder).__name__}")
            objects, removed, bits, max_error, motions = decoder.apply(m)
            return cls(m.room_id, m.tick, time_ns, kind, objects, removed, bits, max_error,
                       motions)
        if decoder is not None and kind == "SNAPSHOT":
            decoder.reset()  # a PROTO snapshot: no index table
        objects = {}
        for o in m.objects:
            euler = None
            if o.HasField("euler"):
                e = o.euler
                euler = EulerState(e.sequence, (e.first, e.second, e.third), e.gimbal_lock)
            objects[o.object_id] = ObjectState(quat_tuple(o.orientation), euler)
        return cls(m.room_id, m.tick, time_ns, kind, objects, list(m.removed_object_ids))
