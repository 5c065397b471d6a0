'use strict';
// RotsyncClient: every rotsync.v1 RPC as a promise (unary calls) or an
// async iterator / handle (streams), plus the gRPC health check.

const grpc = require('@grpc/grpc-js');
const { loadServices } = require('./proto');
const { toRotsyncError } = require('./errors');
const {
  PlaintextTokenError, tokenSource, callMetadata, awaitingMetadata, isThenable, isLoopbackTarget,
} = require('./auth');
const { quaternion4, vector3, objectTargets } = require('./target');
const {
  FrameStream, SyncStream, TargetPusher, subscribeRequest, resumeDecoder, newDecoder,
} = require('./streams');

const DEFAULT_TIMEOUT_MS = 30000;

function pem(value, name) {
  if (value === undefined || value === null) return null;
  if (Buffer.isBuffer(value)) return value;
  if (typeof value === 'string') return Buffer.from(value);
  throw new TypeError(`${name} must be PEM as a Buffer or a string`);
}

class RotsyncClient {
  /**
   * @param {string} address host:port of a rotsyncd, e.g. '127.0.0.1:50051'
   *   (or any gRPC target: dns:///..., unix:...)
   * @param {object} [options]
   * @param {string} [options.protoPath] rotsync.proto to load (default:
   *   the repository's proto/rotsync/v1/rotsync.proto, found relative to
   *   this package)
   * @param {string[]} [options.includeDirs] import paths for that proto
   * @param {'number'|'string'} [options.longs] how uint64 fields (ticks,
   *   counts, timestamps' seconds) are returned: 'number' (default; exact
   *   below 2^53) or 'string' (exact always)
   * @param {number} [options.timeoutMs] deadline of each unary call
   *   (default 30000; streams have none)
   * @param {Buffer|string} [options.rootCert] PEM of the CAs the server's
   *   certificate is checked against: TLS
   * @param {Buffer|string} [options.privateKey] with certChain: the
   *   client's key and certificate, for mTLS
   * @param {Buffer|string} [options.certChain]
   * @param {boolean} [options.tls] TLS even without rootCert (the system's
   *   roots); default: TLS when any of the three is given
   * @param {string|(() => string|Promise<string>)} [options.token] a bearer
   *   token, or a function returning one (or a Promise of one), called for
   *   every call and stream start; sent as 'authorization: Bearer <token>'
   * @param {boolean} [options.allowPlaintextToken] send the token without
   *   TLS to an address beyond loopback (refused otherwise, with a
   *   PlaintextTokenError from this constructor)
   * @param {import('@grpc/grpc-js').ChannelCredentials} [options.credentials]
   *   grpc-js channel credentials of your own instead of the TLS options
   *   (see fromCredentials); default: insecure (plain TCP)
   * @param {object} [options.channelOptions] grpc-js channel options
   */
  constructor(address, options = {}) {
    const { rootCert, privateKey, certChain, token, allowPlaintextToken = false } = options;
    const material = [rootCert, privateKey, certChain].some((m) => m !== undefined && m !== null);
    if ((privateKey === undefined || privateKey === null) !== (certChain === undefined || certChain === null)) {
      throw new TypeError('mTLS needs both privateKey and certChain');
    }
    if (options.tls === false && material) {
      throw new TypeError('tls: false with TLS material (rootCert, privateKey, certChain)');
    }
    if (options.credentials && (material || options.tls)) {
      throw new TypeError('pass TLS options or credentials, not both');
    }
    let credentials;
    let secure;
    if (options.credentials) {
      credentials = options.credentials;
      // grpc-js says whether channel credentials are TLS (createSsl,
      // createFromSecureContext, or composed with call credentials).
      secure = typeof credentials._isSecure === 'function' && credentials._isSecure() === true;
    } else if (material || options.tls) {
      credentials = grpc.credentials.createSsl(pem(rootCert, 'rootCert'),
        pem(privateKey, 'privateKey'), pem(certChain, 'certChain'));
      secure = true;
    } else {
      credentials = grpc.credentials.createInsecure();
      secure = false;
    }
    this._token = tokenSource(token);
    if (this._token && !secure && !allowPlaintextToken && !isLoopbackTarget(address)) {
      throw new PlaintextTokenError(address);
    }
    /** True when the channel is TLS. */
    this.tls = secure;
    const { RotsyncService, Health } = loadServices(options);
    this._stub = new RotsyncService(address, credentials, options.channelOptions || {});
    // The health stub shares the service stub's channel (one connection).
    this._health = new Health(address, credentials, { channelOverride: this._stub.getChannel() });
    this._timeoutMs = options.timeoutMs ?? DEFAULT_TIMEOUT_MS;
    this._streams = new Set();
    this._closed = false;
  }

