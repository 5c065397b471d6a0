'use strict';
// Decoding SEGMENTS frames (rotsync.v1.SegmentsFrame): each object's motion
// (at rest at an orientation, or a turn evaluated tick by tick with a closed
// form), sent when it changes, so that a steady turn is sent once.
//
// The wire format is the one proto/rotsync/v1/rotsync.proto states at
// SegmentsFrame (normative). Index lists, the index table and smallest-three
// orientations are COMPACT's (src/compact.js, reused here); component_bits
// 32 sends orientations as four little-endian float32s x, y, z, w, sign
// kept. A turn's record (SegmentsFrame.turns) is varint k0 (the turn's step
// at the frame's tick), varint 2 n + negate, float32 f.
//
// Decoding is strict and atomic, as COMPACT's: every length, index and
// count is checked against the bytes at hand before anything is built, a
// malformed payload throws a SegmentsFrameError naming the field, and a
// frame that fails changes nothing the decoder holds.
//
// A SegmentsDecoder belongs to one stream: feed it that stream's frames in
// order (FrameStream does, as it hands them out).

const {
  CompactFrameError, TableUpdate, bytesOf, readVarint, checkLength, indexRuns, decodeOrientations,
  MIN_COMPONENT_BITS, MAX_COMPONENT_BITS,
} = require('./compact');

const FLOAT_COMPONENT_BITS = 32;
const FLOAT_BYTES = 16; // one orientation of four float32s
const MAX_STEPS = 0x7fffffff;
const SNAPSHOT = 'FRAME_KIND_SNAPSHOT';
const SEGMENTS = 'FRAME_ENCODING_SEGMENTS';
// Below this angle (radians, between start and target as 4-vectors) a turn
// is evaluated by normalised lerp, as the proto (and the server) do.
const NLERP_ANGLE = 1e-6;

/**
 * A SEGMENTS frame that does not follow rotsync.v1.SegmentsFrame (a bug in
 * the server, or corrupted data). A CompactFrameError too (the client's
 * frame error type: code that catches that catches this). The stream it
 * came from cannot be decoded further.
 */
class SegmentsFrameError extends CompactFrameError {
  constructor(message) {
    super(message);
    this.name = 'SegmentsFrameError';
    this.code = 'ERR_ROTSYNC_SEGMENTS_FRAME';
  }
}

/** err as a SegmentsFrameError when it is a plain CompactFrameError (from the shared helpers). */
function asSegmentsError(err) {
  if (err instanceof CompactFrameError && !(err instanceof SegmentsFrameError)) {
    const e = new SegmentsFrameError(err.message);
    e.stack = err.stack.replace(/^CompactFrameError/, 'SegmentsFrameError');
    return e;
  }
  return err;
}

function checkSegmentsBits(componentBits) {
  if (componentBits === FLOAT_COMPONENT_BITS) return;
  if (!Number.isInteger(componentBits)
      || componentBits < MIN_COMPONENT_BITS || componentBits > MAX_COMPONENT_BITS) {
    throw new SegmentsFrameError(`componentBits is ${componentBits}, not within `
      + `${MIN_COMPONENT_BITS}..${MAX_COMPONENT_BITS} or ${FLOAT_COMPONENT_BITS}`);
  }
}

/**
 * `count` orientations of a SEGMENTS field (`name`): smallest-three at 4..16
 * bits (src/compact.js), or four float32s each at 32, normalised (zero or
 * non-finite floats, which no encoder makes, are refused, as the C++ and
 * Python readers refuse them). The bytes must be exactly what `count` takes.
 */
function decodeSegmentOrientations(bytes, count, componentBits, name) {
  try {
    return segmentOrientations(bytes, count, componentBits, name);
  } catch (err) {
    throw asSegmentsError(err);
  }
}

function segmentOrientations(bytes, count, componentBits, name) {
  checkSegmentsBits(componentBits);
  if (componentBits !== FLOAT_COMPONENT_BITS) {
    return decodeOrientations(bytes, count, componentBits, name);
  }
  const data = bytesOf(bytes, name);
  checkLength(data, count * FLOAT_BYTES, count, '32-bit float components', name);
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  const out = new Array(count);
  for (let j = 0; j < count; j += 1) {
    const at = j * FLOAT_BYTES;
    const x = view.getFloat32(at, true);
    const y = view.getFloat32(at + 4, true);
    const z = view.getFloat32(at + 8, true);
    const w = view.getFloat32(at + 12, true);
    const norm = Math.hypot(x, y, z, w);
    if (!(norm >= 1e-3) || !Number.isFinite(norm)) {
      throw new SegmentsFrameError(`${name}: orientation ${j} is (${x}, ${y}, ${z}, ${w}), `
        + `not a rotation (not finite, or of length ${norm})`);
    }
    out[j] = { x: x / norm, y: y / norm, z: z / norm, w: w / norm };
  }
  return out;
}

