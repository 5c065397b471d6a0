'use strict';
// The COMPACT decoder (client/node/src/compact.js) against frames built here
// by a test-side encoder (compact_encoder.js, from the proto's spec): index
// list edge cases, every precision within its bound, every malformed
// payload, the wire shape proto-loader gives, and FrameStream's use of it.
// No server.

const assert = require('node:assert/strict');
const { EventEmitter } = require('node:events');
const { describe, it } = require('node:test');
const {
  CompactDecoder, CompactFrameError, RoomState, FrameStream, SyncStream, FrameEncoding, RotsyncClient,
} = require('../../../client/node');
const {
  indexRuns, decodeIndexList, decodeOrientations, MAX_INDEX,
} = require('../../../client/node/src/compact');
const { subscribeRequest, resumeDecoder } = require('../../../client/node/src/streams');
const { loadServices } = require('../../../client/node/src/proto');
const enc = require('./compact_encoder');

const { yaw, compactFrame, pairs } = enc;
const ids = (state) => [...state.objects.keys()].sort();
const table = (decoder) => Object.fromEntries(decoder.table);

function throwsCompact(fn, pattern) {
  assert.throws(fn, (err) => {
    assert.ok(err instanceof CompactFrameError, `${err}`);
    assert.equal(err.code, 'ERR_ROTSYNC_COMPACT_FRAME');
    assert.match(err.message, pattern);
    return true;
  });
}

describe('index lists', () => {
  it('decodes the proto\'s examples', () => {
    assert.deepEqual(enc.indexList([3, 4, 5, 9]), pairs([3, 2], [3, 0]));
    assert.deepEqual(decodeIndexList(pairs([3, 2], [3, 0])), [3, 4, 5, 9]);
    assert.deepEqual(indexRuns(pairs([0, 999])), [{ first: 0, count: 1000 }]);
    assert.equal(decodeIndexList(pairs([0, 999])).length, 1000);
  });

  it('handles the edge cases', () => {
    assert.deepEqual(decodeIndexList(Buffer.alloc(0)), []);
    assert.deepEqual(decodeIndexList(undefined), []);
    assert.deepEqual(decodeIndexList(pairs([0, 0])), [0]);
    assert.deepEqual(decodeIndexList(pairs([MAX_INDEX, 0])), [MAX_INDEX]);
    assert.deepEqual(decodeIndexList(pairs([MAX_INDEX - 2, 2])), [MAX_INDEX - 2, MAX_INDEX - 1, MAX_INDEX]);
    assert.deepEqual(decodeIndexList(pairs([1, 0], [0, 1], [0, 0])), [1, 2, 3, 4]);
    assert.deepEqual(decodeIndexList(pairs([300, 0], [16384, 1])), [300, 16685, 16686]);
    assert.deepEqual(decodeIndexList(Buffer.from([0x85, 0x00, 0x00])), [5]); // non-minimal 0
  });

  it('round-trips', () => {
    const random = enc.rng(7);
    for (let n = 0; n < 300; n += 1) {
      const range = [5, 200, 70000][n % 3];
      const set = new Set();
      const size = Math.floor(random() * 6);
      while (set.size < Math.min(size, range)) set.add(Math.floor(random() * range));
      const list = [...set].sort((a, b) => a - b);
      assert.deepEqual(decodeIndexList(enc.indexList(list)), list);
    }
  });

  it('refuses malformed lists, naming the field', () => {
    const cases = [
      [Buffer.from([0x80]), /truncated varint/],
      [Buffer.from([0x03]), /no extra/],
      [Buffer.from([0x03, 0x02, 0x81]), /truncated varint/],
      [Buffer.alloc(11, 0xff), /longer than 10 bytes/],
      [pairs([MAX_INDEX, 0], [0, 0]), /not strictly increasing/],
      [pairs([MAX_INDEX, 1]), /not strictly increasing/],
      [pairs([2n ** 63n, 0]), /not strictly increasing/],
    ];
    for (const [data, pattern] of cases) {
      throwsCompact(() => indexRuns(data, 'changed'), pattern);
      throwsCompact(() => indexRuns(data, 'changed'), /^changed: /);
    }
    throwsCompact(() => indexRuns('AAE=', 'removed'), /removed is not bytes/);
  });
});

