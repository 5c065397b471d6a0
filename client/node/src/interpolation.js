'use strict';
// InterpolatedRoom: a stream's objects shown a little in the past, by slerp
// between the frames around the render time (the Source engine's "render
// 100 ms behind, interpolate between snapshots"); with SEGMENTS frames, by
// evaluating each object's motion at the render time's (fractional) tick.
//
// Times are nanoseconds. Absolute times (server times since the Unix
// epoch, local clock readings) are BigInts, since a Number holds epoch
// nanoseconds only to 256 ns; they are also accepted as Numbers (rounded).
// Durations (delay, frame interval, extrapolation cap) are Numbers.
// Quaternions are {x, y, z, w}, unit length, sign-continuous along each
// object's history (q and -q are the same orientation).
//
// Pure: no timers, no I/O; only addFrame() and sample() without a time
// read the clock.

const { performance } = require('node:perf_hooks');
const { motionAt } = require('./segments');

const SNAPSHOT = 'FRAME_KIND_SNAPSHOT';
const DELTA = 'FRAME_KIND_DELTA';
const SEGMENTS = 'FRAME_ENCODING_SEGMENTS';
// The default delay of a SEGMENTS stream, in ticks. A motion is exact at
// every tick from the frame that carries it on, so nothing needs a frame
// on each side of the render time (PROTO's two frame intervals); the delay
// only has to cover how much later than the least-delayed frame (the
// clock offset) a change may arrive: its frame leaves the server after its
// tick's scheduled time, and network jitter adds to that. Two ticks let a
// frame come up to about two tick periods later than the quickest one and
// still be applied before the render time reaches its tick, so the view
// neither jumps nor waits (at 60 Hz, 33 ms behind instead of 100).
const SEGMENTS_DELAY_TICKS = 2;

/** The status of a sample, for the call and for each object. */
const InterpolationStatus = Object.freeze({
  INTERPOLATED: 'interpolated', // between two samples (or a known hold)
  HELD: 'held', // no sample that far: the nearest one, unchanged
  EXTRAPOLATED: 'extrapolated', // past the newest frame, continuing the last step (SEGMENTS: the motion)
});
const { INTERPOLATED, HELD, EXTRAPOLATED } = InterpolationStatus;

// Below this angle (radians, between the two unit quaternions as 4D
// vectors) slerp's weights are 0/0 in floating point: normalized lerp is
// then exact to far below double precision (its error is O(angle^3)).
const NLERP_ANGLE = 1e-6;
// A DELTA this many frame intervals after the previous frame follows an
// idle gap (see InterpolatedRoom).
const GAP_INTERVALS = 1.5;
const INTERVAL_DIFFS = 15; // consecutive frame differences the interval's median is over

/**
 * The local clock's default: nanoseconds since the Unix epoch, as a
 * BigInt, from performance.timeOrigin + performance.now() (monotonic,
 * sub-microsecond; Date.now() has only milliseconds).
 */
function localClockNs() {
  return BigInt(Math.round(performance.timeOrigin * 1e6)) + BigInt(Math.round(performance.now() * 1e6));
}

/** An absolute time in ns as a BigInt, from a BigInt or a Number. */
function toNs(value, name) {
  if (typeof value === 'bigint') return value;
  if (typeof value === 'number' && Number.isFinite(value)) return BigInt(Math.round(value));
  throw new TypeError(`${name} must be nanoseconds (a BigInt or a finite Number), not ${value}`);
}

/** A frame's serverTime ({seconds, nanos} as the client returns it, or BigInt ns) in ns. */
function serverTimeNs(time) {
  if (typeof time === 'bigint') return time;
  if (time && time.seconds !== undefined) {
    return BigInt(time.seconds) * 1000000000n + BigInt(time.nanos || 0);
  }
  throw new TypeError(`a frame's serverTime must be {seconds, nanos} or BigInt ns, not ${time}`);
}

/** A duration in ns (a Number, or null for "estimate it"). */
function duration(value, name, { nullable = false, positive = false } = {}) {
  if (value === null || value === undefined) {
    if (nullable) return null;
    throw new TypeError(`${name} must be nanoseconds`);
  }
  const n = typeof value === 'bigint' ? Number(value) : value;
  if (typeof n !== 'number' || !Number.isFinite(n) || n < 0 || (positive && n === 0)) {
    throw new RangeError(`${name} must be ${positive ? '> 0' : '>= 0'} nanoseconds, not ${value}`);
  }
  return n;
}