/**
 * `count` turn records from SegmentsFrame.turns: [{stepNow (k0), steps,
 * negate, fraction}]. Throws for a truncated or over-long varint, steps
 * outside 1..2^31-1, a truncated fraction, a fraction that is not finite
 * and positive, a k0 past 2^53 (no tick is), and bytes left over.
 */
function decodeTurnRecords(bytes, count) {
  try {
    return turnRecords(bytes, count);
  } catch (err) {
    throw asSegmentsError(err);
  }
}

function turnRecords(bytes, count) {
  const data = bytesOf(bytes, 'turns');
  // Each record takes at least 6 bytes: a bound before the loop.
  if (data.length < 6 * count) {
    throw new SegmentsFrameError(`turns: ${data.length} bytes, too short for ${count} turn `
      + `records (at least ${6 * count} bytes)`);
  }
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  const out = new Array(count);
  let pos = 0;
  for (let j = 0; j < count; j += 1) {
    let stepNow;
    let steps2;
    [stepNow, pos] = readVarint(data, pos, `turns: record ${j}'s k0`);
    [steps2, pos] = readVarint(data, pos, `turns: record ${j}'s steps`);
    if (!Number.isSafeInteger(stepNow)) {
      throw new SegmentsFrameError(`turns: record ${j}'s k0 (${stepNow}) is past 2^53`);
    }
    const steps = Math.floor(steps2 / 2);
    if (steps < 1 || steps > MAX_STEPS) {
      throw new SegmentsFrameError(`turns: record ${j}'s steps is ${steps}, not within 1..${MAX_STEPS}`);
    }
    if (data.length - pos < 4) {
      throw new SegmentsFrameError(`turns: record ${j}'s fraction is truncated (the bytes end after ${data.length})`);
    }
    const fraction = view.getFloat32(pos, true);
    pos += 4;
    if (!(Number.isFinite(fraction) && fraction > 0)) {
      throw new SegmentsFrameError(`turns: record ${j}'s fraction is ${fraction}, not finite and positive`);
    }
    out[j] = { stepNow, steps, negate: steps2 % 2 === 1, fraction };
  }
  if (pos !== data.length) {
    throw new SegmentsFrameError(`turns: ${data.length - pos} bytes left after ${count} turn records`);
  }
  return out;
}

/** A turn's orientation at 4D fraction x of its arc, as the proto's closed form (no sign flip). */
function turnSlerp(s, t, x) {
  const dot = Math.min(1, Math.max(-1, s.x * t.x + s.y * t.y + s.z * t.z + s.w * t.w));
  const a = Math.acos(dot);
  let ws = 1 - x;
  let wt = x;
  if (a >= NLERP_ANGLE) {
    const sa = Math.sin(a);
    ws = Math.sin((1 - x) * a) / sa;
    wt = Math.sin(x * a) / sa;
  }
  const q = {
    x: ws * s.x + wt * t.x, y: ws * s.y + wt * t.y, z: ws * s.z + wt * t.z, w: ws * s.w + wt * t.w,
  };
  const n = Math.hypot(q.x, q.y, q.z, q.w);
  return n > 0 ? { x: q.x / n, y: q.y / n, z: q.z / n, w: q.w / n } : t;
}

/**
 * A motion's orientation at a tick (a Number; fractional ticks allowed, for
 * rendering between them). Motions are {type: 'rest', orientation} or
 * {type: 'turn', origin, start, target, fraction, steps}: with k = tick -
 * origin, a turn is `start` for k <= 0, exactly `target` for k >= steps,
 * else slerp(start, target, k * fraction) (at a fractional k, the fraction
 * capped at 1). At whole ticks this is the server's closed form
 * (wire::turn_at_tick), operation for operation.
 */
function motionAt(motion, tick) {
  if (motion.type === 'rest') return motion.orientation;
  const k = tick - motion.origin;
  if (k <= 0) return motion.start;
  if (k >= motion.steps) return motion.target;
  const x = k * motion.fraction;
  return turnSlerp(motion.start, motion.target, Number.isInteger(k) ? x : Math.min(1, x));
}

const negated = (q) => ({ x: -q.x, y: -q.y, z: -q.z, w: -q.w });

