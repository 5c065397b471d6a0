'use strict';
// Golden COMPACT frames from the server's C++ encoder
// (tests/data/wire/compact_frames.json) through the Node client's decoding
// (proto-loader's deserializer, as a stream receives them), CompactDecoder
// and RoomState. No server.
//
// The file: {"streams": [{"name", "frames": [{"hex": serialized
// rotsync.v1.SubscribeResponse, "state": {object id: [x, y, z, w]}}]}]},
// "state" being the server's exact orientation of every object the stream
// holds after that frame. Each stream is decoded in order by one decoder;
// after every frame the ids must be exactly the state's, and each
// orientation within the frame's compact.maxErrorDeg (+ 1e-9) of the
// server's, the angle being 2 acos(|dot|) in degrees.
// ROTSYNC_COMPACT_GOLDEN overrides the file's path.

const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { describe, it } = require('node:test');
const { CompactDecoder, RoomState } = require('../../../client/node');
const { loadServices } = require('../../../client/node/src/proto');
const { angleDeg } = require('./compact_encoder');

const GOLDEN = process.env.ROTSYNC_COMPACT_GOLDEN
  || path.resolve(__dirname, '..', '..', 'data', 'wire', 'compact_frames.json');

describe('golden COMPACT frames', () => {
  it('decode to the server\'s state after every frame', () => {
    assert.ok(fs.existsSync(GOLDEN), `golden file missing: ${GOLDEN} (the server's encoder writes it)`);
    const golden = JSON.parse(fs.readFileSync(GOLDEN, 'utf8'));
    assert.ok(Array.isArray(golden.streams) && golden.streams.length > 0, `${GOLDEN}: no streams`);
    const { responseDeserialize } = loadServices().RotsyncService.service.Subscribe;
    let checked = 0;
    golden.streams.forEach((stream, s) => {
      const name = stream.name || `stream ${s}`;
      assert.ok(Array.isArray(stream.frames) && stream.frames.length > 0, `${name}: no frames`);
      const decoder = new CompactDecoder();
      const state = new RoomState();
      stream.frames.forEach((entry, f) => {
        const { frame: received } = responseDeserialize(Buffer.from(entry.hex, 'hex'));
        const where = `${name}, frame ${f} (tick ${received.tick}, ${received.kind})`;
        assert.ok(received.compact, `${where}: not a COMPACT frame`);
        const frame = decoder.decode(received);
        state.apply(frame);
        assert.deepEqual([...state.objects.keys()].sort(), Object.keys(entry.state).sort(), `${where}: ids`);
        const tolerance = frame.maxErrorDeg + 1e-9;
        for (const [objectId, q] of Object.entries(entry.state)) {
          const got = state.get(objectId).orientation;
          const error = angleDeg(got, q);
          assert.ok(error <= tolerance, `${where}: ${objectId} decoded ${JSON.stringify(got)}, server `
            + `${JSON.stringify(q)}: ${error.toFixed(6)} deg > maxErrorDeg ${frame.maxErrorDeg}`);
        }
        checked += 1;
      });
    });
    assert.ok(checked > 0);
  });
});