function normalized(q) {
  const n = Math.hypot(q.x, q.y, q.z, q.w);
  return { x: q.x / n, y: q.y / n, z: q.z / n, w: q.w / n };
}

function dot(a, b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

/**
 * Spherical linear interpolation from unit quaternion a (u = 0) to b
 * (u = 1), the short way (b's sign flipped when a . b < 0), at constant
 * angular speed; u outside [0, 1] extrapolates along the same rotation.
 * Returns a unit {x, y, z, w}. Nearly equal inputs (a 4D angle below
 * 1e-6 rad) use normalized lerp.
 */
function slerp(a, b, u) {
  let { x: bx, y: by, z: bz, w: bw } = b;
  if (dot(a, b) < 0) {
    bx = -bx; by = -by; bz = -bz; bw = -bw;
  }
  // The angle between a and b as 4D vectors, by atan2: acos(dot) loses
  // half the digits near 0.
  const diff = Math.hypot(bx - a.x, by - a.y, bz - a.z, bw - a.w);
  const total = Math.hypot(bx + a.x, by + a.y, bz + a.z, bw + a.w);
  const theta = 2 * Math.atan2(diff, total);
  let wa = 1 - u;
  let wb = u;
  if (theta >= NLERP_ANGLE) {
    const s = Math.sin(theta);
    wa = Math.sin((1 - u) * theta) / s;
    wb = Math.sin(u * theta) / s;
  }
  return normalized({
    x: wa * a.x + wb * bx, y: wa * a.y + wb * by, z: wa * a.z + wb * bz, w: wa * a.w + wb * bw,
  });
}

/** The index of the last element of sorted `times` <= t, or -1. */
function lastAtOrBefore(times, t) {
  let lo = 0;
  let hi = times.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid + 1;
    else hi = mid;
  }
  return lo - 1;
}

/**
 * One object's samples: increasing times (Numbers, ns after the room's
 * base time) and unit quaternions, each sign-aligned with the one before.
 */
class Track {
  constructor(t, q) {
    this.times = [t];
    this.quats = [q];
  }

  /** The object unchanged until holdT, then q at t. */
  add(holdT, t, q, boundaryT, limit) {
    const last = this.quats[this.quats.length - 1];
    if (holdT > this.times[this.times.length - 1]) {
      this.times.push(holdT);
      this.quats.push(last);
    }
    const aligned = dot(last, q) < 0 ? { x: -q.x, y: -q.y, z: -q.z, w: -q.w } : q;
    if (t === this.times[this.times.length - 1]) {
      this.quats[this.quats.length - 1] = aligned;
    } else {
      this.times.push(t);
      this.quats.push(aligned);
    }
    // Keep one sample at or before the boundary: it holds until the next.
    const drop = Math.max(this.times.length - limit, lastAtOrBefore(this.times, boundaryT));
    if (drop > 0) {
      this.times.splice(0, drop);
      this.quats.splice(0, drop);
    }
  }

  at(t, newestT, maxExtrapolation) {
    const { times, quats } = this;
    const n = times.length;
    if (t < times[0]) return [quats[0], HELD];
    const last = times[n - 1];
    if (t >= last) {
      // Every frame after the last sample left the object unchanged.
      if (t <= newestT) return [quats[n - 1], INTERPOLATED];
      if (maxExtrapolation <= 0) return [quats[n - 1], HELD];
      if (newestT > last || n < 2) return [quats[n - 1], EXTRAPOLATED]; // its last step: none
      const dt = Math.min(t - newestT, maxExtrapolation);
      return [slerp(quats[n - 2], quats[n - 1], 1 + dt / (last - times[n - 2])), EXTRAPOLATED];
    }
    const i = lastAtOrBefore(times, t) + 1; // times[i - 1] <= t < times[i]
    const u = (t - times[i - 1]) / (times[i] - times[i - 1]);
    return [slerp(quats[i - 1], quats[i], u), INTERPOLATED];
  }
}

const negatedQuat = (q) => Object.freeze({ x: -q.x, y: -q.y, z: -q.z, w: -q.w });

