'use strict';
// Decoding COMPACT frames (rotsync.v1.CompactFrame) into the frames PROTO
// subscriptions give: objects by id with {x, y, z, w} orientations, removed
// ids.
//
// The wire format is the one proto/rotsync/v1/rotsync.proto states at
// CompactFrame (normative): objects are named by a room-scoped index, which
// a per-stream table maps to object ids; index lists are varint pairs (gap,
// extra); orientations are smallest-three, 2 + 3 * componentBits bits each,
// packed least significant bit first.
//
// Decoding is strict: every length, index and count is checked against the
// bytes at hand before anything is built, so a malformed payload throws a
// CompactFrameError (naming the field and what is wrong) instead of giving
// garbage, and the work is bounded by the payload's size whatever it
// claims. A frame that fails changes nothing in the decoder's table.
//
// A CompactDecoder belongs to one stream: feed it that stream's frames in
// order (FrameStream does, as it hands them out).

const MIN_COMPONENT_BITS = 4;
const MAX_COMPONENT_BITS = 16;
const MAX_INDEX = 2 ** 32 - 1; // CompactIndexEntry.index is a uint32
const MAX_VARINT_BYTES = 10; // a 64-bit varint
const SNAPSHOT = 'FRAME_KIND_SNAPSHOT';
const INV_SQRT2 = 1 / Math.sqrt(2);

/**
 * A COMPACT frame that does not follow rotsync.v1.CompactFrame (a bug in the
 * server, or corrupted data). The stream it came from cannot be decoded
 * further: its index table may no longer match the server's.
 */
class CompactFrameError extends Error {
  constructor(message) {
    super(message);
    this.name = 'CompactFrameError';
    this.code = 'ERR_ROTSYNC_COMPACT_FRAME';
  }
}

function bytesOf(value, name) {
  if (value === undefined || value === null) return new Uint8Array(0);
  if (value instanceof Uint8Array) return value; // Buffers too
  if (Array.isArray(value)) return Uint8Array.from(value);
  throw new CompactFrameError(`${name} is not bytes (a Buffer or Uint8Array)`);
}

// [value, next position] of the varint at data[pos]. Values past 2^53 lose
// precision, but every such value is past MAX_INDEX, which callers refuse.
function readVarint(data, pos, name) {
  let value = 0;
  for (let i = 0; i < MAX_VARINT_BYTES; i += 1) {
    if (pos + i >= data.length) {
      throw new CompactFrameError(`${name}: truncated varint at byte ${pos} (the bytes end inside it)`);
    }
    const b = data[pos + i];
    value += (b & 0x7f) * 2 ** (7 * i);
    if (b < 0x80) return [value, pos + i + 1];
  }
  throw new CompactFrameError(`${name}: varint at byte ${pos} is longer than ${MAX_VARINT_BYTES} bytes`);
}

/**
 * The runs of an index list (bytes of varint pairs (gap, extra)) as
 * [{first, count}], in increasing order, not expanded. Throws a
 * CompactFrameError for a truncated varint, a pair cut in half, or an index
 * past MAX_INDEX (which a decoder of 32-bit indexes would wrap into a list
 * that is not strictly increasing).
 */
function indexRuns(bytes, name = 'index list') {
  const data = bytesOf(bytes, name);
  const runs = [];
  let pos = 0;
  let end = 0; // the previous run's last index + 1 (0 before the first)
  while (pos < data.length) {
    let gap;
    let extra;
    [gap, pos] = readVarint(data, pos, name);
    if (pos >= data.length) {
      throw new CompactFrameError(`${name}: run ${runs.length} has a gap but no extra `
        + `(the bytes end after ${data.length})`);
    }
    [extra, pos] = readVarint(data, pos, name);
    const first = end + gap;
    const last = first + extra;
    if (last > MAX_INDEX) {
      throw new CompactFrameError(`${name}: run ${runs.length} (gap ${gap}, extra ${extra}) `
        + `reaches index ${last}, past the largest index ${MAX_INDEX}: the list is not `
        + 'strictly increasing in 32-bit indexes');
    }
    runs.push({ first, count: extra + 1 });
    end = last + 1;
  }
  return runs;
}

/**
 * Every index of an index list, in increasing order. Only for lists whose
 * length is bounded otherwise (the decoder never expands a list before
 * checking its count); see indexRuns.
 */
function decodeIndexList(bytes, name = 'index list') {
  const out = [];
  for (const { first, count } of indexRuns(bytes, name)) {
    for (let i = first; i < first + count; i += 1) out.push(i);
  }
  return out;
}

/** Bytes that `count` packed orientations of `componentBits` take. */
function orientationBytes(count, componentBits) {
  return Math.ceil((count * (2 + 3 * componentBits)) / 8);
}

