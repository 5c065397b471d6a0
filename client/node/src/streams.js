'use strict';
// The streaming calls as async iterators and promise-returning handles.
//
// grpc-js reports the end of every call once, with its 'status' event (OK or
// not); that event, not 'error', is what these classes wait for, so an
// ended call never leaves a rejected promise that nobody awaits.
//
// COMPACT and SEGMENTS frames are decoded as they are handed out (next(),
// `for await`), by the stream's decoder (a CompactDecoder or a
// SegmentsDecoder, by the subscription's encoding), so its state is always
// that of the last frame read, and a malformed frame fails the read it
// would have been handed out by.

const grpc = require('@grpc/grpc-js');
const { RotsyncError, toRotsyncError } = require('./errors');
const { objectTargets } = require('./target');
const { checkToken, isThenable } = require('./auth');
const { CompactDecoder } = require('./compact');
const { SegmentsDecoder } = require('./segments');

const DEFAULT_HIGH_WATER_MARK = 64;

const ENCODINGS = new Map([
  ['unspecified', 'FRAME_ENCODING_UNSPECIFIED'],
  ['proto', 'FRAME_ENCODING_PROTO'],
  ['compact', 'FRAME_ENCODING_COMPACT'],
  ['segments', 'FRAME_ENCODING_SEGMENTS'],
]);
const ENCODING_NUMBERS = ['FRAME_ENCODING_UNSPECIFIED', 'FRAME_ENCODING_PROTO', 'FRAME_ENCODING_COMPACT',
  'FRAME_ENCODING_SEGMENTS'];
// The decoder each encoding's frames need (PROTO's pass through either).
const DECODERS = new Map([
  ['FRAME_ENCODING_COMPACT', CompactDecoder],
  ['FRAME_ENCODING_SEGMENTS', SegmentsDecoder],
]);

/** FrameEncoding's name from 'proto', 'compact', 'segments' (any case), its enum name or number; default unspecified. */
function frameEncoding(value) {
  if (value === undefined || value === null) return 'FRAME_ENCODING_UNSPECIFIED';
  if (typeof value === 'string') {
    const name = ENCODINGS.get(value.toLowerCase().replace(/^frame_encoding_/, ''));
    if (name) return name;
  } else if (Number.isInteger(value) && ENCODING_NUMBERS[value]) {
    return ENCODING_NUMBERS[value];
  }
  throw new TypeError("encoding must be 'proto', 'compact' or 'segments' (or a FrameEncoding), not "
    + `${JSON.stringify(value)}`);
}

/** A new decoder for a stream of `encoding` (a FrameEncoding name): a SegmentsDecoder for SEGMENTS, else a CompactDecoder. */
function newDecoder(encoding) {
  return encoding === 'FRAME_ENCODING_SEGMENTS' ? new SegmentsDecoder() : new CompactDecoder();
}

/**
 * The SubscribeRequest of subscribe() and sync() (the options are
 * documented at RotsyncClient.subscribe). The server checks the values;
 * this only checks what the request could not carry: the encoding's name
 * and the time's shape.
 */
function subscribeRequest(roomId, {
  objectIds = [], eulerSequence = '', frameIntervalTicks = 0, encoding, maxErrorDeg = 0,
  resumeFromTick = 0, resumeTickTime,
} = {}) {
  const request = {
    roomId, objectIds, eulerSequence, frameIntervalTicks, encoding: frameEncoding(encoding),
    maxErrorDeg, resumeFromTick,
  };
  if (resumeTickTime !== undefined && resumeTickTime !== null) {
    if (typeof resumeTickTime !== 'object' || resumeTickTime.seconds === undefined) {
      throw new TypeError('resumeTickTime must be a frame\'s serverTime, {seconds, nanos}');
    }
    request.resumeTickTime = { seconds: resumeTickTime.seconds, nanos: resumeTickTime.nanos || 0 };
  }
  return request;
}

/**
 * The decoder a stream of `request` (a subscribeRequest()) starts with: a
 * copy of `decoder` (the previous stream's, for a COMPACT or SEGMENTS
 * resume), or undefined for a new one. Throws a TypeError for a COMPACT or
 * SEGMENTS resume without a decoder (its first frame, COALESCED, is only
 * decodable with the previous stream's index table, and for SEGMENTS its
 * motions), for a decoder with PROTO, and for one of the wrong kind (a
 * COMPACT stream takes a CompactDecoder, a SEGMENTS one a SegmentsDecoder).
 */