/**
 * One stream's SEGMENTS state: the index table (index -> object id, as
 * COMPACT's) and every held object's motion.
 *
 * decode(frame) applies a frame as the client receives it (camelCase, as
 * proto-loader gives it) and returns it as the client hands frames out:
 * objects [{objectId, orientation, euler: null, motion}] for the objects
 * whose motion the frame carries (orientation: the motion at the frame's
 * tick, so that RoomState sees changes), removedObjectIds, segments null,
 * plus componentBits, maxErrorDeg (the bound at every tick, in degrees) and
 * encoding 'FRAME_ENCODING_SEGMENTS'. Motions are frozen objects (see
 * motionAt), safe to keep. A frame without segments (PROTO) is returned as
 * it is.
 *
 * Between frames, orientationAt(objectId, tick) and orientationsAt(tick)
 * evaluate the held motions at any tick, whole or fractional: that is what
 * the encoding is for (a turn sends nothing more until it changes).
 *
 * The state must follow every frame of the stream, in order, from its
 * first (a SNAPSHOT, which replaces it), or, for a resumed stream, from a
 * copy of the previous stream's decoder as it was after the frame resumed
 * from (the first frame is then COALESCED against it, or a SNAPSHOT).
 */
class SegmentsDecoder {
  constructor() {
    this._ids = new Map(); // index -> object id
    this._motions = new Map(); // object id -> motion, for every id of the table
    this.componentBits = undefined; // of the last SEGMENTS frame decoded
    this.maxErrorDeg = undefined;
    this.tick = undefined; // of that frame (a Number)
  }

  /** The table, index -> object id. Do not modify it. */
  get table() {
    return this._ids;
  }

  /** Every held object's motion: a Map from object id to a frozen motion. Do not modify it. */
  get motions() {
    return this._motions;
  }

  /** How many objects are held. */
  get size() {
    return this._motions.size;
  }

  /** The object's orientation at `tick` (a Number, fractional allowed), or undefined if it is not held. */
  orientationAt(objectId, tick) {
    const motion = this._motions.get(objectId);
    return motion === undefined ? undefined : motionAt(motion, tick);
  }

  /** Every held object's orientation at `tick`: a Map from object id to {x, y, z, w}. */
  orientationsAt(tick) {
    const out = new Map();
    for (const [objectId, motion] of this._motions) out.set(objectId, motionAt(motion, tick));
    return out;
  }

  /**
   * A new decoder with a copy of this one's table and motions: what a
   * resumed SEGMENTS stream starts from (subscribe(roomId, {decoder:
   * previous.decoder, ...}) makes one), so that the two never share state.
   */
  copy() {
    const other = new SegmentsDecoder();
    other._ids = new Map(this._ids);
    other._motions = new Map(this._motions); // motions are frozen: shared
    other.componentBits = this.componentBits;
    other.maxErrorDeg = this.maxErrorDeg;
    other.tick = this.tick;
    return other;
  }

  /** Forgets everything (a new stream that does not resume). */
  reset() {
    this._ids = new Map();
    this._motions = new Map();
    this.componentBits = undefined;
    this.maxErrorDeg = undefined;
    this.tick = undefined;
  }

  /** See the class. Throws a SegmentsFrameError, leaving the state as it was. */
  decode(frame) {
    const s = frame.segments;
    if (s === undefined || s === null) {
      if (frame.compact) {
        throw new SegmentsFrameError('a COMPACT frame (compact set): decode it with a CompactDecoder');
      }
      if (frame.kind === SNAPSHOT) this.reset(); // a PROTO snapshot: nothing held
      return frame;
    }
    try {
      return this._decode(frame, s);
    } catch (err) {
      throw asSegmentsError(err);
    }
  }