describe('orientations', () => {
  const SPECIAL = [[0, 0, 0, 1], [0, 0, 0, -1], [1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0],
    [0.5, 0.5, 0.5, 0.5], [-0.5, 0.5, -0.5, 0.5], yaw(90), yaw(179.9), yaw(-45),
    [0.5, 0.5, 0.5, -0.5], [Math.SQRT1_2, 0, 0, Math.SQRT1_2], [0.5, -0.5, 0.5 + 1e-9, 0.5]];

  function check(bits, quats) {
    const decoded = decodeOrientations(enc.orientations(quats, bits), quats.length, bits);
    assert.equal(decoded.length, quats.length);
    let worst = 0;
    decoded.forEach((d, i) => {
      assert.ok(Math.abs(d.x ** 2 + d.y ** 2 + d.z ** 2 + d.w ** 2 - 1) < 1e-12);
      worst = Math.max(worst, enc.angleDeg(quats[i], d));
    });
    assert.ok(worst <= enc.boundDeg(bits), `${bits} bits: ${worst} deg > ${enc.boundDeg(bits)}`);
  }

  it('keeps every precision within its bound', () => {
    const random = enc.rng(11);
    for (let bits = 4; bits <= 16; bits += 1) {
      const n = enc.DOCUMENTED_BOUND_DEG[bits] ? 3000 : 300;
      check(bits, [...SPECIAL, ...Array.from({ length: n }, () => enc.randomQuat(random))]);
    }
  });

  it('keeps the documented bounds near the worst case (largest component 1/2)', () => {
    // Every component +-1/2 (so the largest is 1/2), slightly perturbed.
    const random = enc.rng(5);
    const quats = Array.from({ length: 3000 }, () => {
      const q = Array.from({ length: 4 }, () => (random() < 0.5 ? -0.5 : 0.5) + (random() - 0.5) * 0.02);
      const n = Math.hypot(...q);
      return q.map((c) => c / n);
    });
    assert.ok(Math.max(...quats.map((q) => Math.max(...q.map(Math.abs)))) < 0.52);
    for (const bits of Object.keys(enc.DOCUMENTED_BOUND_DEG)) check(Number(bits), quats);
  });

  it('reads bits least significant first', () => {
    // Largest y (1), then x, z, w as 5, 10, 7 in 4 bits: 0x1E95.
    const [q] = decodeOrientations(Buffer.from([0x95, 0x1e]), 1, 4);
    const s = Math.SQRT1_2;
    const x = (10 / 15 - 1) * s;
    const z = (20 / 15 - 1) * s;
    const w = (14 / 15 - 1) * s;
    const y = Math.sqrt(1 - x * x - z * z - w * w);
    for (const [got, want] of [[q.x, x], [q.y, y], [q.z, z], [q.w, w]]) {
      assert.ok(Math.abs(got - want) < 1e-12, `${got} vs ${want}`);
    }
  });

  it('straddles bytes', () => {
    const random = enc.rng(3);
    const quats = Array.from({ length: 9 }, () => enc.randomQuat(random));
    for (const bits of [5, 7, 11, 13]) check(bits, quats);
  });

  it('wants exactly the bytes the count takes', () => {
    const data = enc.orientations([yaw(10), yaw(20)], 10);
    assert.equal(data.length, 8);
    throwsCompact(() => decodeOrientations(data.subarray(0, 7), 2, 10), /too short/);
    throwsCompact(() => decodeOrientations(Buffer.concat([data, Buffer.alloc(1)]), 2, 10), /more than/);
    throwsCompact(() => decodeOrientations(data, 3, 10), /too short/);
    for (const bits of [0, 3, 17, 32, 10.5]) {
      throwsCompact(() => decodeOrientations(Buffer.alloc(0), 0, bits), /componentBits/);
    }
  });
});

