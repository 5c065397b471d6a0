'use strict';
// RoomState: a room's objects as one subscriber's frames describe them.

const SNAPSHOT = 'FRAME_KIND_SNAPSHOT';

/**
 * The watched objects of one stream, kept up to date from its frames. Feed
 * it every frame of one subscribe() or sync() stream, in order:
 *
 *   const state = new RoomState();
 *   for await (const frame of client.subscribe('arena')) {
 *     state.apply(frame);
 *     for (const [objectId, s] of state.objects) console.log(objectId, s.orientation);
 *   }
 *
 * apply() follows rotsync.v1.Frame: a SNAPSHOT replaces the state; a DELTA
 * or COALESCED frame removes its removedObjectIds first, then sets its
 * objects. So an id in both (deleted and created again between two frames)
 * ends present with the new object's state; an id only among the removals
 * ends absent (removing one never seen does nothing). An empty DELTA (a
 * heartbeat) changes nothing but `tick`.
 */
class RoomState {
  constructor() {
    this._objects = new Map();
    this._tick = 0;
    this._hasSnapshot = false;
  }

  /** Applies one frame as the client returns it ({kind, tick, objects, removedObjectIds}). */
  apply(frame) {
    if (frame.kind === SNAPSHOT) {
      this._objects.clear();
      this._hasSnapshot = true;
    }
    // Removals first: an id in both lists is a new object of that id.
    for (const objectId of frame.removedObjectIds || []) this._objects.delete(objectId);
    for (const o of frame.objects || []) this._objects.set(o.objectId, o);
    this._tick = frame.tick;
  }

  /** The watched objects: a Map from object id to {objectId, orientation, euler}. Do not modify it. */
  get objects() {
    return this._objects;
  }

  /** The object's latest state, or undefined if it is not in the room. */
  get(objectId) {
    return this._objects.get(objectId);
  }

  has(objectId) {
    return this._objects.has(objectId);
  }

  get size() {
    return this._objects.size;
  }

  /** The tick of the last frame applied (as the frame carries it); 0 before the first. */
  get tick() {
    return this._tick;
  }

  /** Whether a SNAPSHOT was applied: before one, only what deltas told. */
  get hasSnapshot() {
    return this._hasSnapshot;
  }

  /** Forgets everything (for a new stream). */
  clear() {
    this._objects.clear();
    this._tick = 0;
    this._hasSnapshot = false;
  }
}

module.exports = { RoomState };