/** The same motion with every orientation negated (the same rotations). */
function negatedMotion(m) {
  if (m.type === 'rest') return Object.freeze({ ...m, orientation: negatedQuat(m.orientation) });
  return Object.freeze({ ...m, start: negatedQuat(m.start), target: negatedQuat(m.target) });
}

/**
 * One object's motions from SEGMENTS frames: each applies from its tick
 * (a turn from its origin, where it equals the orientation the motion
 * before it had there; a rest from the frame's tick), so a change that
 * arrives after the render time passed its start still shows the old
 * motion before it. `first` is the tick of the frame the object first came
 * in (since the last SNAPSHOT).
 */
class MotionTrack {
  constructor(tick, motion) {
    this.first = tick;
    this.froms = [];
    this.motions = [];
    this.add(tick, motion, -Infinity, Infinity);
  }

  /**
   * A motion carried by the frame of `tick`: it replaces those that apply
   * from its start on, its sign aligned with the one before it there (so
   * that the track is sign-continuous: smallest-three sends every
   * orientation with its largest component positive).
   */
  add(tick, motion, boundaryTick, limit) {
    const from = motion.type === 'turn' ? motion.origin : tick;
    while (this.froms.length > 0 && this.froms[this.froms.length - 1] >= from) {
      this.froms.pop();
      this.motions.pop();
    }
    const before = this.motions[this.motions.length - 1];
    this.froms.push(from);
    this.motions.push(before !== undefined && dot(motionAt(before, from), motionAt(motion, from)) < 0
      ? negatedMotion(motion) : motion);
    // Keep one motion at or before the boundary: it applies until the next.
    const drop = Math.max(this.froms.length - limit, lastAtOrBefore(this.froms, boundaryTick));
    if (drop > 0) {
      this.froms.splice(0, drop);
      this.motions.splice(0, drop);
    }
  }

  at(tick, newestTick) {
    if (tick < this.first) return [motionAt(this.motions[0], this.first), HELD];
    const i = Math.max(0, lastAtOrBefore(this.froms, tick));
    return [motionAt(this.motions[i], tick), tick <= newestTick ? INTERPOLATED : EXTRAPOLATED];
  }
}

/**
 * A stream's objects as interpolated orientations at a render time.
 *
 *   const view = new InterpolatedRoom();
 *   (async () => { for await (const frame of stream) view.addFrame(frame); })();
 *   // at every display frame:
 *   const { orientations, statuses } = view.sample();
 *
 * Feed it every frame of one subscribe() or sync() stream, in order, with
 * the local time each was received (addFrame); ask it for the orientations
 * at a local render time (sample). Frames are applied as RoomState applies
 * them (a SNAPSHOT replaces everything, history included; removals first,
 * then creations and changes; a removed object disappears at once), and
 * each object keeps its recent samples (serverTime, orientation): at most
 * those of the last `history` frames, plus the one before, which holds
 * until the next.
 *
 * An object absent from a frame did not change: it is held at its
 * previous orientation until that frame's time, so between two frames of
 * which only the first carries it, it is constant, and its next change is
 * interpolated from the last frame before it. Likewise, the server sends
 * nothing while nothing changes (but a heartbeat, an empty DELTA, once per
 * its idle interval): a DELTA that comes more than 1.5 frame intervals
 * after the previous frame holds the objects it changes until one
 * interval before it. (COALESCED frames, which follow frames the server
 * skipped, are interpolated over their whole gap.)
 *
 * Clock offset: local time minus server time, the smallest receivedNs -
 * serverTime over the last `offsetWindow` frames (the least-delayed frame:
 * network jitter only adds to it); setClockOffset() overrides it. The
 * render time in server time is renderLocalNs - offset - delay.
 *
 * SEGMENTS frames (encoding 'FRAME_ENCODING_SEGMENTS', whose objects carry
 * their motion): instead of slerping between frames, each object's motion
 * is evaluated exactly at the render tick, the render time mapped to a
 * fractional tick from the frames' serverTime and tick (the newest frame's
 * tick plus the server time since it over the tick period: tickPeriodNs,
 * or measured from two frames of different ticks since the last
 * SNAPSHOT). A motion applies from its tick (a turn from its origin, a
 * rest from its frame's tick), so a change that arrives late still shows
 * the motion before it until then. The default delay is two tick periods
 * (see SEGMENTS_DELAY_TICKS); maxExtrapolationNs does not apply (a motion
 * is the server's own closed form, not a guess from the last step).
 */