describe('CompactDecoder', () => {
  it('decodes a snapshot, then deltas, into RoomState', () => {
    const d = new CompactDecoder();
    const state = new RoomState();
    let f = d.decode(compactFrame('SNAPSHOT', 10, {
      changed: { 0: yaw(10), 1: yaw(20), 2: yaw(30) }, entries: { 0: 'a', 1: 'b', 2: 'c' },
    }));
    assert.equal(f.kind, 'FRAME_KIND_SNAPSHOT');
    assert.equal(f.tick, 10);
    assert.equal(f.roomId, 'arena');
    assert.deepEqual(f.serverTime, { seconds: 1700000000, nanos: 10 });
    assert.equal(f.componentBits, 10);
    assert.equal(f.maxErrorDeg, 0.275);
    assert.equal(f.compact, null);
    assert.deepEqual(f.removedObjectIds, []);
    assert.deepEqual(table(d), { 0: 'a', 1: 'b', 2: 'c' });
    state.apply(f);
    assert.deepEqual(ids(state), ['a', 'b', 'c']);
    assert.ok(enc.angleDeg(state.get('b').orientation, yaw(20)) < 0.275);
    assert.equal(state.get('b').euler, null);
    assert.equal(state.get('b').objectId, 'b');
    // b deleted, d created at b's index (the smallest free), a turned.
    f = d.decode(compactFrame('DELTA', 11, { changed: { 0: yaw(11), 1: yaw(-5) }, removed: [1], entries: { 1: 'd' } }));
    assert.deepEqual(f.removedObjectIds, ['b']);
    assert.deepEqual(f.objects.map((o) => o.objectId), ['a', 'd']);
    state.apply(f);
    assert.deepEqual(ids(state), ['a', 'c', 'd']);
    assert.deepEqual(table(d), { 0: 'a', 1: 'd', 2: 'c' });
    f = d.decode(compactFrame('DELTA', 12)); // a heartbeat
    assert.deepEqual([f.objects, f.removedObjectIds, f.componentBits], [[], [], 10]);
    state.apply(f);
    assert.equal(state.tick, 12);
    assert.equal(state.size, 3);
  });

  it('lists an object deleted and created again in both lists', () => {
    const d = new CompactDecoder();
    const state = new RoomState();
    state.apply(d.decode(compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1), 1: yaw(2) }, entries: { 0: 'a', 1: 'b' } })));
    let f = d.decode(compactFrame('DELTA', 2, { changed: { 0: yaw(50) }, removed: [0], entries: { 0: 'a' } }));
    assert.deepEqual([f.removedObjectIds, f.objects.map((o) => o.objectId)], [['a'], ['a']]);
    state.apply(f);
    assert.deepEqual(ids(state), ['a', 'b']);
    assert.ok(enc.angleDeg(state.get('a').orientation, yaw(50)) < 0.275);
    f = d.decode(compactFrame('DELTA', 3, { changed: { 1: yaw(3), 2: yaw(4) }, removed: [1], entries: { 1: 'c', 2: 'b' } }));
    state.apply(f);
    assert.deepEqual(ids(state), ['a', 'b', 'c']);
    assert.deepEqual(table(d), { 0: 'a', 1: 'c', 2: 'b' });
  });

  it('ignores removed indexes it does not know, and bounds a huge run by its table', () => {
    const d = new CompactDecoder();
    d.decode(compactFrame('SNAPSHOT', 1, { changed: { 7: yaw(1), 9: yaw(2) }, entries: { 7: 'a', 9: 'b' } }));
    let f = d.decode(compactFrame('DELTA', 2, { removed: [0, 1, 2, 3, 5, 100] }));
    assert.deepEqual(f.removedObjectIds, []);
    const start = Date.now();
    f = d.decode(compactFrame('DELTA', 3, { raw: { removed: pairs([8, MAX_INDEX - 8]) } }));
    assert.ok(Date.now() - start < 1000);
    assert.deepEqual(f.removedObjectIds, ['b']);
    assert.deepEqual(table(d), { 7: 'a' });
  });

  it('replaces the table at a snapshot', () => {
    const d = new CompactDecoder();
    d.decode(compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1), 1: yaw(2) }, entries: { 0: 'a', 1: 'b' } }));
    const f = d.decode(compactFrame('SNAPSHOT', 2, { changed: { 0: yaw(3) }, entries: { 0: 'z' } }));
    assert.deepEqual(f.objects.map((o) => o.objectId), ['z']);
    assert.deepEqual(table(d), { 0: 'z' });
    throwsCompact(() => d.decode(compactFrame('DELTA', 3, { changed: { 1: yaw(4) } })),
      /changed: index 1 has no index table entry/);
  });

  it('applies a coalesced frame', () => {
    const d = new CompactDecoder();
    const state = new RoomState();
    state.apply(d.decode(compactFrame('SNAPSHOT', 1, {
      changed: { 0: yaw(1), 1: yaw(2), 2: yaw(3) }, entries: { 0: 'a', 1: 'b', 2: 'c' },
    })));
    const f = d.decode(compactFrame('COALESCED', 40, {
      changed: { 0: yaw(9), 2: yaw(8), 3: yaw(7) }, removed: [0, 1], entries: { 0: 'a', 2: 'c', 3: 'd' },
    }));
    state.apply(f);
    assert.deepEqual(ids(state), ['a', 'c', 'd']);
    assert.equal(state.tick, 40);
  });

  it('decodes larger rooms at every precision within the frame\'s maxErrorDeg', () => {
    const random = enc.rng(1);
    for (const bits of [4, 9, 10, 12, 16]) {
      const changed = {};
      const entries = {};
      for (let i = 0; i < 1500; i += 3) {
        changed[i] = enc.randomQuat(random);
        entries[i] = `o${i}`;
      }
      const f = new CompactDecoder().decode(compactFrame('SNAPSHOT', 1, { changed, entries, bits }));
      assert.equal(f.objects.length, 500);
      for (const o of f.objects) {
        const q = changed[Number(o.objectId.slice(1))];
        assert.ok(enc.angleDeg(o.orientation, q) <= f.maxErrorDeg, `${bits} bits, ${o.objectId}`);
      }
    }
  });

  it('passes PROTO frames through', () => {
    const d = new CompactDecoder();
    d.decode(compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1) }, entries: { 0: 'a' } }));
    const proto = {
      roomId: 'arena', tick: 2, serverTime: null, kind: 'FRAME_KIND_DELTA', compact: null,
      objects: [{ objectId: 'a', orientation: { x: 0, y: 0, z: 0, w: 1 }, euler: null }],
      removedObjectIds: ['x'],
    };
    const f = d.decode(proto);
    assert.equal(f, proto);
    assert.equal(f.componentBits, undefined);
    assert.equal(f.maxErrorDeg, undefined);
    assert.deepEqual(table(d), { 0: 'a' });
    d.decode({ ...proto, kind: 'FRAME_KIND_SNAPSHOT' });
    assert.deepEqual(table(d), {});
  });

  it('refuses malformed frames, leaving the table as it was', () => {
    const ok = { 0: yaw(1), 1: yaw(2) };
    const two = enc.orientations(Object.values(ok), 10);
    const cases = [
      [/changed: truncated varint/, { raw: { changed: Buffer.from([0x00, 0x81]) } }],
      [/removed: truncated varint/, { raw: { removed: Buffer.from([0x80, 0x80]) } }],
      [/removed: .*no extra/, { raw: { removed: Buffer.from([0x05]) } }],
      [/changed: .*not strictly increasing/, { raw: { changed: pairs([0, 0], [MAX_INDEX, 0]), orientations: two } }],
      [/removed: .*not strictly increasing/, { raw: { removed: pairs([1, 0], [MAX_INDEX, 0]) } }],
      [/orientations: .*too short/, { changed: ok, raw: { orientations: two.subarray(0, 7) } }],
      [/orientations: .*too short/, { changed: ok, raw: { orientations: Buffer.alloc(0) } }],
      [/orientations: .*more than/, { changed: ok, raw: { orientations: Buffer.concat([two, Buffer.alloc(1)]) } }],
      [/orientations: .*more than/, { raw: { orientations: Buffer.alloc(1) } }],
      [/too short/, { raw: { changed: pairs([0, MAX_INDEX]), orientations: two } }],
      [/changed: index 5 has no index table entry/, { changed: { 0: yaw(1), 5: yaw(2) } }],
      [/componentBits is 3/, { bits: 3, changed: ok }],
      [/componentBits is 17/, { bits: 17, changed: ok }],
      [/componentBits is 0/, { bits: 0 }],
      [/maxErrorDeg/, { maxErrorDeg: NaN }],
      [/maxErrorDeg/, { maxErrorDeg: 0 }],
      [/index 3 is given twice/, { entries: {}, raw: { indexEntries: [{ index: 3, objectId: 'p' }, { index: 3, objectId: 'q' }] } }],
      [/index 7 has an empty objectId/, { entries: { 7: '' } }],
    ];
    for (const [pattern, options] of cases) {
      const d = new CompactDecoder();
      d.decode(compactFrame('SNAPSHOT', 1, { changed: ok, entries: { 0: 'a', 1: 'b' } }));
      throwsCompact(() => d.decode(compactFrame('DELTA', 2, options)), pattern);
      assert.deepEqual(table(d), { 0: 'a', 1: 'b' }, String(pattern));
    }
    const d = new CompactDecoder();
    throwsCompact(() => d.decode({ ...compactFrame('DELTA', 2), removedObjectIds: ['a'] }), /must not also carry/);
    d.decode(compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1) }, entries: { 0: 'a' } }));
    throwsCompact(() => d.decode(compactFrame('SNAPSHOT', 2, {
      changed: { 0: yaw(1) }, entries: { 0: 'b' }, raw: { orientations: Buffer.alloc(0) },
    })), /too short/);
    assert.deepEqual(table(d), { 0: 'a' });
  });

  it('decodes the wire shape proto-loader gives', () => {
    const method = loadServices().RotsyncService.service.Subscribe;
    const frame = compactFrame('SNAPSHOT', 3, { changed: { 2: yaw(40), 3: yaw(41) }, entries: { 2: 'p', 3: 'q' } });
    const wire = method.responseSerialize({ frame });
    const received = method.responseDeserialize(wire).frame;
    assert.ok(Buffer.isBuffer(received.compact.orientations));
    const f = new CompactDecoder().decode(received);
    assert.deepEqual(f.objects.map((o) => o.objectId), ['p', 'q']);
    assert.ok(enc.angleDeg(f.objects[0].orientation, yaw(40)) < 0.275);
    // A PROTO frame from the wire has compact null: passed through.
    const proto = method.responseDeserialize(method.responseSerialize({ frame: { roomId: 'r', kind: 'FRAME_KIND_DELTA' } })).frame;
    assert.equal(proto.compact, null);
    assert.equal(new CompactDecoder().decode(proto), proto);
  });
});

