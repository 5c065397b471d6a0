'use strict';
// Loads the rotsync.v1 and grpc.health.v1 service definitions with
// @grpc/proto-loader. Messages use camelCase field names (roomId, tickHz),
// enums are their names as strings ('FRAME_KIND_SNAPSHOT'), unset scalars
// read as their defaults, and each oneof has a virtual field naming its set
// member (target.kind === 'euler').

const path = require('node:path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');

// The repository's proto tree: client/node/src -> proto/.
const DEFAULT_PROTO_ROOT = path.resolve(__dirname, '..', '..', '..', 'proto');
const ROTSYNC_PROTO = 'rotsync/v1/rotsync.proto';

// grpc.health.v1 as a protobuf.js JSON descriptor, so that the library needs
// no health.proto on disk (the messages are those of the gRPC health
// checking protocol).
const HEALTH_DESCRIPTOR = {
  nested: {
    grpc: { nested: { health: { nested: { v1: { nested: {
      HealthCheckRequest: { fields: { service: { type: 'string', id: 1 } } },
      HealthCheckResponse: {
        fields: { status: { type: 'ServingStatus', id: 1 } },
        nested: {
          ServingStatus: {
            values: { UNKNOWN: 0, SERVING: 1, NOT_SERVING: 2, SERVICE_UNKNOWN: 3 },
          },
        },
      },
      Health: {
        methods: {
          Check: { requestType: 'HealthCheckRequest', responseType: 'HealthCheckResponse' },
        },
      },
    } } } } } },
  },
};

function loaderOptions(longs, includeDirs) {
  return {
    keepCase: false,
    longs: longs === 'string' ? String : Number,
    enums: String,
    defaults: true,
    oneofs: true,
    includeDirs,
  };
}

const cache = new Map();

/**
 * The gRPC service constructors, loaded once per (protoPath, includeDirs, longs).
 * @param {{protoPath?: string, includeDirs?: string[], longs?: 'number'|'string'}} options
 */
function loadServices({ protoPath, includeDirs = [], longs = 'number' } = {}) {
  if (longs !== 'number' && longs !== 'string') {
    throw new TypeError(`longs must be 'number' or 'string', not ${JSON.stringify(longs)}`);
  }
  const file = protoPath ? path.resolve(protoPath) : path.join(DEFAULT_PROTO_ROOT, ROTSYNC_PROTO);
  const key = JSON.stringify([file, includeDirs, longs]);
  if (!cache.has(key)) {
    // google/protobuf/timestamp.proto, the file's only import, comes with
    // protobuf.js; includeDirs are for a proto tree that adds imports.
    const options = loaderOptions(longs, includeDirs);
    const rotsync = grpc.loadPackageDefinition(protoLoader.loadSync(file, options));
    const health = grpc.loadPackageDefinition(protoLoader.fromJSON(HEALTH_DESCRIPTOR, options));
    cache.set(key, {
      RotsyncService: rotsync.rotsync.v1.RotsyncService,
      Health: health.grpc.health.v1.Health,
    });
  }
  return cache.get(key);
}

module.exports = { loadServices, DEFAULT_PROTO_ROOT, ROTSYNC_PROTO };