class InterpolatedRoom {
  /**
   * @param {object} [options]
   * @param {number|null} [options.delayNs] how far behind the server to
   *   render; null (default): two frame intervals, the interval being the
   *   median of the last 15 differences between consecutive frames that
   *   carry something (heartbeats left out), or frameIntervalNs. Keep
   *   `history` frames longer than the delay.
   * @param {number} [options.maxExtrapolationNs] past the newest frame: 0
   *   (default) holds every object there; more continues each object's last
   *   step at its speed for at most that long past the newest frame.
   * @param {number|null} [options.frameIntervalNs] the server time between
   *   frames, if known (tick period times frameIntervalTicks); default
   *   estimated.
   * @param {number|null} [options.tickPeriodNs] SEGMENTS: the room's tick
   *   period (1e9 / tickHz), if known; default measured from the frames.
   * @param {number} [options.history] frames of samples kept (default 32).
   * @param {number} [options.offsetWindow] frames the offset's minimum is over (default 64).
   * @param {() => bigint|number} [options.clock] local time in ns (default localClockNs).
   */
  constructor({
    delayNs = null, maxExtrapolationNs = 0, frameIntervalNs = null, tickPeriodNs = null,
    history = 32, offsetWindow = 64, clock = localClockNs,
  } = {}) {
    // Whole nanoseconds, so that the render time in server time is exact.
    const whole = (n) => (n === null ? null : Math.round(n));
    this._fixedDelay = whole(duration(delayNs, 'delayNs', { nullable: true }));
    this._maxExtrapolation = duration(maxExtrapolationNs, 'maxExtrapolationNs');
    this._fixedInterval = whole(duration(frameIntervalNs, 'frameIntervalNs',
      { nullable: true, positive: true }));
    this._fixedTickPeriod = duration(tickPeriodNs, 'tickPeriodNs', { nullable: true, positive: true });
    this._measuredTickPeriod = null;
    if (!Number.isInteger(history) || history < 2) {
      throw new RangeError(`history must be at least 2 frames, not ${history}`);
    }
    if (!Number.isInteger(offsetWindow) || offsetWindow < 1) {
      throw new RangeError(`offsetWindow must be at least 1 frame, not ${offsetWindow}`);
    }
    this._history = history;
    this._offsetWindow = offsetWindow;
    this._clock = clock;
    this._arrivals = []; // received - serverTime (BigInt), per frame
    this._fixedOffset = null;
    this._diffs = []; // between frames that carry something (Numbers)
    this._lastContentNs = null;
    this._base = null; // a server time (BigInt): internal times are Numbers after it
    this.clear();
  }

  /**
   * Forgets the objects and frames (for a new stream); keeps the offset's,
   * interval's and tick period's measurements.
   */
  clear() {
    this._tracks = new Map(); // object id -> Track (PROTO, COMPACT frames)
    this._motionTracks = new Map(); // object id -> MotionTrack (SEGMENTS frames)
    this._segments = false; // a SEGMENTS frame came since the last SNAPSHOT
    this._frameTimes = []; // since the last SNAPSHOT, at most `history`
    this._frameTicks = []; // their ticks (Numbers)
    this._tickAnchor = null; // the first frame since the last SNAPSHOT: {tick, ns}
    this._tick = 0;
    this._newestNs = null;
  }