// A Subscribe call's events, played by hand.
class FakeCall extends EventEmitter {
  constructor() {
    super();
    this.cancelled = false;
    this.paused = false;
  }

  cancel() {
    this.cancelled = true;
  }

  pause() {
    this.paused = true;
  }

  resume() {
    this.paused = false;
  }

  isPaused() {
    return this.paused;
  }
}

describe('FrameStream with COMPACT frames', () => {
  it('decodes frames as they are read, so the table is the last read frame\'s', async () => {
    const call = new FakeCall();
    const stream = new FrameStream(call);
    call.emit('data', { frame: compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1) }, entries: { 0: 'a' } }) });
    call.emit('data', { frame: compactFrame('DELTA', 2, { changed: { 1: yaw(2) }, removed: [0], entries: { 1: 'b' } }) });
    assert.deepEqual(table(stream.decoder), {}); // queued, not yet read
    let f = (await stream.next()).value;
    assert.deepEqual(f.objects.map((o) => o.objectId), ['a']);
    assert.deepEqual(table(stream.decoder), { 0: 'a' });
    assert.equal(stream.lastFrame, f);
    f = (await stream.next()).value;
    assert.deepEqual([f.removedObjectIds, f.objects.map((o) => o.objectId)], [['a'], ['b']]);
    // A reader already waiting gets the frame decoded at once.
    const pending = stream.next();
    call.emit('data', { frame: compactFrame('DELTA', 3, { changed: { 1: yaw(3) } }) });
    assert.equal((await pending).value.tick, 3);
    stream.cancel();
    assert.equal(call.cancelled, true);
  });

  it('fails the read of a malformed frame, cancels the call, and ends', async () => {
    for (const waiting of [false, true]) {
      const call = new FakeCall();
      const stream = new FrameStream(call);
      call.emit('data', { frame: compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1) }, entries: { 0: 'a' } }) });
      assert.equal((await stream.next()).value.tick, 1);
      const bad = { frame: compactFrame('DELTA', 2, { changed: { 3: yaw(2) } }) };
      let read;
      if (waiting) {
        read = stream.next();
        call.emit('data', bad);
      } else {
        call.emit('data', bad);
        read = stream.next();
      }
      await assert.rejects(read, (err) => err instanceof CompactFrameError && /index 3/.test(err.message));
      assert.equal(call.cancelled, true);
      call.emit('data', { frame: compactFrame('DELTA', 3) }); // after the cancel: dropped
      assert.deepEqual(await stream.next(), { value: undefined, done: true });
      assert.equal(stream.lastFrame.tick, 1);
    }
  });

});