  _decode(frame, s) {
    if ((frame.objects && frame.objects.length)
        || (frame.removedObjectIds && frame.removedObjectIds.length)) {
      throw new SegmentsFrameError('a frame with segments must not also carry objects or removedObjectIds');
    }
    const tick = Number(frame.tick);
    if (!Number.isSafeInteger(tick) || tick < 0) {
      throw new SegmentsFrameError(`tick is ${frame.tick}, not a whole number of ticks below 2^53`);
    }
    const componentBits = Number(s.componentBits);
    checkSegmentsBits(componentBits);
    const maxErrorDeg = Number(s.maxErrorDeg);
    if (!(Number.isFinite(maxErrorDeg) && maxErrorDeg > 0)) {
      throw new SegmentsFrameError(`maxErrorDeg is ${s.maxErrorDeg}, not a positive finite `
        + 'number of degrees');
    }
    const removedRuns = indexRuns(s.removed, 'removed');
    const restedRuns = indexRuns(s.rested, 'rested');
    const turningRuns = indexRuns(s.turning, 'turning');
    // Counts are checked against the bytes (orientations first) before a
    // list is expanded, so a huge run costs nothing.
    const restCount = restedRuns.reduce((n, run) => n + run.count, 0);
    const turnCount = turningRuns.reduce((n, run) => n + run.count, 0);
    const rests = decodeSegmentOrientations(s.restOrientations, restCount, componentBits,
      'restOrientations');
    const ends = decodeSegmentOrientations(s.turnOrientations, 2 * turnCount, componentBits,
      'turnOrientations');
    const records = decodeTurnRecords(s.turns, turnCount);

    const snapshot = frame.kind === SNAPSHOT;
    const update = new TableUpdate(this._ids, snapshot, removedRuns, s.indexEntries);
    const floats = componentBits === FLOAT_COMPONENT_BITS;
    const carried = new Map(); // index -> [object id, motion]
    const carry = (i, field, motion) => {
      const objectId = update.idOf(i, field);
      if (carried.has(i)) {
        throw new SegmentsFrameError(`${field}: index ${i} is also in rested`);
      }
      carried.set(i, [objectId, Object.freeze(motion)]);
    };
    let j = 0;
    for (const { first, count } of restedRuns) {
      for (let i = first; i < first + count; i += 1) {
        carry(i, 'rested', { type: 'rest', orientation: Object.freeze(rests[j]) });
        j += 1;
      }
    }
    j = 0;
    for (const { first, count } of turningRuns) {
      for (let i = first; i < first + count; i += 1) {
        const r = records[j];
        // A turn started at tick T is at step 1 there: at most one past the
        // tick (origin -1 for a turn of tick 0).
        if (r.stepNow > tick + 1) {
          throw new SegmentsFrameError(`turns: record ${j}'s step ${r.stepNow} is past tick ${tick} + 1`);
        }
        // Smallest-three loses the sign: the negate bit gives t the sign the
        // turn needs against s as decoded. Floats keep their signs.
        const target = r.negate && !floats ? negated(ends[2 * j + 1]) : ends[2 * j + 1];
        carry(i, 'turning', {
          type: 'turn',
          origin: tick - r.stepNow,
          start: Object.freeze(ends[2 * j]),
          target: Object.freeze(target),
          fraction: r.fraction,
          steps: r.steps,
        });
        j += 1;
      }
    }
    // The table after the frame names each object once, and a new object
    // (an index entered for another id than the one held) comes with its
    // first motion.
    const indexOf = new Map();
    for (const [i, objectId] of update.entries) {
      if (update.kept(i) === objectId) continue; // the same object, entered again
      if (update.kept(i) !== undefined) {
        throw new SegmentsFrameError(`indexEntries: index ${i} is given to ${JSON.stringify(objectId)} `
          + `while ${JSON.stringify(update.kept(i))} holds it (it is not in removed)`);
      }
      if (!carried.has(i)) {
        throw new SegmentsFrameError(`indexEntries: index ${i} (object ${JSON.stringify(objectId)}) `
          + 'comes without a motion in rested or turning');
      }
      indexOf.set(objectId, i);
    }
    if (indexOf.size > 0) {
      for (const [i, objectId] of update.base) {
        if (indexOf.has(objectId) && indexOf.get(objectId) !== i && update.kept(i) === objectId) {
          throw new SegmentsFrameError(`indexEntries: object ${JSON.stringify(objectId)} is given `
            + `index ${indexOf.get(objectId)} while it holds index ${i} (not in removed)`);
        }
      }
    }
    const seen = new Set();
    for (const [i, [objectId]] of carried) {
      if (seen.has(objectId)) {
        throw new SegmentsFrameError(`object ${JSON.stringify(objectId)} (index ${i}) has two motions`);
      }
      seen.add(objectId);
    }

    // Commit: nothing above changed the state.
    const removed = update.removedIds();
    const motions = snapshot ? new Map() : this._motions;
    for (const objectId of removed) motions.delete(objectId);
    const objects = [];
    for (const i of [...carried.keys()].sort((a, b) => a - b)) {
      const [objectId, motion] = carried.get(i);
      motions.set(objectId, motion);
      objects.push({ objectId, orientation: motionAt(motion, tick), euler: null, motion });
    }
    this._ids = update.commit();
    this._motions = motions;
    this.componentBits = componentBits;
    this.maxErrorDeg = maxErrorDeg;
    this.tick = tick;
    return {
      ...frame,
      objects,
      removedObjectIds: removed,
      segments: null,
      componentBits,
      maxErrorDeg,
      encoding: SEGMENTS,
    };
  }
}

module.exports = {
  SegmentsDecoder,
  SegmentsFrameError,
  motionAt,
  decodeSegmentOrientations,
  decodeTurnRecords,
  FLOAT_COMPONENT_BITS,
};
