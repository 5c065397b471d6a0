'use strict';
// One error type for every failed call: the gRPC status as a number (code),
// its name (codeName) and the server's message (details).

const grpc = require('@grpc/grpc-js');

// 5 -> 'NOT_FOUND', from grpc-js's status enum.
const STATUS_NAMES = Object.fromEntries(
  Object.entries(grpc.status)
    .filter(([, value]) => typeof value === 'number')
    .map(([name, value]) => [value, name]),
);

class RotsyncError extends Error {
  /**
   * @param {number} code gRPC status code
   * @param {string} details the server's (or grpc-js's) message
   * @param {import('@grpc/grpc-js').Metadata} [metadata] trailing metadata
   */
  constructor(code, details, metadata) {
    const codeName = STATUS_NAMES[code] || `STATUS_${code}`;
    super(`${codeName}: ${details}`);
    this.name = 'RotsyncError';
    this.code = code;
    this.codeName = codeName;
    this.details = details;
    this.metadata = metadata;
  }
}

/** A grpc-js ServiceError (or any error) as a RotsyncError. */
function toRotsyncError(err) {
  if (err instanceof RotsyncError) return err;
  if (err && typeof err.code === 'number') {
    return new RotsyncError(err.code, err.details ?? err.message, err.metadata);
  }
  // Anything without a status (a bug in the caller's code) stays as it is.
  return err;
}

module.exports = { RotsyncError, toRotsyncError, STATUS_NAMES };