function resumeDecoder(request, decoder) {
  const Kind = DECODERS.get(request.encoding);
  const name = request.encoding.replace(/^FRAME_ENCODING_/, '');
  if (decoder === undefined || decoder === null) {
    const tick = request.resumeFromTick;
    if (Kind && tick !== undefined && tick !== null && String(tick) !== '0') {
      throw new TypeError(`a ${name} resume (resumeFromTick) needs the decoder option: the `
        + "previous stream's decoder (its state at that tick), e.g. "
        + '{ decoder: previous.decoder }');
    }
    return undefined;
  }
  if (!(decoder instanceof CompactDecoder || decoder instanceof SegmentsDecoder)) {
    throw new TypeError("decoder must be a CompactDecoder or a SegmentsDecoder (a stream's .decoder)");
  }
  if (!Kind) {
    throw new TypeError("the decoder option is for COMPACT and SEGMENTS streams (encoding: 'compact' "
      + "or 'segments') only");
  }
  if (!(decoder instanceof Kind)) {
    throw new TypeError(`a ${name} stream's decoder must be a ${Kind.name}, not a ${decoder.constructor.name}`);
  }
  return decoder.copy();
}

function statusError(status) {
  const err = new RotsyncError(status.code, status.details, status.metadata);
  // A call that never went out because the token function failed.
  if (status.cause !== undefined) err.cause = status.cause;
  return err;
}

/**
 * The frames of a Subscribe or Sync call, as an async iterator. Breaking out
 * of `for await` (or calling cancel()) cancels the call; a call the server
 * ends with an error makes the next read reject with a RotsyncError, after
 * every frame that arrived before it. A COMPACT or SEGMENTS frame that
 * cannot be decoded makes its read reject with a CompactFrameError (for
 * SEGMENTS, its subclass SegmentsFrameError) and cancels the call (later
 * reads are done).
 *
 * `decoder` is the stream's CompactDecoder (its index table, and the
 * precision of its last COMPACT frame), or for a SEGMENTS stream its
 * SegmentsDecoder (table and motions: orientationsAt(tick) evaluates every
 * object at any tick); `lastFrame` the last frame read, whose tick and
 * serverTime a new stream may resume from (a COMPACT or SEGMENTS one with
 * {decoder: this.decoder}). The `decoder` option is the decoder to start
 * with (a resumed stream's: the copy resumeDecoder() made; the client
 * passes a new SegmentsDecoder for a SEGMENTS stream); default a new
 * CompactDecoder.
 */
class FrameStream {
  constructor(call, { highWaterMark = DEFAULT_HIGH_WATER_MARK, onDone, decoder } = {}) {
    this._call = call;
    this.decoder = decoder || new CompactDecoder();
    this.lastFrame = undefined;
    this._highWaterMark = highWaterMark;
    this._frames = [];
    this._readers = [];
    this._status = null; // the call's final status, once grpc-js has it
    this._drained = false; // every frame of the call has been queued
    this._cancelled = false;
    this._errorDelivered = false;
    this._statusWaiters = [];
    this._onDone = onDone;

    call.on('data', (response) => this._onFrame(response.frame));
    call.on('end', () => {
      this._drained = true;
      this._wakeReaders();
    });
    // Errors are reported again by 'status'; this listener only keeps an
    // 'error' event from being thrown as an uncaught exception.
    call.on('error', () => {});
    call.on('status', (status) => this._onStatus(status));
  }

  // The frame as handed out: COMPACT ones decoded, in the order read.
  _decode(frame) {
    const decoded = this.decoder.decode(frame);
    this.lastFrame = decoded;
    return decoded;
  }

  // A frame that cannot be decoded ends the stream: the error for this
  // read, and the call cancelled (later reads are done).
  _decodeFailed(err) {
    this.cancel();
    return err;
  }

  _onFrame(frame) {
    if (this._cancelled) return;
    const reader = this._readers.shift();
    if (reader) {
      try {
        reader.resolve({ value: this._decode(frame), done: false });
      } catch (err) {
        reader.reject(this._decodeFailed(err));
      }
      return;
    }
    this._frames.push(frame);
    // Backpressure: stop reading (HTTP/2 flow control then holds the
    // server, which coalesces frames for a slow subscriber).
    if (this._frames.length >= this._highWaterMark) this._call.pause();
  }

