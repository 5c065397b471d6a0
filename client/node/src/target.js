'use strict';
// Builders of rotsync.v1.Target messages (camelCase plain objects, as the
// client sends them). They check shapes (a vector has three components, a
// frame is 'world' or 'local') but not values: NaN, zero quaternions and
// the like go to the server, which rejects them with INVALID_ARGUMENT naming
// the field, the same answer every rotsync client gets.

const FORWARD_AXES = {
  '+z': 'FORWARD_AXIS_PLUS_Z',
  '-z': 'FORWARD_AXIS_MINUS_Z',
  FORWARD_AXIS_UNSPECIFIED: 'FORWARD_AXIS_UNSPECIFIED',
  FORWARD_AXIS_PLUS_Z: 'FORWARD_AXIS_PLUS_Z',
  FORWARD_AXIS_MINUS_Z: 'FORWARD_AXIS_MINUS_Z',
};

const RELATIVE_FRAMES = {
  world: 'RELATIVE_FRAME_WORLD',
  local: 'RELATIVE_FRAME_LOCAL',
  RELATIVE_FRAME_WORLD: 'RELATIVE_FRAME_WORLD',
  RELATIVE_FRAME_LOCAL: 'RELATIVE_FRAME_LOCAL',
};

// The forms a relative rotation can be given in (RelativeRotation's oneof).
const ROTATION_FORMS = ['quaternion', 'euler', 'axisAngle'];

function isVectorLike(v) {
  return Array.isArray(v) || (v !== null && typeof v === 'object' && 'x' in v);
}

/** [x, y, z] or {x, y, z} -> rotsync.v1.Vector3. */
function vector3(v, name) {
  if (Array.isArray(v) && v.length === 3) return { x: v[0], y: v[1], z: v[2] };
  if (v !== null && typeof v === 'object' && 'x' in v && 'y' in v && 'z' in v) {
    return { x: v.x, y: v.y, z: v.z };
  }
  throw new TypeError(`${name} must be [x, y, z] or {x, y, z}, not ${JSON.stringify(v)}`);
}

/** [x, y, z, w] or {x, y, z, w} (w the scalar) -> rotsync.v1.Quaternion. */
function quaternion4(q, name = 'quaternion') {
  if (Array.isArray(q) && q.length === 4) return { x: q[0], y: q[1], z: q[2], w: q[3] };
  if (q !== null && typeof q === 'object' && 'w' in q) {
    return { x: q.x ?? 0, y: q.y ?? 0, z: q.z ?? 0, w: q.w };
  }
  throw new TypeError(`${name} must be [x, y, z, w] or {x, y, z, w}, not ${JSON.stringify(q)}`);
}

function angleUnit(options) {
  return options && options.degrees ? 'ANGLE_UNIT_DEGREES' : 'ANGLE_UNIT_RADIANS';
}

function withSnap(target, options) {
  target.snap = Boolean(options && options.snap);
  return target;
}

function forwardAxis(forward) {
  if (forward === undefined || forward === null) return 'FORWARD_AXIS_UNSPECIFIED';
  const axis = FORWARD_AXES[forward];
  if (!axis) throw new TypeError(`forward must be '+z' or '-z', not ${JSON.stringify(forward)}`);
  return axis;
}

// lookAt*(v, options) is allowed as well as lookAt*(v, up, options).
function upAndOptions(up, options) {
  if (up !== undefined && up !== null && !isVectorLike(up) && options === undefined) {
    return [undefined, up];
  }
  return [up, options || {}];
}

const Target = {
  /**
   * A quaternion target: quaternion(x, y, z, w, options?) or
   * quaternion([x, y, z, w] | {x, y, z, w}, options?). w is the scalar part.
   */
  quaternion(x, y, z, w, options) {
    if (typeof x !== 'number') return withSnap({ quaternion: quaternion4(x) }, y);
    return withSnap({ quaternion: { x, y, z, w } }, options);
  },

  /**
   * Euler angles in a sequence: 'YXZ' (upper case: intrinsic) or 'xyz'
   * (lower case: extrinsic). Radians unless options.degrees.
   */
  euler(sequence, first, second, third, options) {
    return withSnap({
      euler: { sequence, first, second, third, unit: angleUnit(options) },
    }, options);
  },

  /** A rotation of angle about axis (any non-zero length). Radians unless options.degrees. */
  axisAngle(axis, angle, options) {
    return withSnap({
      axisAngle: { axis: vector3(axis, 'axis'), angle, unit: angleUnit(options) },
    }, options);
  },

  /**
   * A rotation applied to the object's current target: frame 'world'
   * (rotation * target) or 'local' (target * rotation). rotation is a
   * Target.quaternion(), Target.euler() or Target.axisAngle().
   */
  relative(rotation, frame, options) {
    const form = rotation && ROTATION_FORMS.find((f) => rotation[f]);
    if (!form) {
      throw new TypeError('relative(rotation, frame): rotation must be a Target.quaternion(), '
        + 'Target.euler() or Target.axisAngle()');
    }
    const relativeFrame = RELATIVE_FRAMES[frame];
    if (!relativeFrame) {
      throw new TypeError(`relative(rotation, frame): frame must be 'world' or 'local', `
        + `not ${JSON.stringify(frame)}`);
    }
    return withSnap({ relative: { [form]: rotation[form], frame: relativeFrame } }, options);
  },

  /**
   * Turn the forward axis (+Z, or -Z with options.forward '-z') along
   * direction and +Y toward up (default +Y). up may be omitted.
   */
  lookAtDirection(direction, up, options) {
    const [upVector, opts] = upAndOptions(up, options);
    const look = { direction: vector3(direction, 'direction'), forward: forwardAxis(opts.forward) };
    if (upVector !== undefined && upVector !== null) look.up = vector3(upVector, 'up');
    return withSnap({ lookAtDirection: look }, opts);
  },

  /**
   * Look at a point from the object's position (given at createObject).
   * Same up and options as lookAtDirection.
   */
  lookAtPoint(point, up, options) {
    const [upVector, opts] = upAndOptions(up, options);
    const look = { point: vector3(point, 'point'), forward: forwardAxis(opts.forward) };
    if (upVector !== undefined && upVector !== null) look.up = vector3(upVector, 'up');
    return withSnap({ lookAtPoint: look }, opts);
  },

  /** A copy of target that sets the orientation at once (no turning). */
  snap(target) {
    return { ...target, snap: true };
  },
};

/** [{objectId, target}] -> rotsync.v1.ObjectTarget list (for batches and streams). */
function objectTargets(targets) {
  if (!Array.isArray(targets)) {
    throw new TypeError('targets must be an array of {objectId, target}');
  }
  return targets.map(({ objectId, target }) => ({ objectId, target }));
}

module.exports = { Target, vector3, quaternion4, objectTargets };
