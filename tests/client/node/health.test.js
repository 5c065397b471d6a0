'use strict';
// The server's standard services: grpc.health.v1 through client.health(),
// and reflection (grpc.reflection.v1alpha, the only version it serves)
// through grpc-js with Debian's reflection.proto.

const assert = require('node:assert/strict');
const fs = require('node:fs');
const { createRequire } = require('node:module');
const { describe, it } = require('node:test');
const { serverForFile, rejectsWith, withDeadline, WAIT_MS } = require('./fixture');

// grpc-js and proto-loader as the client package installed them.
const clientRequire = createRequire(require.resolve('../../../client/node/package.json'));
const grpc = clientRequire('@grpc/grpc-js');
const protoLoader = clientRequire('@grpc/proto-loader');

const GRPC_PROTO_DIR = '/usr/share/grpc-proto'; // Debian's grpc-proto package
const REFLECTION_PROTO = 'grpc/reflection/v1alpha/reflection.proto';

const ctx = serverForFile();

/** The service names that reflection's list_services reports. */
function listServices(address) {
  assert.ok(fs.existsSync(`${GRPC_PROTO_DIR}/${REFLECTION_PROTO}`),
    `${GRPC_PROTO_DIR}/${REFLECTION_PROTO} is missing (Debian package grpc-proto)`);
  const definition = protoLoader.loadSync(REFLECTION_PROTO, {
    includeDirs: [GRPC_PROTO_DIR], keepCase: false, defaults: true, oneofs: true,
  });
  const { ServerReflection } = grpc.loadPackageDefinition(definition).grpc.reflection.v1alpha;
  const stub = new ServerReflection(address, grpc.credentials.createInsecure());
  return new Promise((resolve, reject) => {
    const call = stub.serverReflectionInfo({ deadline: Date.now() + WAIT_MS });
    call.on('data', (response) => {
      if (response.errorResponse) reject(new Error(JSON.stringify(response.errorResponse)));
      else resolve(response.listServicesResponse.service.map((s) => s.name));
      call.end();
    });
    call.on('error', reject);
    call.write({ listServices: '*' });
  }).finally(() => stub.close());
}

describe('standard services', () => {
  it('health answers SERVING for the server and for rotsync.v1.RotsyncService', async () => {
    assert.equal(await ctx.client.health(), 'SERVING');
    assert.equal(await ctx.client.health('rotsync.v1.RotsyncService'), 'SERVING');
  });

  it('health of an unknown service is NOT_FOUND', async () => {
    await rejectsWith(ctx.client.health('no.such.Service'), 'NOT_FOUND');
  });

  it('reflection v1alpha lists rotsync.v1.RotsyncService', async () => {
    const services = await withDeadline(listServices(ctx.server.address), WAIT_MS, 'list_services');
    assert.ok(services.includes('rotsync.v1.RotsyncService'), services.join(', '));
    assert.ok(services.includes('grpc.health.v1.Health'), services.join(', '));
  });
});