  /**
   * Applies one frame ({kind, tick, serverTime, objects, removedObjectIds},
   * as the client returns it), received at local time receivedNs (default:
   * the clock, now). Frames must come in order of server time (a SNAPSHOT
   * may start again anywhere); a RangeError otherwise.
   */
  addFrame(frame, receivedNs) {
    const ns = serverTimeNs(frame.serverTime);
    const snapshot = frame.kind === SNAPSHOT;
    if (this._newestNs !== null && ns < this._newestNs && !snapshot) {
      throw new RangeError(`frame at ${ns} ns is older than the previous one (${this._newestNs} ns)`);
    }
    const received = toNs(receivedNs === undefined || receivedNs === null ? this._clock() : receivedNs,
      'receivedNs');
    this._arrivals.push(received - ns);
    if (this._arrivals.length > this._offsetWindow) this._arrivals.shift();
    if (this._base === null) this._base = ns;
    const t = Number(ns - this._base);
    const objects = frame.objects || [];
    const removed = frame.removedObjectIds || [];
    if (snapshot || objects.length > 0 || removed.length > 0) {
      if (this._lastContentNs !== null && ns > this._lastContentNs) {
        this._diffs.push(Number(ns - this._lastContentNs));
        if (this._diffs.length > INTERVAL_DIFFS) this._diffs.shift();
      }
      this._lastContentNs = ns;
    }
    if (snapshot) this.clear();
    const previous = this._newestNs === null ? null : Number(this._newestNs - this._base);
    let hold = previous;
    const interval = this.frameIntervalNs;
    if (frame.kind === DELTA && previous !== null && interval !== null
        && t - previous > GAP_INTERVALS * interval) {
      hold = t - interval; // idle until the frame slot before this one
    }
    const tick = Number(frame.tick);
    if (frame.encoding === SEGMENTS) this._segments = true;
    if (this._tickAnchor === null) {
      this._tickAnchor = { tick, ns };
    } else if (tick > this._tickAnchor.tick) {
      this._measuredTickPeriod = Number(ns - this._tickAnchor.ns) / (tick - this._tickAnchor.tick);
    }
    this._frameTimes.push(t);
    this._frameTicks.push(tick);
    if (this._frameTimes.length > this._history) {
      this._frameTimes.shift();
      this._frameTicks.shift();
    }
    const boundary = this._frameTimes[0];
    const boundaryTick = this._frameTicks[0];
    const limit = 2 * this._history + 1;
    for (const objectId of removed) {
      this._tracks.delete(objectId);
      this._motionTracks.delete(objectId);
    }
    for (const o of objects) {
      if (o.motion) {
        const track = this._motionTracks.get(o.objectId);
        if (track === undefined) this._motionTracks.set(o.objectId, new MotionTrack(tick, o.motion));
        else track.add(tick, o.motion, boundaryTick, limit);
        continue;
      }
      const q = normalized(o.orientation);
      const track = this._tracks.get(o.objectId);
      if (track === undefined) this._tracks.set(o.objectId, new Track(t, q));
      else track.add(hold, t, q, boundary, limit);
    }
    this._tick = frame.tick;
    this._newestNs = ns;
  }

  /**
   * Fixes local time minus server time (ns, BigInt or Number), e.g. from a
   * clock sync of your own; null goes back to the estimate from the frames.
   */
  setClockOffset(offsetNs) {
    this._fixedOffset = offsetNs === null || offsetNs === undefined ? null : toNs(offsetNs, 'offsetNs');
  }

  /**
   * Local time minus server time (BigInt ns): the one set, else the
   * smallest over the recent frames; null before any frame.
   */
  get clockOffsetNs() {
    if (this._fixedOffset !== null) return this._fixedOffset;
    if (this._arrivals.length === 0) return null;
    return this._arrivals.reduce((a, b) => (b < a ? b : a));
  }

  /**
   * The server time between frames (Number ns): the one given, else the
   * median of the recent differences; null before two frames.
   */
  get frameIntervalNs() {
    if (this._fixedInterval !== null) return this._fixedInterval;
    if (this._diffs.length === 0) return null;
    const sorted = [...this._diffs].sort((a, b) => a - b);
    return sorted[(sorted.length - 1) >> 1];
  }

  /**
   * The room's tick period (Number ns): the one given, else the server
   * time over the ticks between the first frame since the last SNAPSHOT
   * and the newest (or an earlier stream's measure); null before that.
   */
  get tickPeriodNs() {
    return this._fixedTickPeriod ?? this._measuredTickPeriod;
  }

  /** Whether the stream's frames are SEGMENTS frames (motions evaluated per tick). */
  get segments() {
    return this._segments;
  }

  /**
   * How far behind the server sample() renders (Number ns): the one given,
   * else two frame intervals (0 while the interval is unknown); for a
   * SEGMENTS stream, two tick periods (0 while the period is unknown).
   */
  get delayNs() {
    if (this._fixedDelay !== null) return this._fixedDelay;
    if (this._segments) {
      const period = this.tickPeriodNs;
      return period === null ? 0 : Math.round(SEGMENTS_DELAY_TICKS * period);
    }
    const interval = this.frameIntervalNs;
    return interval === null ? 0 : 2 * interval;
  }

  /** The server time of the last frame added (BigInt ns), or null. */
  get newestServerNs() {
    return this._newestNs;
  }