  _onStatus(status) {
    // grpc-js ends the readable side (so 'end' follows, after the frames it
    // still buffers) just before this event, whatever the status.
    this._status = status;
    this._wakeReaders();
    for (const waiter of this._statusWaiters.splice(0)) waiter(status);
    if (this._onDone) this._onDone(this);
  }

  // The stream is over for its readers: the caller cancelled it, or every
  // frame is queued and the status is known.
  _finished() {
    return this._cancelled || (this._status !== null && this._drained);
  }

  _wakeReaders() {
    if (this._frames.length > 0 || !this._finished()) return;
    for (const reader of this._readers.splice(0)) this._settleEnd(reader);
  }

  _settleEnd(reader) {
    const status = this._status;
    if (!this._cancelled && status && status.code !== grpc.status.OK && !this._errorDelivered) {
      this._errorDelivered = true;
      reader.reject(statusError(status));
    } else {
      reader.resolve({ value: undefined, done: true });
    }
  }

  /** The next frame: {value: frame, done: false}, or {done: true} at the end. */
  next() {
    if (this._frames.length > 0) {
      const frame = this._frames.shift();
      if (this._frames.length < this._highWaterMark && this._call.isPaused()) this._call.resume();
      try {
        return Promise.resolve({ value: this._decode(frame), done: false });
      } catch (err) {
        return Promise.reject(this._decodeFailed(err));
      }
    }
    return new Promise((resolve, reject) => {
      const reader = { resolve, reject };
      if (this._finished()) this._settleEnd(reader);
      else this._readers.push(reader);
    });
  }

  /** Called by `for await` on break: cancels the call. */
  return() {
    this.cancel();
    return Promise.resolve({ value: undefined, done: true });
  }

  [Symbol.asyncIterator]() {
    return this;
  }

  /** Cancels the call (the server sees CANCELLED); pending reads end. */
  cancel() {
    if (this._cancelled) return;
    this._cancelled = true;
    this._frames = [];
    if (this._status === null) this._call.cancel();
    for (const reader of this._readers.splice(0)) this._settleEnd(reader);
  }

  /**
   * Resolves with the call's final status ({code, details, metadata}) once
   * the call has ended, however it ended; never rejects.
   */
  status() {
    if (this._status) return Promise.resolve(this._status);
    return new Promise((resolve) => this._statusWaiters.push(resolve));
  }
}

// Writes of a client-streaming call as promises: each resolves once grpc-js
// has taken the message, or rejects when the call ended first.
class Writes {
  constructor(call) {
    this._call = call;
    this._pending = new Set();
    this._ended = null; // once the call is over: the error later writes reject with
    this._closed = false;
    call.on('error', () => {}); // reported by status, see FrameStream
  }

  write(message) {
    if (this._ended !== null) return Promise.reject(this._ended);
    if (this._closed) return Promise.reject(new Error('send() after close()'));
    return new Promise((resolve, reject) => {
      const entry = { resolve, reject };
      this._pending.add(entry);
      this._call.write(message, (err) => {
        if (!this._pending.delete(entry)) return;
        if (err) reject(toRotsyncError(err));
        else resolve();
      });
    });
  }

  halfClose() {
    if (this._closed) return;
    this._closed = true;
    this._call.end();
  }

  ended(status) {
    const error = status.code === grpc.status.OK
      ? new Error('the call has ended') : statusError(status);
    this._ended = error;
    for (const entry of this._pending) {
      if (status.code === grpc.status.OK) entry.resolve();
      else entry.reject(error);
    }
    this._pending.clear();
  }
}

/**
 * A PushTargets call: send() batches of targets, then close() for the
 * number the server accepted. A bad batch ends the call: close() (and any
 * later send()) rejects with the server's status, which names the batch.
 */
class TargetPusher {
  /** startCall(callback) starts the PushTargets call with the client's metadata. */
  constructor(startCall, roomId, onDone) {
    this.roomId = roomId;
    let failure = null;
    this._result = new Promise((resolve, reject) => {
      this._call = startCall((err, response) => {
        if (!err) return resolve(response.acceptedCount);
        failure = toRotsyncError(err);
        return reject(failure);
      });
    });
    // Awaited by close(); until then a failure must not be "unhandled".
    this._result.catch(() => {});
    this._writes = new Writes(this._call);
    this._call.on('status', (status) => {
      // grpc-js calls back, then emits the status, in one go: the error
      // gets the token function's error before anyone sees it.
      if (failure && status.cause !== undefined) failure.cause = status.cause;
      this._writes.ended(status);
      onDone(this);
    });
  }

