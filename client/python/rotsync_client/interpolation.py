"""InterpolatedRoom: a stream's objects shown a little in the past, by slerp
between the frames around the render time (the Source engine's "render
100 ms behind, interpolate between snapshots").

A frame comes every few ticks (20 a second at 60 Hz with
frame_interval_ticks=3) while a display draws at 60 to 144 Hz. Drawing the
latest frame makes objects step; drawing the present would need the next
frame. So the view runs `delay` behind the server (default: two frame
intervals, so that one late frame still leaves a frame on each side of
the render time) and slerps between the two frames around it:

    room = InterpolatedRoom()
    while running:                        # once per display frame
        for frame in arrived_frames():    # e.g. next_frame(timeout=0) until TimeoutError
            room.add_frame(frame)         # received now (time.time_ns())
        view = room.sample()              # now - clock offset - delay
        for object_id, q in view.orientations.items():
            draw(object_id, q, view.statuses[object_id])

With SEGMENTS frames (encoding="segments"), which carry each object's
motion in closed form rather than orientations, the view evaluates every
object's motion exactly at the (fractional) render tick instead of
slerping between frames, and renders only 2 ticks behind by default (see
InterpolatedRoom).

Times are integer nanoseconds: server times since the Unix epoch (as
Frame.server_time_ns), local times on the `clock` (default time.time_ns;
any clock works, as the offset between the two is measured). Quaternions
are (x, y, z, w) tuples, unit length, sign-continuous along each object's
history (q and -q are the same orientation).

Pure: no threads, no I/O; only add_frame() and sample() without a time
read the clock. Not thread-safe: feed and sample it from one thread (or
under one lock).
"""
import bisect
import math
import time
from collections import deque
from dataclasses import dataclass, replace
from typing import Dict, Optional

from .segments import Turn
from .types import Frame, Quat

INTERPOLATED = "interpolated"  # between two samples (or a known hold), or a motion up to the newest frame
HELD = "held"                  # no sample that far: the nearest one, unchanged
EXTRAPOLATED = "extrapolated"  # past the newest frame: continuing the last step, or a motion

# Below this angle (radians, between the two unit quaternions as 4D
# vectors) slerp's weights are 0/0 in floating point: normalized lerp is
# then exact to far below double precision (its error is O(angle^3)).
_NLERP_ANGLE = 1e-6
# A DELTA this many frame intervals after the previous frame follows an
# idle gap (see InterpolatedRoom).
_GAP_INTERVALS = 1.5
_INTERVAL_DIFFS = 15  # consecutive frame differences the interval's median is over


def _normalized(q) -> Quat:
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)