  /** The tick of the last frame added; 0 before the first. */
  get tick() {
    return this._tick;
  }

  has(objectId) {
    return this._tracks.has(objectId) || this._motionTracks.has(objectId);
  }

  get size() {
    return this._tracks.size + this._motionTracks.size;
  }

  /**
   * Every object's orientation at server time renderLocalNs - clock offset
   * - delay (renderLocalNs: BigInt or Number ns; default the clock, now).
   * Returns {renderServerNs, status, orientations, statuses}:
   * renderServerNs the server time shown (BigInt ns, null before any
   * frame); status where that time is in the stream's window (HELD before
   * its oldest kept frame, or before any frame, and past its newest without
   * extrapolation; EXTRAPOLATED past the newest with maxExtrapolationNs >
   * 0; else INTERPOLATED); orientations a Map from object id to {x, y, z,
   * w}; statuses a Map from object id to its own status (HELD also for one
   * created after the render time, shown as it first appeared); renderTick
   * the render time as a fractional tick (null while the tick period is
   * unknown).
   *
   * With SEGMENTS frames each object is its motion at renderTick, and the
   * statuses say: INTERPOLATED at or before the newest frame's tick (the
   * motion the stream holds for that tick, exact up to the frame's
   * maxErrorDeg); EXTRAPOLATED past it (the motion continued beyond what
   * the stream has confirmed: still exact unless a change is on its way;
   * between the heartbeats of a quiet stream, which sends nothing while
   * motions stay the same, this is the usual case); HELD before the oldest
   * kept frame (status; an object: before the frame it first came in,
   * shown as it was there), before any frame, and everywhere (at the newest
   * frame's tick) while the tick period is still unknown.
   */
  sample(renderLocalNs) {
    const offset = this.clockOffsetNs;
    if (offset === null) {
      return {
        renderServerNs: null, status: HELD, orientations: new Map(), statuses: new Map(), renderTick: null,
      };
    }
    const local = toNs(renderLocalNs === undefined || renderLocalNs === null ? this._clock() : renderLocalNs,
      'renderLocalNs');
    return this._sampleAt(local - offset, this.delayNs);
  }

  /**
   * Every object's orientation at a server time (BigInt or Number ns since
   * the epoch, or {seconds, nanos}), without offset or delay; as sample().
   */
  sampleAtServer(serverNs) {
    const ns = typeof serverNs === 'object' && serverNs !== null ? serverTimeNs(serverNs)
      : toNs(serverNs, 'serverNs');
    return this._sampleAt(ns, 0);
  }

  // At server time ns (BigInt) minus delay (whole Number ns).
  _sampleAt(ns, delay) {
    const renderServerNs = ns - BigInt(delay);
    const orientations = new Map();
    const statuses = new Map();
    if (this._newestNs === null) {
      return {
        renderServerNs, status: HELD, orientations, statuses, renderTick: null,
      };
    }
    const t = Number(ns - this._base) - delay;
    const newest = Number(this._newestNs - this._base);
    const period = this.tickPeriodNs;
    const newestTick = this._frameTicks[this._frameTicks.length - 1];
    const renderTick = period === null ? null
      : newestTick + Number(renderServerNs - this._newestNs) / period;
    let status = INTERPOLATED;
    if (this._segments) {
      if (renderTick === null || renderTick < this._frameTicks[0]) status = HELD;
      else if (renderTick > newestTick) status = EXTRAPOLATED;
    } else if (t < this._frameTimes[0]) {
      status = HELD;
    } else if (t > newest) {
      status = this._maxExtrapolation > 0 ? EXTRAPOLATED : HELD;
    }
    for (const [objectId, track] of this._tracks) {
      const [q, s] = track.at(t, newest, this._maxExtrapolation);
      orientations.set(objectId, q);
      statuses.set(objectId, s);
    }
    for (const [objectId, track] of this._motionTracks) {
      const [q, s] = renderTick === null ? [track.at(newestTick, newestTick)[0], HELD]
        : track.at(renderTick, newestTick);
      orientations.set(objectId, q);
      statuses.set(objectId, s);
    }
    return {
      renderServerNs, status, orientations, statuses, renderTick,
    };
  }
}

module.exports = {
  InterpolatedRoom, InterpolationStatus, slerp, localClockNs,
};