function checkBits(componentBits) {
  if (!Number.isInteger(componentBits)
      || componentBits < MIN_COMPONENT_BITS || componentBits > MAX_COMPONENT_BITS) {
    throw new CompactFrameError(`componentBits is ${componentBits}, not within `
      + `${MIN_COMPONENT_BITS}..${MAX_COMPONENT_BITS}`);
  }
}

/**
 * Throws unless `data` has exactly `need` bytes, the size of `count`
 * orientations of `what` (e.g. "10-bit components"), naming the field.
 */
function checkLength(data, need, count, what, name) {
  if (data.length < need) {
    throw new CompactFrameError(`${name}: ${data.length} bytes, too short for ${count} `
      + `orientations of ${what} (${need} bytes)`);
  }
  if (data.length > need) {
    throw new CompactFrameError(`${name}: ${data.length} bytes, ${data.length - need} more `
      + `than ${count} orientations of ${what} take (${need} bytes)`);
  }
}

/**
 * `count` smallest-three orientations from their packed bytes (the field
 * `name`), each a unit quaternion {x, y, z, w}. `bytes` must hold exactly
 * orientationBytes(count, componentBits) bytes; that is checked before
 * anything is decoded, so `count` may come from an unchecked index list.
 */
function decodeOrientations(bytes, count, componentBits, name = 'orientations') {
  checkBits(componentBits);
  const data = bytesOf(bytes, name);
  checkLength(data, orientationBytes(count, componentBits), count,
    `${componentBits}-bit components`, name);
  const mask = 2 ** componentBits - 1;
  const scale = 2 / mask;
  // A bit accumulator: at most 16 + 7 bits are held at once.
  let acc = 0;
  let held = 0;
  let pos = 0;
  const take = (n) => {
    while (held < n) {
      acc |= data[pos] << held;
      pos += 1;
      held += 8;
    }
    const value = acc & ((1 << n) - 1);
    acc >>>= n;
    held -= n;
    return value;
  };
  const out = new Array(count);
  const q = [0, 0, 0, 0];
  for (let j = 0; j < count; j += 1) {
    const largest = take(2);
    let squares = 0;
    for (let k = 0; k < 4; k += 1) {
      if (k === largest) continue;
      const c = (take(componentBits) * scale - 1) * INV_SQRT2;
      q[k] = c;
      squares += c * c;
    }
    q[largest] = Math.sqrt(Math.max(0, 1 - squares));
    // Only bits no encoder makes (three components whose squares sum past
    // 1) give a non-unit result; normalised, it is still a rotation.
    const norm = Math.sqrt(squares + q[largest] * q[largest]);
    out[j] = { x: q[0] / norm, y: q[1] / norm, z: q[2] / norm, w: q[3] / norm };
  }
  return out;
}

/**
 * The index table a frame leads to, checked but not yet applied (shared by
 * the COMPACT and SEGMENTS decoders): `table` (the one held; none for a
 * SNAPSHOT) less the indexes of `removedRuns` it holds, plus
 * `indexEntries` (the frame's CompactIndexEntry list). The constructor
 * checks the entries (an index given twice, an empty id); idOf() an index
 * the frame names; commit() makes the result the table, without copying
 * the held one. Until commit() nothing is changed, so a frame that fails
 * leaves the table as it was.
 */
class TableUpdate {
  constructor(table, snapshot, removedRuns, indexEntries) {
    this.base = snapshot ? new Map() : table;
    this.gone = []; // indexes of base the frame removes, in order
    for (const { first, count: n } of removedRuns) {
      if (n <= this.base.size) {
        for (let i = first; i < first + n; i += 1) if (this.base.has(i)) this.gone.push(i);
      } else { // a long run: look the table up instead of the run
        const inRun = [...this.base.keys()].filter((i) => i >= first && i < first + n);
        this.gone.push(...inRun.sort((a, b) => a - b));
      }
    }
    this.goneSet = new Set(this.gone);
    this.entries = new Map(); // index -> object id
    for (const e of indexEntries || []) {
      const index = Number(e.index);
      if (this.entries.has(index)) throw new CompactFrameError(`indexEntries: index ${index} is given twice`);
      if (!e.objectId) throw new CompactFrameError(`indexEntries: index ${index} has an empty objectId`);
      this.entries.set(index, e.objectId);
    }
  }

  /** The object id of index i after the frame; throws, naming `field`, for one without an entry. */
  idOf(i, field) {
    let objectId = this.entries.get(i);
    if (objectId === undefined && !this.goneSet.has(i)) objectId = this.base.get(i);
    if (objectId === undefined) {
      throw new CompactFrameError(`${field}: index ${i} has no index table entry`);
    }
    return objectId;
  }

  /** The object id the held table gives index i, unless the frame removes i (else undefined). */
  kept(i) {
    return this.goneSet.has(i) ? undefined : this.base.get(i);
  }

