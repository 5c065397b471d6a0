'use strict';
// RoomState: frames applied as rotsync.v1.Frame says, removals first, then
// objects; a snapshot replaces the state. No server.

const assert = require('node:assert/strict');
const { describe, it } = require('node:test');
const { RoomState, FrameKind } = require('../../../client/node');

const YAW = (angle) => ({ x: 0, y: Math.sin(angle / 2), z: 0, w: Math.cos(angle / 2) });

function frame(kind, tick, objects = {}, removedObjectIds = []) {
  return {
    roomId: 'arena',
    tick,
    serverTime: null,
    kind,
    objects: Object.entries(objects).map(([objectId, q]) => ({ objectId, orientation: q, euler: null })),
    removedObjectIds,
  };
}

const ids = (state) => [...state.objects.keys()].sort();

describe('RoomState', () => {
  it('starts empty', () => {
    const s = new RoomState();
    assert.equal(s.size, 0);
    assert.equal(s.tick, 0);
    assert.equal(s.hasSnapshot, false);
    assert.equal(s.get('a'), undefined);
  });

  it('applies a snapshot, then deltas and heartbeats', () => {
    const s = new RoomState();
    s.apply(frame(FrameKind.SNAPSHOT, 5, { a: YAW(0.1), b: YAW(0.2) }));
    assert.equal(s.hasSnapshot, true);
    assert.equal(s.tick, 5);
    assert.deepEqual(ids(s), ['a', 'b']);
    s.apply(frame(FrameKind.DELTA, 6, { a: YAW(0.3), c: YAW(0.4) }, ['b']));
    assert.deepEqual(ids(s), ['a', 'c']);
    assert.deepEqual(s.get('a').orientation, YAW(0.3));
    s.apply(frame(FrameKind.DELTA, 9));
    assert.equal(s.tick, 9);
    assert.deepEqual(ids(s), ['a', 'c']);
  });

  it('keeps an id that is in both lists: deleted and created again', () => {
    const s = new RoomState();
    s.apply(frame(FrameKind.SNAPSHOT, 1, { a: YAW(0.5) }));
    s.apply(frame(FrameKind.DELTA, 2, { a: YAW(-1) }, ['a']));
    assert.equal(s.has('a'), true);
    assert.deepEqual(s.get('a').orientation, YAW(-1));
    assert.equal(s.size, 1);
  });

  it('drops an id only removed, even one never seen', () => {
    const s = new RoomState();
    s.apply(frame(FrameKind.SNAPSHOT, 1, { a: YAW(0.5) }));
    s.apply(frame(FrameKind.DELTA, 2, {}, ['b', 'a']));
    assert.equal(s.size, 0);
  });

  it('applies a coalesced frame removals first', () => {
    const s = new RoomState();
    s.apply(frame(FrameKind.SNAPSHOT, 1, { a: YAW(0.1), b: YAW(0.2), c: YAW(0.3) }));
    s.apply(frame(FrameKind.COALESCED, 40, { c: YAW(0.7), a: YAW(0.9), d: YAW(1.1) }, ['a', 'b']));
    assert.equal(s.tick, 40);
    assert.deepEqual(ids(s), ['a', 'c', 'd']);
    assert.deepEqual(s.get('a').orientation, YAW(0.9));
  });

  it('replaces everything at a snapshot, and clears', () => {
    const s = new RoomState();
    s.apply(frame(FrameKind.DELTA, 3, { stale: YAW(0.1) }));
    assert.equal(s.hasSnapshot, false);
    assert.equal(s.size, 1);
    s.apply(frame(FrameKind.SNAPSHOT, 4, { a: YAW(0.2) }));
    assert.deepEqual(ids(s), ['a']);
    s.apply(frame(FrameKind.SNAPSHOT, 8, { b: YAW(0.3) }));
    assert.deepEqual(ids(s), ['b']);
    s.clear();
    assert.deepEqual([s.size, s.tick, s.hasSnapshot], [0, 0, false]);
  });
});