  /**
   * A client over grpc-js channel credentials of your own (e.g.
   * grpc.credentials.createSsl(...) with checkServerIdentity, or
   * createFromSecureContext). A token goes over them when grpc-js reports
   * them secure, else only to a loopback address or with
   * allowPlaintextToken. options as for the constructor, less the TLS ones.
   */
  static fromCredentials(address, credentials, options = {}) {
    return new RotsyncClient(address, { ...options, credentials });
  }

  /**
   * Calls start(metadata, callOptions) with the call's metadata (the
   * token); synchronously when the token is at hand, else once the token
   * function's Promise resolves, through an interceptor, so that a stream
   * is returned at once all the same.
   */
  _startCall(start, callOptions = {}) {
    const metadata = callMetadata(this._token);
    if (!isThenable(metadata)) return start(metadata, callOptions);
    metadata.catch(() => {}); // reported through the call's status
    return start(new grpc.Metadata(), {
      ...callOptions,
      interceptors: [...(callOptions.interceptors || []), awaitingMetadata(metadata)],
    });
  }

  _unaryOptions() {
    return { deadline: Date.now() + this._timeoutMs };
  }

  _unary(stub, method, request) {
    if (this._closed) return Promise.reject(new Error('RotsyncClient is closed'));
    const call = (metadata) => new Promise((resolve, reject) => {
      stub[method](request, metadata, this._unaryOptions(), (err, response) => {
        if (err) reject(toRotsyncError(err));
        else resolve(response);
      });
    });
    let metadata;
    try {
      metadata = callMetadata(this._token);
    } catch (err) {
      return Promise.reject(err); // the token function's own error
    }
    // A token at hand starts the call now (calls keep the order they were made in).
    return isThenable(metadata) ? metadata.then(call) : call(metadata);
  }

  _call(method, request) {
    return this._unary(this._stub, method, request);
  }

  _track(stream) {
    this._streams.add(stream);
    return stream;
  }

  /** Resolves once the channel is connected; rejects after timeoutMs. */
  waitForReady(timeoutMs = 10000) {
    return new Promise((resolve, reject) => {
      this._stub.waitForReady(Date.now() + timeoutMs, (err) => (err ? reject(err) : resolve()));
    });
  }

  // --- rooms ---

  /**
   * createRoom({roomId, tickHz}) or createRoom(roomId, {tickHz}) -> the Room.
   * tickHz 0 or omitted: the server's default.
   */
  async createRoom(roomOrId, options = {}) {
    const spec = typeof roomOrId === 'string' ? { ...options, roomId: roomOrId } : roomOrId;
    const request = { roomId: spec.roomId, tickHz: spec.tickHz ?? 0 };
    return (await this._call('createRoom', request)).room;
  }

  /** The room: {roomId, tickHz, objectCount, movingCount, lastTick, missedTicks, createTime}. */
  async getRoom(roomId) {
    return (await this._call('getRoom', { roomId })).room;
  }

  /** One page: {rooms, nextPageToken} ('' on the last page). */
  async listRoomsPage({ pageSize = 0, pageToken = '' } = {}) {
    const { rooms, nextPageToken } = await this._call('listRooms', { pageSize, pageToken });
    return { rooms, nextPageToken };
  }