describe('a COMPACT resume with the previous stream\'s decoder', () => {
  const resume = { encoding: 'compact', resumeFromTick: 1, resumeTickTime: { seconds: 1700000000, nanos: 1 } };

  it('applies the COALESCED first frame to a copy of the previous table', async () => {
    const oldCall = new FakeCall();
    const old = new FrameStream(oldCall);
    oldCall.emit('data', { frame: compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1), 1: yaw(2) }, entries: { 0: 'a', 1: 'b' } }) });
    const state = new RoomState();
    state.apply((await old.next()).value);
    const start = resumeDecoder(subscribeRequest('arena', resume), old.decoder);
    assert.notEqual(start, old.decoder);
    assert.deepEqual(table(start), { 0: 'a', 1: 'b' });
    assert.equal(start.componentBits, 10);
    // What the old decoder does afterwards does not reach the copy.
    old.decoder.decode(compactFrame('DELTA', 2, { removed: [0, 1], changed: { 2: yaw(3) }, entries: { 2: 'z' } }));
    assert.deepEqual(table(start), { 0: 'a', 1: 'b' });
    // a removed (index 0), c given index 0 again, b turned by its old index.
    const call = new FakeCall();
    const stream = new FrameStream(call, { decoder: start });
    assert.equal(stream.decoder, start);
    call.emit('data', { frame: compactFrame('COALESCED', 5, { changed: { 0: yaw(4), 1: yaw(5) }, removed: [0], entries: { 0: 'c' } }) });
    const f = (await stream.next()).value;
    assert.equal(f.kind, 'FRAME_KIND_COALESCED');
    assert.deepEqual(f.removedObjectIds, ['a']);
    assert.deepEqual(f.objects.map((o) => o.objectId).sort(), ['b', 'c']);
    state.apply(f);
    assert.deepEqual(ids(state), ['b', 'c']);
    assert.ok(enc.angleDeg(state.get('b').orientation, yaw(5)) < 0.3);
    assert.deepEqual(table(stream.decoder), { 0: 'c', 1: 'b' });
    old.cancel();
    stream.cancel();
  });

  it('SyncStream.subscribe takes the decoder option (a copy)', async () => {
    const given = new CompactDecoder();
    given.decode(compactFrame('SNAPSHOT', 1, { changed: { 0: yaw(1) }, entries: { 0: 'a' } }));
    const call = new FakeCall();
    const written = [];
    call.write = (message, done) => { written.push(message); done(); };
    call.end = () => {};
    const stream = new SyncStream(call);
    await stream.subscribe('arena', { ...resume, decoder: given });
    assert.notEqual(stream.decoder, given);
    assert.deepEqual(table(stream.decoder), { 0: 'a' });
    assert.equal(written[0].subscribe.decoder, undefined); // not part of the request
    await assert.rejects(stream.subscribe('arena', resume), (err) => err instanceof TypeError && /decoder/.test(err.message));
    stream.cancel();
  });

  it('checks the option before the call', () => {
    const compactResume = subscribeRequest('r', resume);
    assert.throws(() => resumeDecoder(compactResume, undefined), (err) => err instanceof TypeError && /decoder/.test(err.message));
    assert.throws(() => resumeDecoder(subscribeRequest('r', { ...resume, resumeFromTick: '7' })), /decoder/);
    assert.throws(() => resumeDecoder(compactResume, new Map()), (err) => err instanceof TypeError && /decoder/.test(err.message));
    for (const proto of [subscribeRequest('r', { resumeFromTick: 3, resumeTickTime: { seconds: 1 } }),
      subscribeRequest('r', { encoding: 'proto' })]) {
      assert.equal(resumeDecoder(proto, undefined), undefined);
      assert.throws(() => resumeDecoder(proto, new CompactDecoder()), (err) => err instanceof TypeError && /decoder/.test(err.message));
    }
    // COMPACT without a resume: no decoder needed; one given is copied
    // (the SNAPSHOT that comes first replaces its table).
    assert.equal(resumeDecoder(subscribeRequest('r', { encoding: 'compact', resumeFromTick: 0 })), undefined);
    const d = new CompactDecoder();
    assert.notEqual(resumeDecoder(subscribeRequest('r', { encoding: 'compact' }), d), d);
  });

  it('the client refuses a COMPACT resume without a decoder before any call', async () => {
    // Nothing listens there: a call that went out would fail UNAVAILABLE.
    const client = new RotsyncClient('127.0.0.1:1');
    try {
      for (const call of ['subscribe', 'sync']) {
        assert.throws(() => client[call]('r', resume), (err) => err instanceof TypeError && /decoder/.test(err.message));
        assert.throws(() => client[call]('r', { decoder: new CompactDecoder() }), /decoder/);
      }
    } finally {
      await client.close();
    }
  });
});

