'use strict';
// RotsyncClient: every rotsync.v1 RPC as a promise (unary calls) or an
// async iterator / handle (streams), plus the gRPC health check.

const grpc = require('@grpc/grpc-js');
const { loadServices } = require('./proto');
const { toRotsyncError } = require('./errors');
const { quaternion4, vector3, objectTargets } = require('./target');
const { FrameStream, SyncStream, TargetPusher } = require('./streams');

const DEFAULT_TIMEOUT_MS = 30000;

class RotsyncClient {
  /**
   * @param {string} address host:port of a rotsyncd, e.g. '127.0.0.1:50051'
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
   * @param {import('@grpc/grpc-js').ChannelCredentials} [options.credentials]
   *   default: insecure (plain TCP)
   * @param {object} [options.channelOptions] grpc-js channel options
   */
  constructor(address, options = {}) {
    const { RotsyncService, Health } = loadServices(options);
    const credentials = options.credentials || grpc.credentials.createInsecure();
    this._stub = new RotsyncService(address, credentials, options.channelOptions || {});
    // The health stub shares the service stub's channel (one connection).
    this._health = new Health(address, credentials, { channelOverride: this._stub.getChannel() });
    this._timeoutMs = options.timeoutMs ?? DEFAULT_TIMEOUT_MS;
    this._streams = new Set();
    this._closed = false;
  }

  _unaryOptions() {
    return { deadline: Date.now() + this._timeoutMs };
  }

  _unary(stub, method, request) {
    if (this._closed) return Promise.reject(new Error('RotsyncClient is closed'));
    return new Promise((resolve, reject) => {
      stub[method](request, this._unaryOptions(), (err, response) => {
        if (err) reject(toRotsyncError(err));
        else resolve(response);
      });
    });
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
    return this._track(new TargetPusher(this._stub, {}, roomId,
      (pusher) => this._streams.delete(pusher)));
  }

  // --- streams ---

  /**
   * The room's frames, as an async iterator: a SNAPSHOT first, then a
   * DELTA (or COALESCED) frame per tick with changes (and heartbeats).
   * options: {objectIds, eulerSequence, highWaterMark}.
   */
  subscribe(roomId, { objectIds = [], eulerSequence = '', highWaterMark } = {}) {
    if (this._closed) throw new Error('RotsyncClient is closed');
    const call = this._stub.subscribe({ roomId, objectIds, eulerSequence });
    return this._track(new FrameStream(call, {
      highWaterMark,
      onDone: (stream) => this._streams.delete(stream),
    }));
  }

  /**
   * A Sync stream. With roomId it subscribes at once; without, call
   * subscribe(roomId, options) first.
   */
  sync(roomId, { objectIds = [], eulerSequence = '', highWaterMark } = {}) {
    if (this._closed) throw new Error('RotsyncClient is closed');
    const stream = this._track(new SyncStream(this._stub.sync(), {
      highWaterMark,
      onDone: (s) => this._streams.delete(s),
    }));
    if (roomId !== undefined) {
      // A failed write also ends the call; the iterator reports that.
      stream.subscribe(roomId, { objectIds, eulerSequence }).catch(() => {});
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