  /** Sends one message: targets [{objectId, target}] for roomId (default: the pusher's room). */
  send(targets, roomId = this.roomId) {
    if (!roomId) return Promise.reject(new TypeError('send(targets, roomId): no room id'));
    let entries;
    try {
      entries = objectTargets(targets);
    } catch (err) {
      return Promise.reject(err);
    }
    return this._writes.write({ roomId, targets: entries });
  }

  /** Half-closes the call; resolves with the accepted count (a number or string, see longs). */
  close() {
    this._writes.halfClose();
    return this._result;
  }

  /** Cancels the call; targets already accepted stay. */
  cancel() {
    this._call.cancel();
  }
}

/**
 * A Sync call: an async iterator of frames that also sends. The first
 * message must be the subscription (subscribe(), or sync(roomId, ...)).
 * close() half-closes; the server then ends the stream with OK.
 *
 * A stream opened with a token ends with UNAUTHENTICATED when that token
 * expires (its exp plus the server's leeway), unless refreshToken() sends a
 * fresh one, for the same principal, before then.
 */
class SyncStream extends FrameStream {
  constructor(call, options = {}) {
    super(call, options);
    this._tokenSource = options.tokenSource;
    this._writes = new Writes(call);
    call.on('status', (status) => this._writes.ended(status));
  }

  /**
   * Sends a fresh bearer token on the stream (SyncRequest.bearer_token): a
   * string, or a function returning one (or a Promise of one); omitted, the
   * client's token option is asked again. Resolves once gRPC took the
   * message. It must be for the same issuer and subject and allow Sync on
   * the room, or the server ends the stream (UNAUTHENTICATED,
   * PERMISSION_DENIED). A token at hand is queued at once, in order with
   * send(); a Promise's, when it resolves.
   */
  refreshToken(token) {
    let source = this._tokenSource;
    if (token !== undefined) source = typeof token === 'function' ? token : () => token;
    if (!source) {
      return Promise.reject(new TypeError('refreshToken(): no token given, and the client has none'));
    }
    let value;
    try {
      value = source();
      if (!isThenable(value)) return this._writes.write({ bearerToken: checkToken(value) });
    } catch (err) {
      return Promise.reject(err);
    }
    return Promise.resolve(value).then((t) => this._writes.write({ bearerToken: checkToken(t) }));
  }

  /**
   * Sends the subscription: roomId and the options of
   * RotsyncClient.subscribe ({objectIds, eulerSequence, frameIntervalTicks,
   * encoding, maxErrorDeg, resumeFromTick, resumeTickTime, decoder}); with
   * decoder, the stream's decoder becomes a copy of it, else a new one for
   * the encoding (a SegmentsDecoder for SEGMENTS).
   */
  subscribe(roomId, options = {}) {
    let request;
    let decoder;
    try {
      request = subscribeRequest(roomId, options);
      decoder = resumeDecoder(request, options.decoder);
    } catch (err) {
      return Promise.reject(err);
    }
    this.decoder = decoder || newDecoder(request.encoding);
    return this._writes.write({ subscribe: request });
  }

  /** Sends targets [{objectId, target}] for the subscribed room. */
  send(targets) {
    let entries;
    try {
      entries = objectTargets(targets);
    } catch (err) {
      return Promise.reject(err);
    }
    return this._writes.write({ targets: { targets: entries } });
  }

  /**
   * Half-closes the client's side. Resolves once the server has ended the
   * stream with OK (frames sent before that can still be read); rejects
   * with a RotsyncError if it ended otherwise, unless the caller cancelled.
   */
  async close() {
    this._writes.halfClose();
    const status = await this.status();
    if (status.code !== grpc.status.OK && !this._cancelled) throw statusError(status);
  }
}

module.exports = {
  FrameStream, SyncStream, TargetPusher, DEFAULT_HIGH_WATER_MARK, subscribeRequest, frameEncoding,
  resumeDecoder, newDecoder,
};