describe('subscribe options', () => {
  it('builds the SubscribeRequest', () => {
    const r = subscribeRequest('arena', {
      objectIds: ['a'], frameIntervalTicks: 3, encoding: 'compact', maxErrorDeg: 0.1,
      resumeFromTick: 42, resumeTickTime: { seconds: 1700000000, nanos: 5 },
    });
    assert.deepEqual(r, {
      roomId: 'arena', objectIds: ['a'], eulerSequence: '', frameIntervalTicks: 3,
      encoding: 'FRAME_ENCODING_COMPACT', maxErrorDeg: 0.1, resumeFromTick: 42,
      resumeTickTime: { seconds: 1700000000, nanos: 5 },
    });
    assert.equal(subscribeRequest('r').encoding, 'FRAME_ENCODING_UNSPECIFIED');
    assert.equal(subscribeRequest('r').resumeTickTime, undefined);
    for (const [value, want] of [['proto', 'FRAME_ENCODING_PROTO'], ['COMPACT', 'FRAME_ENCODING_COMPACT'],
      [FrameEncoding.PROTO, 'FRAME_ENCODING_PROTO'], [FrameEncoding.COMPACT, 'FRAME_ENCODING_COMPACT'], [2, 'FRAME_ENCODING_COMPACT']]) {
      assert.equal(subscribeRequest('r', { encoding: value }).encoding, want);
    }
    // It serialises as the proto says.
    const method = loadServices().RotsyncService.service.Subscribe;
    const back = method.requestDeserialize(method.requestSerialize(r));
    assert.equal(back.encoding, 'FRAME_ENCODING_COMPACT');
    assert.equal(back.frameIntervalTicks, 3);
    assert.equal(back.resumeFromTick, 42);
    assert.deepEqual(back.resumeTickTime, { seconds: 1700000000, nanos: 5 });
  });

  it('refuses what the server could not tell', () => {
    assert.throws(() => subscribeRequest('r', { encoding: 'zip' }), TypeError);
    assert.throws(() => subscribeRequest('r', { encoding: 7 }), TypeError);
    assert.throws(() => subscribeRequest('r', { resumeFromTick: 3, resumeTickTime: 12345 }), /resumeTickTime/);
    assert.equal(subscribeRequest('r', { resumeFromTick: 3, resumeTickTime: { seconds: '7' } }).resumeTickTime.nanos, 0);
  });
});