  /** Every room, ordered by id, fetched page by page as the loop goes. */
  async* listRooms({ pageSize = 0 } = {}) {
    yield* this._pages((pageToken) => this.listRoomsPage({ pageSize, pageToken }), 'rooms');
  }

  async deleteRoom(roomId) {
    await this._call('deleteRoom', { roomId });
  }

  // --- objects ---

  /**
   * Creates an object: {objectId, orientation?, maxSpeedRadPerS?, owner?,
   * position?}; orientation [x, y, z, w] or {x, y, z, w} (default
   * identity), position [x, y, z] or {x, y, z} (needed for lookAtPoint).
   * Resolves with the Object.
   */
  async createObject(roomId, fields = {}) {
    const { objectId, orientation, maxSpeedRadPerS = 0, owner = '', position } = fields;
    const request = { roomId, objectId, maxSpeedRadPerS, owner };
    if (orientation !== undefined) request.orientation = quaternion4(orientation, 'orientation');
    if (position !== undefined) request.position = vector3(position, 'position');
    return (await this._call('createObject', request)).object;
  }

  /** The object as of the room's last tick. */
  async getObject(roomId, objectId) {
    return (await this._call('getObject', { roomId, objectId })).object;
  }

  /** One page: {objects, nextPageToken}. */
  async listObjectsPage(roomId, { pageSize = 0, pageToken = '' } = {}) {
    const request = { roomId, pageSize, pageToken };
    const { objects, nextPageToken } = await this._call('listObjects', request);
    return { objects, nextPageToken };
  }

  /** Every object of the room, ordered by id. */
  async* listObjects(roomId, { pageSize = 0 } = {}) {
    yield* this._pages((pageToken) => this.listObjectsPage(roomId, { pageSize, pageToken }),
      'objects');
  }

  async deleteObject(roomId, objectId) {
    await this._call('deleteObject', { roomId, objectId });
  }

  /** The new maximum speed in rad/s, from the room's next tick. */
  async setObjectSpeed(roomId, objectId, maxSpeedRadPerS) {
    await this._call('setObjectSpeed', { roomId, objectId, maxSpeedRadPerS });
  }

  async* _pages(fetchPage, field) {
    let pageToken = '';
    do {
      const page = await fetchPage(pageToken);
      yield* page[field];
      // A server repeating a token would loop forever.
      if (page.nextPageToken && page.nextPageToken === pageToken) {
        throw new Error(`the server repeated page token ${JSON.stringify(pageToken)}`);
      }
      pageToken = page.nextPageToken;
    } while (pageToken);
  }

  // --- targets ---

  /**
   * Sets a target (built with Target.*). Resolves with the target as a
   * quaternion (for a relative target: the rotation itself).
   */
  async setTarget(roomId, objectId, target) {
    return (await this._call('setTarget', { roomId, objectId, target })).resolved;
  }

  /** [{objectId, target}], all accepted or none; resolves with the count. */
  async batchSetTargets(roomId, targets) {
    const request = { roomId, targets: objectTargets(targets) };
    return (await this._call('batchSetTargets', request)).acceptedCount;
  }

  /** A PushTargets stream: send(targets, roomId?) then close() -> accepted count. */
  pushTargets(roomId) {
    if (this._closed) throw new Error('RotsyncClient is closed');
    return this._track(new TargetPusher(
      (onResult) => this._startCall((md, options) => this._stub.pushTargets(md, options, onResult)),
      roomId, (pusher) => this._streams.delete(pusher),
    ));
  }

  // --- streams ---

