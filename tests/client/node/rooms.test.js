'use strict';
// Rooms and objects through the client's unary calls: what they return,
// pagination (one page, and the async iterator over all of them), and the
// client's options (longs as strings, another proto path).

const assert = require('node:assert/strict');
const fs = require('node:fs');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const { describe, it } = require('node:test');
const {
  client: { RotsyncClient, DEFAULT_PROTO_ROOT },
  serverForFile, unique, rejectsWith, waitFor, assertSameRotation,
} = require('./fixture');

const ctx = serverForFile(['--tick-hz', '30']);

/** Every item of an async iterator, bounded in count. */
async function collect(iterable, max = 1000) {
  const items = [];
  for await (const item of iterable) {
    items.push(item);
    assert.ok(items.length <= max, `more than ${max} items`);
  }
  return items;
}

describe('rooms', () => {
  it('createRoom, getRoom, deleteRoom', async () => {
    const c = ctx.client;
    const roomId = unique('room');
    const room = await c.createRoom({ roomId, tickHz: 120 });
    assert.equal(room.roomId, roomId);
    assert.equal(room.tickHz, 120);
    assert.equal(room.objectCount, 0);
    assert.equal(typeof room.createTime.seconds, 'number');
    // tickHz omitted: the server's --tick-hz; the positional form works too.
    const other = unique('room');
    assert.equal((await c.createRoom(other)).tickHz, 30);

    await c.createObject(roomId, { objectId: 'a' });
    const got = await c.getRoom(roomId);
    assert.equal(got.objectCount, 1);
    // last_tick advances as the room ticks.
    await waitFor(async () => (await c.getRoom(roomId)).lastTick > got.lastTick, 'a tick');

    assert.equal(await c.deleteRoom(roomId), undefined);
    await rejectsWith(c.getRoom(roomId), 'NOT_FOUND', [roomId]);
    await c.deleteRoom(other);
  });

  it('listRooms: pages of pageSize, and an iterator over all pages', async () => {
    const c = ctx.client;
    const prefix = unique('list');
    const mine = ['c', 'a', 'e', 'b', 'd'].map((s) => `${prefix}-${s}`);
    for (const roomId of mine) await c.createRoom({ roomId });
    const first = await c.listRoomsPage({ pageSize: 2 });
    assert.equal(first.rooms.length, 2);
    assert.notEqual(first.nextPageToken, '');
    const second = await c.listRoomsPage({ pageSize: 2, pageToken: first.nextPageToken });
    assert.ok(second.rooms[0].roomId > first.rooms[1].roomId, 'ordered by id across pages');

    const all = (await collect(c.listRooms({ pageSize: 2 }))).map((r) => r.roomId);
    assert.deepEqual(all, [...all].sort(), 'ordered by id');
    assert.equal(new Set(all).size, all.length, 'no room twice');
    assert.deepEqual(all.filter((id) => id.startsWith(`${prefix}-`)), [...mine].sort());
    // The same rooms as one big page.
    const big = await c.listRoomsPage({ pageSize: 1000 });
    assert.deepEqual(big.rooms.map((r) => r.roomId), all);
    assert.equal(big.nextPageToken, '');
    for (const roomId of mine) await c.deleteRoom(roomId);
  });
});