  /** The ids of the removed indexes, in index order. */
  removedIds() {
    return this.gone.map((i) => this.base.get(i));
  }

  /** Applies the update; returns the table after the frame (the held Map, changed, unless a SNAPSHOT). */
  commit() {
    for (const i of this.gone) this.base.delete(i);
    for (const [i, objectId] of this.entries) this.base.set(i, objectId);
    return this.base;
  }
}

/**
 * One stream's COMPACT state: the index -> object id table.
 *
 * decode(frame) takes a frame as the client receives it (camelCase, as
 * proto-loader gives it) and returns the frame as a PROTO subscription
 * would have it: objects [{objectId, orientation, euler: null}],
 * removedObjectIds, compact null, plus componentBits and maxErrorDeg (the
 * precision the server chose, in degrees). A frame without compact (PROTO)
 * is returned as it is, so one decoder serves any stream.
 *
 * The table must follow every frame of the stream, in order, from its
 * first (a SNAPSHOT, which replaces the table), or, for a stream resumed
 * with resumeFromTick, from a copy of the previous stream's decoder as it
 * was after the frame resumed from (the first frame is then a COALESCED
 * frame against that table, or a SNAPSHOT).
 */
class CompactDecoder {
  constructor() {
    this._ids = new Map(); // index -> object id
    this.componentBits = undefined; // of the last COMPACT frame decoded
    this.maxErrorDeg = undefined;
  }

  /** The table, index -> object id. Do not modify it. */
  get table() {
    return this._ids;
  }

  /**
   * A new decoder with a copy of this one's table (and precision): what a
   * resumed COMPACT stream starts from (subscribe(roomId, {decoder:
   * previous.decoder, ...}) makes one), so that the two never share a table.
   */
  copy() {
    const other = new CompactDecoder();
    other._ids = new Map(this._ids);
    other.componentBits = this.componentBits;
    other.maxErrorDeg = this.maxErrorDeg;
    return other;
  }

  /** Forgets the table (a new stream that does not resume). */
  reset() {
    this._ids = new Map();
    this.componentBits = undefined;
    this.maxErrorDeg = undefined;
  }

  /** See the class. Throws a CompactFrameError, leaving the table as it was. */
  decode(frame) {
    const c = frame.compact;
    if (c === undefined || c === null) {
      if (frame.segments) {
        throw new CompactFrameError('a SEGMENTS frame (segments set): decode it with a SegmentsDecoder');
      }
      if (frame.kind === SNAPSHOT) this.reset(); // a PROTO snapshot: no index table
      return frame;
    }
    if ((frame.objects && frame.objects.length)
        || (frame.removedObjectIds && frame.removedObjectIds.length)) {
      throw new CompactFrameError('a frame with compact must not also carry objects or removedObjectIds');
    }
    const componentBits = Number(c.componentBits);
    checkBits(componentBits);
    const maxErrorDeg = Number(c.maxErrorDeg);
    if (!(Number.isFinite(maxErrorDeg) && maxErrorDeg > 0)) {
      throw new CompactFrameError(`maxErrorDeg is ${c.maxErrorDeg}, not a positive finite `
        + 'number of degrees');
    }
    const removedRuns = indexRuns(c.removed, 'removed');
    const changedRuns = indexRuns(c.changed, 'changed');
    // The count of `changed` is checked against the bytes of orientations
    // (decodeOrientations does so first) before the list is expanded.
    const count = changedRuns.reduce((n, run) => n + run.count, 0);
    const orientations = decodeOrientations(c.orientations, count, componentBits);

    // Everything is checked before the table changes (so a frame that
    // fails leaves it as it was).
    const update = new TableUpdate(this._ids, frame.kind === SNAPSHOT, removedRuns, c.indexEntries);
    const objects = [];
    const carried = new Set();
    let k = 0;
    for (const { first, count: n } of changedRuns) {
      for (let i = first; i < first + n; i += 1) {
        const objectId = update.idOf(i, 'changed');
        if (carried.has(objectId)) {
          throw new CompactFrameError(`changed: object ${JSON.stringify(objectId)} (index ${i}) `
            + 'is listed under two indexes');
        }
        carried.add(objectId);
        objects.push({ objectId, orientation: orientations[k], euler: null });
        k += 1;
      }
    }
    const removed = update.removedIds();
    this._ids = update.commit();
    this.componentBits = componentBits;
    this.maxErrorDeg = maxErrorDeg;
    return {
      ...frame, objects, removedObjectIds: removed, compact: null, componentBits, maxErrorDeg,
    };
  }
}

module.exports = {
  CompactDecoder,
  CompactFrameError,
  TableUpdate,
  bytesOf,
  readVarint,
  checkLength,
  indexRuns,
  decodeIndexList,
  decodeOrientations,
  orientationBytes,
  MIN_COMPONENT_BITS,
  MAX_COMPONENT_BITS,
  MAX_INDEX,
};