def slerp(a: Quat, b: Quat, u: float) -> Quat:
    """Spherical linear interpolation from unit quaternion a (u = 0) to b
    (u = 1), the short way (b's sign flipped when a . b < 0), at constant
    angular speed; u outside [0, 1] extrapolates along the same rotation.
    Returns a unit (x, y, z, w) tuple. Nearly equal inputs (a 4D angle
    below 1e-6 rad) use normalized lerp."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    if ax * bx + ay * by + az * bz + aw * bw < 0.0:
        bx, by, bz, bw = -bx, -by, -bz, -bw
    # The angle between a and b as 4D vectors, by atan2: acos(dot) loses
    # half the digits near 0.
    diff = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2 + (bw - aw) ** 2)
    total = math.sqrt((bx + ax) ** 2 + (by + ay) ** 2 + (bz + az) ** 2 + (bw + aw) ** 2)
    theta = 2.0 * math.atan2(diff, total)
    if theta < _NLERP_ANGLE:
        wa, wb = 1.0 - u, u
    else:
        s = math.sin(theta)
        wa, wb = math.sin((1.0 - u) * theta) / s, math.sin(u * theta) / s
    return _normalized((wa * ax + wb * bx, wa * ay + wb * by, wa * az + wb * bz,
                        wa * aw + wb * bw))


@dataclass(frozen=True)
class InterpolatedSample:
    """What InterpolatedRoom.sample() returns.

    render_server_ns: the server time shown (ns since the epoch), None
    before any frame. status: where that time is in the stream's window:
    HELD before its oldest kept frame (or before any frame) and past its
    newest one without extrapolation, EXTRAPOLATED past the newest with
    max_extrapolation_ns > 0, else INTERPOLATED. orientations: object id ->
    (x, y, z, w); statuses: object id -> INTERPOLATED, HELD or
    EXTRAPOLATED, for that object (HELD also for one created after the
    render time, shown as it first appeared). render_tick: with SEGMENTS
    frames, the (fractional) room tick the motions were evaluated at (None
    for PROTO and COMPACT frames)."""
    render_server_ns: Optional[int]
    status: str
    orientations: Dict[str, Quat]
    statuses: Dict[str, str]
    render_tick: Optional[float] = None


class _Track:
    """One object's samples: increasing server times (ns) and unit
    quaternions, each sign-aligned with the one before."""
    __slots__ = ("times", "quats")

    def __init__(self, t, q):
        self.times = [t]
        self.quats = [q]

    def add(self, hold_ns, t, q, boundary_ns, limit):
        """The object unchanged until hold_ns, then q at t."""
        last = self.quats[-1]
        if hold_ns > self.times[-1]:
            self.times.append(hold_ns)
            self.quats.append(last)
        if sum(p * r for p, r in zip(last, q)) < 0.0:
            q = (-q[0], -q[1], -q[2], -q[3])
        if t == self.times[-1]:
            self.quats[-1] = q
        else:
            self.times.append(t)
            self.quats.append(q)
        # Keep one sample at or before the boundary: it holds until the next.
        drop = max(len(self.times) - limit, bisect.bisect_right(self.times, boundary_ns) - 1)
        if drop > 0:
            del self.times[:drop]
            del self.quats[:drop]

    def at(self, t, newest_ns, max_extrapolation_ns):
        times, quats = self.times, self.quats
        if t < times[0]:
            return quats[0], HELD
        last = times[-1]
        if t >= last:
            # Every frame after the last sample left the object unchanged.
            if t <= newest_ns:
                return quats[-1], INTERPOLATED
            if max_extrapolation_ns <= 0:
                return quats[-1], HELD
            if newest_ns > last or len(times) < 2:
                return quats[-1], EXTRAPOLATED  # its last step: none
            dt = min(t - newest_ns, max_extrapolation_ns)
            return slerp(quats[-2], quats[-1], 1.0 + dt / (last - times[-2])), EXTRAPOLATED
        i = bisect.bisect_right(times, t)  # times[i - 1] <= t < times[i]
        t1, t2 = times[i - 1], times[i]
        return slerp(quats[i - 1], quats[i], (t - t1) / (t2 - t1)), INTERPOLATED


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]


def _negated_motion(motion):
    """The same motion with every quaternion negated (the same rotations)."""
    if isinstance(motion, Turn):
        return replace(motion, start=tuple(-c for c in motion.start),
                       target=tuple(-c for c in motion.target))
    return replace(motion, orientation=tuple(-c for c in motion.orientation))


class _MotionTrack:
    """One object's motions (SEGMENTS frames): increasing start ticks, each
    motion (segments.Rest or Turn) in force from its start until the next
    one's; each sign-aligned with the one before at its start, so that the
    orientations are sign-continuous. The first start may be -inf (a
    motion from the stream's first frame: in force before it too)."""
    __slots__ = ("starts", "motions")

    def __init__(self, start, motion):
        self.starts = [start]
        self.motions = [motion]

    def add(self, start, motion, boundary, limit):
        """`motion` from tick `start` on, replacing those starting there or later."""
        i = bisect.bisect_left(self.starts, start)
        before = self.motions[max(0, i - 1)]
        if _dot(before.at(start), motion.at(start)) < 0.0:
            motion = _negated_motion(motion)
        del self.starts[i:]
        del self.motions[i:]
        self.starts.append(start)
        self.motions.append(motion)
        # Keep one motion at or before the boundary: it holds until the next.
        drop = max(len(self.starts) - limit, bisect.bisect_right(self.starts, boundary) - 1)
        if drop > 0:
            del self.starts[:drop]
            del self.motions[:drop]

    def at(self, tick):
        """(orientation, status) at a (fractional) tick: HELD at the first
        motion's start before it (the object had not appeared)."""
        if tick < self.starts[0]:
            return self.motions[0].at(self.starts[0]), HELD
        i = bisect.bisect_right(self.starts, tick) - 1
        return self.motions[i].at(tick), INTERPOLATED


class InterpolatedRoom:
    """A stream's objects as interpolated orientations at a render time.

    Feed it every Frame of one Subscription or SyncStream, in order, with
    the local time each was received (add_frame); ask it for the
    orientations at a local render time (sample). The frames are applied
    as RoomState applies them (a SNAPSHOT replaces everything, history
    included; removals first, then creations and changes; a removed object
    disappears at once), and each object keeps its recent samples
    (server_time_ns, orientation): at most those of the last `history`
    frames, plus the one before, which holds until the next.

    An object absent from a frame did not change: it is held at its
    previous orientation until that frame's time, so between two frames of
    which only the first carries it, it is constant, and its next change
    is interpolated from the last frame before it. Likewise, the server
    sends nothing while nothing changes (but a heartbeat, an empty DELTA,
    once per its idle interval): a DELTA that comes more than 1.5 frame
    intervals after the previous frame holds the objects it changes until
    one interval before it. (COALESCED frames, which follow frames the
    server skipped, are interpolated over their whole gap.)

    Clock offset: local time minus server time, the smallest
    received_ns - server_time_ns over the last `offset_window` frames (the
    least-delayed frame: network jitter only adds to it); set_clock_offset
    overrides it. The render time in server time is then
    render_local_ns - offset - delay.

    delay_ns: how far behind the server to render (ns); None: two frame
    intervals, the interval being the median of the last 15 differences
    between consecutive frames that carry something (heartbeats are left
    out), or frame_interval_ns when given (tick period times
    frame_interval_ticks). Keep history frames longer than the delay.

    max_extrapolation_ns: past the newest frame, 0 (default) holds every
    object there; more continues each object's last step at its speed, for
    at most that long past the newest frame, then holds.

    SEGMENTS frames (Frame.motions set; the view takes the encoding from
    the first frame after a clear or SNAPSHOT, and refuses frames of
    another with ValueError, but heartbeats): every object's motion is
    evaluated exactly at the render tick, render time minus delay mapped
    to a fractional room tick from the frames' server_time and tick (the
    newest frame's, and the tick period measured between the frames since
    the last SNAPSHOT, or 1 / tick_hz until two frames of different ticks
    have come; with neither, every object is HELD at the newest frame's
    tick). A motion from a frame is in force from its turn's origin (a
    turn; not before the previous frame's tick) or from the frame's tick
    (a rest), so that a turn that starts at tick T + 1 is evaluated from
    T on, where it starts. Statuses: INTERPOLATED for an evaluated motion
    from the oldest kept frame's tick to the newest frame's; EXTRAPOLATED
    past the newest frame (still exact: a motion holds until a frame
    replaces it, and the server sends nothing for a turn under way, but a
    change may be on its way); HELD before the oldest kept frame (at its
    tick), or before an object appeared (its first motion's start).
    max_extrapolation_ns does not apply. A frame that arrives later than
    the delay corrects the view when it arrives (a jump).

    Default delay with SEGMENTS frames: 2 ticks (1 tick plus
    frame_interval_ns, when given). Why: no frame after the render time is
    needed (that is what costs slerping views two frame intervals), only
    the frame that gives the motion in force at the render tick. A turn
    that starts at tick T + 1 (its first step) describes the ticks from T
    on, and comes in the frame of tick T + 1: rendering T + u needs that
    frame, one tick later. The second tick is the margin for that frame's
    own delay: it leaves after its tick is computed, and the clock offset
    is the least-delayed frame's, so others come up to their jitter later.
    With frame_interval_ticks N > 1 a change waits for the next frame, up
    to N ticks: pass frame_interval_ns (N tick periods) to wait N + 1.

    tick_hz: the room's tick rate (RoomInfo.tick_hz), for SEGMENTS frames
    before two frames have measured the tick period.
    """

    def __init__(self, delay_ns: Optional[int] = None, *, max_extrapolation_ns: int = 0,
                 frame_interval_ns: Optional[int] = None, history: int = 32,
                 offset_window: int = 64, clock=time.time_ns,
                 tick_hz: Optional[float] = None):
        if delay_ns is not None and delay_ns < 0:
            raise ValueError(f"delay_ns must be >= 0 or None, not {delay_ns}")
        if max_extrapolation_ns < 0:
            raise ValueError(f"max_extrapolation_ns must be >= 0, not {max_extrapolation_ns}")
        if frame_interval_ns is not None and frame_interval_ns <= 0:
            raise ValueError(f"frame_interval_ns must be > 0 or None, not {frame_interval_ns}")
        if history < 2:
            raise ValueError(f"history must be at least 2 frames, not {history}")
        if offset_window < 1:
            raise ValueError(f"offset_window must be at least 1 frame, not {offset_window}")
        if tick_hz is not None and not (math.isfinite(tick_hz) and tick_hz > 0):
            raise ValueError(f"tick_hz must be > 0 or None, not {tick_hz}")
        self._given_period = None if tick_hz is None else 1e9 / tick_hz
        self._measured_period = None  # ns per tick, from frames (kept across clears)
        self._fixed_delay = delay_ns
        self._max_extrapolation = max_extrapolation_ns
        self._fixed_interval = frame_interval_ns
        self._history = history
        self._clock = clock
        self._arrivals = deque(maxlen=offset_window)  # received - server, per frame
        self._fixed_offset = None
        self._diffs = deque(maxlen=_INTERVAL_DIFFS)
        self._last_content_ns = None
        self.clear()

    def clear(self) -> None:
        """Forgets the objects and frames (for a new stream); keeps the
        clock offset's measurements, the frame interval's and the tick
        period's (until the next two frames measure it again)."""
        self._tracks = {}
        self._frame_times = deque(maxlen=self._history)  # since the last SNAPSHOT
        self.tick = 0  # of the last frame added
        self.newest_server_ns = None  # of the last frame added
        # SEGMENTS frames: True or False from the first frame after a clear.
        self._segments = None
        self._frame_ticks = deque(maxlen=self._history)  # ticks of _frame_times' frames
        self._anchor = None  # (tick, server ns) of the first frame since the clear

    # --- feeding ---

    def add_frame(self, frame: Frame, received_ns: Optional[int] = None) -> None:
        """Applies one frame, received at local time received_ns (default:
        the clock, now). Frames must come in order of server time (a
        SNAPSHOT may start again anywhere); ValueError otherwise."""
        t = frame.server_time_ns
        snapshot = frame.kind == "SNAPSHOT"
        previous = self.newest_server_ns
        if previous is not None and t < previous and not snapshot:
            raise ValueError(f"frame at {t} ns is older than the previous one ({previous} ns)")
        motions = getattr(frame, "motions", None)
        mode = None if snapshot else self._segments
        if mode is not None and mode != (motions is not None) and \
                (motions or frame.objects or frame.removed):
            names = ("PROTO or COMPACT", "SEGMENTS")
            raise ValueError(f"a {names[motions is not None]} frame (tick {frame.tick}) in a "
                             f"stream of {names[mode]} frames")
        received = self._clock() if received_ns is None else received_ns
        self._arrivals.append(received - t)
        if snapshot:
            self.clear()
        if self._segments is None:
            self._segments = motions is not None
        if self._segments:
            self._add_segments(frame, motions or {}, t)
            return
        if snapshot or frame.objects or frame.removed:
            if self._last_content_ns is not None and t > self._last_content_ns:
                self._diffs.append(t - self._last_content_ns)
            self._last_content_ns = t
        if snapshot:
            previous = None
        hold = previous
        interval = self.frame_interval_ns
        if (frame.kind == "DELTA" and previous is not None and interval is not None
                and t - previous > _GAP_INTERVALS * interval):
            hold = t - interval  # idle until the frame slot before this one
        self._frame_times.append(t)
        boundary = self._frame_times[0]
        limit = 2 * self._history + 1
        for object_id in frame.removed:
            self._tracks.pop(object_id, None)
        for object_id, state in frame.objects.items():
            q = _normalized(getattr(state, "orientation", state))
            track = self._tracks.get(object_id)
            if track is None:
                self._tracks[object_id] = _Track(t, q)
            else:
                track.add(hold, t, q, boundary, limit)
        self.tick = frame.tick
        self.newest_server_ns = t

    def _add_segments(self, frame, motions, t):
        """add_frame for SEGMENTS frames: removals, then each motion from
        its start tick (see the class)."""
        tick = frame.tick
        previous_tick = self._frame_ticks[-1] if self._frame_ticks else None
        if self._anchor is None:
            self._anchor = (tick, t)
        elif tick > self._anchor[0] and t > self._anchor[1]:
            self._measured_period = (t - self._anchor[1]) / (tick - self._anchor[0])
        self._frame_times.append(t)
        self._frame_ticks.append(tick)
        boundary = self._frame_ticks[0]
        limit = 2 * self._history + 1
        for object_id in frame.removed:
            self._tracks.pop(object_id, None)
        for object_id, motion in motions.items():
            if previous_tick is None:
                start = -math.inf  # the stream's first frame: all there is to know
            elif isinstance(motion, Turn):
                start = max(motion.origin, previous_tick)
            else:
                start = tick
            track = self._tracks.get(object_id)
            if track is None:
                self._tracks[object_id] = _MotionTrack(start, motion)
            else:
                track.add(start, motion, boundary, limit)
        self.tick = tick
        self.newest_server_ns = t

    def set_clock_offset(self, offset_ns: Optional[int]) -> None:
        """Fixes local time minus server time (ns), e.g. from a clock sync
        of your own; None goes back to the estimate from the frames."""
        self._fixed_offset = offset_ns

    # --- what it measured ---

    @property
    def clock_offset_ns(self) -> Optional[int]:
        """Local time minus server time (ns): the one set, else the
        smallest over the recent frames; None before any frame."""
        if self._fixed_offset is not None:
            return self._fixed_offset
        return min(self._arrivals) if self._arrivals else None

    @property
    def frame_interval_ns(self) -> Optional[int]:
        """The server time between frames (ns): the one given, else the
        median of the recent differences; None before two frames. Not
        measured from SEGMENTS frames (they come when motions change)."""
        if self._fixed_interval is not None:
            return self._fixed_interval
        if not self._diffs:
            return None
        return sorted(self._diffs)[(len(self._diffs) - 1) // 2]

    @property
    def segments(self) -> bool:
        """Whether the frames are SEGMENTS frames (motions evaluated)."""
        return bool(self._segments)

    @property
    def tick_period_ns(self) -> Optional[float]:
        """Server ns per room tick (SEGMENTS frames): measured between the
        frames since the last SNAPSHOT, else the last measured, else
        1e9 / tick_hz; None when none of them is known."""
        if self._measured_period is not None:
            return self._measured_period
        return self._given_period

    def tick_at(self, render_server_ns: int) -> Optional[float]:
        """The fractional room tick of a server time, from the newest frame's
        tick and time and tick_period_ns; None before a frame or while the
        period is unknown."""
        period = self.tick_period_ns
        if self.newest_server_ns is None or period is None:
            return None
        return self.tick + (render_server_ns - self.newest_server_ns) / period

    @property
    def delay_ns(self) -> int:
        """How far behind the server sample() renders (ns): the one given,
        else two frame intervals (0 while the interval is unknown); with
        SEGMENTS frames, 2 tick periods (one plus frame_interval_ns when
        given; see the class), 0 while the period is unknown."""
        if self._fixed_delay is not None:
            return self._fixed_delay
        if self._segments:
            period = self.tick_period_ns
            if period is None:
                return 0
            extra = period if self._fixed_interval is None else self._fixed_interval
            return round(period + extra)
        interval = self.frame_interval_ns
        return 0 if interval is None else 2 * interval

    def __contains__(self, object_id) -> bool:
        return object_id in self._tracks

    def __len__(self) -> int:
        return len(self._tracks)

    # --- sampling ---

    def sample(self, render_local_ns: Optional[int] = None) -> InterpolatedSample:
        """Every object's orientation at server time render_local_ns -
        clock offset - delay (render_local_ns default: the clock, now)."""
        offset = self.clock_offset_ns
        if offset is None:
            return InterpolatedSample(None, HELD, {}, {})
        local = self._clock() if render_local_ns is None else render_local_ns
        return self.sample_at_server(local - offset - self.delay_ns)

    def sample_at_server(self, render_server_ns: int) -> InterpolatedSample:
        """Every object's orientation at a server time (ns since the
        epoch), without offset or delay."""
        t = render_server_ns
        newest = self.newest_server_ns
        if self._segments:
            tick = self.tick_at(t)
            if tick is None:  # the tick period is unknown: the newest frame's tick
                held = self._sample_ticks(self.tick)
                return InterpolatedSample(t, HELD, held.orientations,
                                          {i: HELD for i in held.statuses}, float(self.tick))
            return replace(self._sample_ticks(tick), render_server_ns=t)
        if newest is None or t < self._frame_times[0]:
            status = HELD
        elif t <= newest:
            status = INTERPOLATED
        else:
            status = EXTRAPOLATED if self._max_extrapolation > 0 else HELD
        orientations, statuses = {}, {}
        for object_id, track in self._tracks.items():
            orientations[object_id], statuses[object_id] = track.at(
                t, newest, self._max_extrapolation)
        return InterpolatedSample(t, status, orientations, statuses)

    def sample_at_tick(self, tick: float) -> InterpolatedSample:
        """SEGMENTS frames: every object's motion evaluated at a room tick
        (int or float), without clock, offset or delay; render_server_ns is
        that tick's server time when the tick period is known. ValueError
        for PROTO or COMPACT frames (they have no motions)."""
        if self._segments is False:
            raise ValueError("sample_at_tick() needs SEGMENTS frames")
        sample = self._sample_ticks(tick)
        period = self.tick_period_ns
        if self.newest_server_ns is not None and period is not None:
            sample = replace(sample, render_server_ns=self.newest_server_ns + round(
                (tick - self.tick) * period))
        return sample

    def _sample_ticks(self, tick):
        """The SEGMENTS sample at a fractional tick (render_server_ns None)."""
        if not self._frame_ticks:
            return InterpolatedSample(None, HELD, {}, {}, tick)
        first = self._frame_ticks[0]
        # As the C++ and Node clients: exact past the newest frame too, but
        # said to be extrapolated (a change may be on its way).
        status = (HELD if tick < first else INTERPOLATED if tick <= self._frame_ticks[-1]
                  else EXTRAPOLATED)
        at = max(tick, first)
        orientations, statuses = {}, {}
        for object_id, track in self._tracks.items():
            q, object_status = track.at(at)
            orientations[object_id] = q
            statuses[object_id] = status if object_status == INTERPOLATED else object_status
        return InterpolatedSample(None, status, orientations, statuses, tick)
