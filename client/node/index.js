'use strict';
// @rotsync/client: the Node.js client of the rotsync.v1 gRPC service.
// See README.md for the API and its conventions.

const grpc = require('@grpc/grpc-js');
const { RotsyncClient } = require('./src/client');
const { Target } = require('./src/target');
const { RotsyncError } = require('./src/errors');
const { RoomState } = require('./src/room_state');
const {
  InterpolatedRoom, InterpolationStatus, slerp, localClockNs,
} = require('./src/interpolation');
const { FrameStream, SyncStream, TargetPusher } = require('./src/streams');
const { CompactDecoder, CompactFrameError } = require('./src/compact');
const { SegmentsDecoder, SegmentsFrameError, motionAt } = require('./src/segments');
const { DEFAULT_PROTO_ROOT } = require('./src/proto');
const { PlaintextTokenError, isLoopbackTarget, tlsFiles } = require('./src/auth');

// Frame.kind values, as the client returns them.
const FrameKind = Object.freeze({
  SNAPSHOT: 'FRAME_KIND_SNAPSHOT',
  DELTA: 'FRAME_KIND_DELTA',
  COALESCED: 'FRAME_KIND_COALESCED',
});

// SubscribeRequest.encoding values (the options also take 'proto', 'compact', 'segments').
const FrameEncoding = Object.freeze({
  PROTO: 'FRAME_ENCODING_PROTO',
  COMPACT: 'FRAME_ENCODING_COMPACT',
  SEGMENTS: 'FRAME_ENCODING_SEGMENTS',
});

module.exports = {
  RotsyncClient,
  Target,
  RoomState,
  InterpolatedRoom,
  InterpolationStatus,
  slerp,
  localClockNs,
  RotsyncError,
  PlaintextTokenError,
  tlsFiles,
  isLoopbackTarget,
  FrameKind,
  FrameEncoding,
  CompactDecoder,
  CompactFrameError,
  SegmentsDecoder,
  SegmentsFrameError,
  motionAt,
  // gRPC status codes by name (Status.NOT_FOUND === 5), to compare with err.code.
  Status: grpc.status,
  FrameStream,
  SyncStream,
  TargetPusher,
  DEFAULT_PROTO_ROOT,
};