describe('objects', () => {
  it('createObject returns the object; getObject and setObjectSpeed', async () => {
    const c = ctx.client;
    const roomId = unique('room');
    await c.createRoom({ roomId });
    const orientation = { x: 0, y: Math.sin(0.2), z: 0, w: Math.cos(0.2) };
    const o = await c.createObject(roomId, {
      objectId: 'ship', orientation, maxSpeedRadPerS: 2.5, owner: 'p1', position: [1, -2, 3.5],
    });
    assert.equal(o.objectId, 'ship');
    assert.equal(o.owner, 'p1');
    assert.deepEqual(o.position, { x: 1, y: -2, z: 3.5 });
    assert.equal(o.maxSpeedRadPerS, 2.5);
    assert.equal(o.atTarget, true);
    assertSameRotation(o.orientation, orientation, 1e-6, 'orientation');
    // Without orientation and position: identity, and no position.
    const plain = await c.createObject(roomId, { objectId: 'rock' });
    assert.deepEqual(plain.orientation, { x: 0, y: 0, z: 0, w: 1 });
    assert.equal(plain.position, null);
    assert.equal(plain.maxSpeedRadPerS, 0);

    // The new speed applies from the next tick, and GetObject shows the
    // state as of the last one.
    await c.setObjectSpeed(roomId, 'ship', 0.75);
    const got = await waitFor(async () => {
      const state = await c.getObject(roomId, 'ship');
      return state.maxSpeedRadPerS === 0.75 && state;
    }, 'the new speed');
    assert.equal(got.owner, 'p1');
  });

  it('listObjects pages, iterates and reflects deleteObject', async () => {
    const c = ctx.client;
    const roomId = unique('room');
    await c.createRoom({ roomId });
    const idsCreated = ['o3', 'o1', 'o4', 'o2', 'o5'];
    for (const objectId of idsCreated) await c.createObject(roomId, { objectId });
    const page = await c.listObjectsPage(roomId, { pageSize: 3 });
    assert.deepEqual(page.objects.map((o) => o.objectId), ['o1', 'o2', 'o3']);
    assert.notEqual(page.nextPageToken, '');
    const all = await collect(c.listObjects(roomId, { pageSize: 2 }));
    assert.deepEqual(all.map((o) => o.objectId), ['o1', 'o2', 'o3', 'o4', 'o5']);

    assert.equal(await c.deleteObject(roomId, 'o3'), undefined);
    const after = await collect(c.listObjects(roomId));
    assert.deepEqual(after.map((o) => o.objectId), ['o1', 'o2', 'o4', 'o5']);
    await rejectsWith(c.getObject(roomId, 'o3'), 'NOT_FOUND', ['o3']);
  });

  it('listObjects of an unknown room rejects on the first read', async () => {
    await assert.rejects(collect(ctx.client.listObjects('ghost')), (err) => err.codeName === 'NOT_FOUND');
  });
});

describe('client options', () => {
  it("longs: 'string' returns uint64 fields as decimal strings", async () => {
    const c = ctx.server.client({ longs: 'string' });
    const roomId = unique('room');
    const room = await c.createRoom({ roomId });
    assert.equal(typeof room.lastTick, 'string');
    assert.equal(typeof room.createTime.seconds, 'string');
    const o = await c.createObject(roomId, { objectId: 'a' });
    assert.match(o.lastChangedTick, /^\d+$/);
    const push = c.pushTargets(roomId);
    await push.send([]);
    assert.equal(await push.close(), '0');
  });

  it('protoPath loads the service from another copy of rotsync.proto', async () => {
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'rotsync-proto-'));
    try {
      const copy = path.join(dir, 'rotsync.proto');
      fs.copyFileSync(path.join(DEFAULT_PROTO_ROOT, 'rotsync/v1/rotsync.proto'), copy);
      const c = new RotsyncClient(ctx.server.address, { protoPath: copy });
      try {
        const roomId = unique('room');
        assert.equal((await c.createRoom({ roomId })).roomId, roomId);
      } finally {
        await c.close();
      }
      assert.throws(() => new RotsyncClient(ctx.server.address,
        { protoPath: path.join(dir, 'missing.proto') }), /missing\.proto|ENOENT/);
    } finally {
      fs.rmSync(dir, { recursive: true, force: true });
    }
  });

  it('timeoutMs bounds unary calls with DEADLINE_EXCEEDED', async () => {
    // A listener that accepts connections and never answers: the call can
    // only end by its deadline.
    const sockets = new Set();
    const silent = net.createServer((socket) => sockets.add(socket));
    await new Promise((resolve) => silent.listen(0, '127.0.0.1', resolve));
    const c = new RotsyncClient(`127.0.0.1:${silent.address().port}`, { timeoutMs: 300 });
    try {
      const started = Date.now();
      await rejectsWith(c.getRoom('x'), 'DEADLINE_EXCEEDED');
      assert.ok(Date.now() - started >= 250, 'rejected before the deadline');
    } finally {
      await c.close();
      for (const socket of sockets) socket.destroy();
      await new Promise((resolve) => silent.close(resolve));
    }
  });
});