  /**
   * The room's frames, as an async iterator: a SNAPSHOT first, then a
   * DELTA (or COALESCED) frame per tick with changes (and heartbeats).
   *
   * @param {string} roomId
   * @param {object} [options]
   * @param {string[]} [options.objectIds] only these objects (default: all,
   *   including later ones)
   * @param {string} [options.eulerSequence] e.g. 'YXZ': each state also
   *   carries euler, in degrees (PROTO only)
   * @param {number} [options.frameIntervalTicks] a frame only at ticks that
   *   are multiples of this (0 or 1: every tick with a change), carrying
   *   every change since the stream's previous frame; at most 240
   * @param {'proto'|'compact'|'segments'|string|number} [options.encoding]
   *   'proto' (default), 'compact' or 'segments' (or a FrameEncoding name or
   *   number); COMPACT and SEGMENTS frames are decoded into the same frames,
   *   plus componentBits and maxErrorDeg (SEGMENTS: objects are those whose
   *   motion the frame carries, each with its motion, and the stream's
   *   SegmentsDecoder evaluates every object at any tick)
   * @param {number} [options.maxErrorDeg] COMPACT and SEGMENTS only: the
   *   largest error, in degrees, orientations may have (0: 0.3; SEGMENTS
   *   below about 0.0061 sends 32-bit floats)
   * @param {number|string} [options.resumeFromTick] with resumeTickTime:
   *   the tick and serverTime of the last frame this client applied from a
   *   previous stream with the same options (stream.lastFrame, if every
   *   frame read was applied), for a COALESCED first frame (what changed
   *   since) instead of a SNAPSHOT when the server can; keep the RoomState.
   *   A COMPACT or SEGMENTS resume also needs options.decoder
   * @param {{seconds: number|string, nanos: number}} [options.resumeTickTime]
   * @param {CompactDecoder|SegmentsDecoder} [options.decoder] COMPACT (a
   *   CompactDecoder) and SEGMENTS (a SegmentsDecoder) only, and required
   *   by their resumes (a TypeError before the call without it): the
   *   previous stream's decoder (previous.decoder), whose index table (and
   *   motions) the COALESCED first frame applies to; the new stream's
   *   decoder starts as a copy of it, so the previous stream cannot change
   *   it afterwards. A SNAPSHOT first frame (the server could not resume)
   *   replaces its state anyway
   * @param {number} [options.highWaterMark] frames buffered before the
   *   client stops reading (default 64)
   */
  subscribe(roomId, options = {}) {
    if (this._closed) throw new Error('RotsyncClient is closed');
    const request = subscribeRequest(roomId, options);
    const decoder = resumeDecoder(request, options.decoder);
    const call = this._startCall((md, callOptions) => this._stub.subscribe(request, md, callOptions));
    return this._track(new FrameStream(call, {
      highWaterMark: options.highWaterMark,
      decoder: decoder || newDecoder(request.encoding),
      onDone: (stream) => this._streams.delete(stream),
    }));
  }

  /**
   * A Sync stream. With roomId it subscribes at once (options as for
   * subscribe()); without, call stream.subscribe(roomId, options) first.
   */
  sync(roomId, options = {}) {
    if (this._closed) throw new Error('RotsyncClient is closed');
    // Checked before the call starts, as subscribe() does (stream.subscribe
    // below then gives the stream its copy of options.decoder).
    if (roomId !== undefined) resumeDecoder(subscribeRequest(roomId, options), options.decoder);
    const call = this._startCall((md, callOptions) => this._stub.sync(md, callOptions));
    const stream = this._track(new SyncStream(call, {
      highWaterMark: options.highWaterMark,
      onDone: (s) => this._streams.delete(s),
      tokenSource: this._token,
    }));
    if (roomId !== undefined) {
      // A failed write also ends the call; the iterator reports that.
      stream.subscribe(roomId, options).catch(() => {});
    }
    return stream;
  }

  // --- health ---

  /** grpc.health.v1 Check: 'SERVING', 'NOT_SERVING', ...; service '' is the server. */
  async health(service = '') {
    return (await this._unary(this._health, 'check', { service })).status;
  }

  /** Cancels open streams and closes the channel. */
  async close() {
    if (this._closed) return;
    this._closed = true;
    for (const stream of this._streams) stream.cancel();
    this._streams.clear();
    this._stub.close();
  }
}

module.exports = { RotsyncClient };
