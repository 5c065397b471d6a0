'use strict';
// Golden SEGMENTS frames from the server's C++ encoder
// (tests/data/wire/segments_frames.json) through the Node client's decoding
// (proto-loader's deserializer, as a stream receives them), SegmentsDecoder
// and RoomState. No server.
//
// The file: {"about", "streams": [{"name", "frames": [{"hex": serialized
// rotsync.v1.SubscribeResponse, "evaluations": [{"tick", "state": {object
// id: [x, y, z, w]}}]}]}]}, each evaluation the server's exact orientation
// of every object the stream holds at that tick after applying that frame
// (ticks from the frame's tick up to before the next frame's). Each stream
// is decoded in order by one decoder; at every evaluation the held ids must
// be exactly the state's, and each orientation the decoder evaluates at
// that tick within the frame's segments.maxErrorDeg + 1e-9 degrees of the
// server's (with 32-bit components: 1e-5 rad), the angle being
// 2 acos(|dot|). RoomState, fed the decoded frames, holds the same ids.
// ROTSYNC_SEGMENTS_GOLDEN overrides the file's path.

const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { describe, it } = require('node:test');
const { SegmentsDecoder, RoomState } = require('../../../client/node');
const { loadServices } = require('../../../client/node/src/proto');
const { angleDeg } = require('./compact_encoder');

const GOLDEN = process.env.ROTSYNC_SEGMENTS_GOLDEN
  || path.resolve(__dirname, '..', '..', 'data', 'wire', 'segments_frames.json');
const DEG = 180 / Math.PI;
const FLOAT_BITS = 32;
const FLOAT_TOLERANCE_DEG = 1e-5 * DEG;

describe('golden SEGMENTS frames', () => {
  it('evaluate to the server\'s orientations at every tick', (t) => {
    assert.ok(fs.existsSync(GOLDEN), `golden file missing: ${GOLDEN} (the server's encoder writes it)`);
    const golden = JSON.parse(fs.readFileSync(GOLDEN, 'utf8'));
    assert.ok(Array.isArray(golden.streams) && golden.streams.length > 0, `${GOLDEN}: no streams`);
    const { responseDeserialize } = loadServices().RotsyncService.service.Subscribe;
    let evaluations = 0;
    const precisions = new Set();
    golden.streams.forEach((stream, s) => {
      const name = stream.name || `stream ${s}`;
      assert.ok(Array.isArray(stream.frames) && stream.frames.length > 0, `${name}: no frames`);
      const decoder = new SegmentsDecoder();
      const state = new RoomState();
      stream.frames.forEach((entry, f) => {
        const { frame: received } = responseDeserialize(Buffer.from(entry.hex, 'hex'));
        const where = `${name}, frame ${f} (tick ${received.tick}, ${received.kind})`;
        assert.ok(received.segments, `${where}: not a SEGMENTS frame`);
        const frame = decoder.decode(received);
        state.apply(frame);
        precisions.add(frame.componentBits);
        assert.deepEqual([...state.objects.keys()].sort(), [...decoder.motions.keys()].sort(),
          `${where}: RoomState's ids`);
        const tolerance = frame.componentBits === FLOAT_BITS ? FLOAT_TOLERANCE_DEG
          : frame.maxErrorDeg + 1e-9;
        assert.ok(Array.isArray(entry.evaluations), `${where}: no evaluations`);
        for (const { tick, state: want } of entry.evaluations) {
          const got = decoder.orientationsAt(Number(tick));
          assert.deepEqual([...got.keys()].sort(), Object.keys(want).sort(), `${where}, tick ${tick}: ids`);
          for (const [objectId, q] of Object.entries(want)) {
            const error = angleDeg(got.get(objectId), q);
            assert.ok(error <= tolerance, `${where}, tick ${tick}: ${objectId} evaluated `
              + `${JSON.stringify(got.get(objectId))}, server ${JSON.stringify(q)}: ${error.toFixed(9)} deg `
              + `> ${tolerance} (componentBits ${frame.componentBits}, maxErrorDeg ${frame.maxErrorDeg}); `
              + `motion ${JSON.stringify(decoder.motions.get(objectId))}`);
          }
          evaluations += 1;
        }
      });
    });
    assert.ok(evaluations > 0, 'no evaluations in the file');
    t.diagnostic(`${evaluations} evaluations, component bits ${[...precisions].sort((a, b) => a - b).join(', ')}`);
  });
});
