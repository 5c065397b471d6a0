"""Targets: every form rotsync.v1 accepts, built from plain Python values.

Conventions (the same as the server's, proto/rotsync/v1/rotsync.proto):
quaternions are (x, y, z, w), w the scalar part; frames are right-handed and
an orientation maps object coordinates to world coordinates; look-at turns
the object's +Z (or -Z, forward="-z") toward the direction and +Y toward up;
angles are radians unless degrees=True; Euler sequences are three letters,
upper case intrinsic ("YXZ"), lower case extrinsic ("xyz").

A Target is immutable; snapped() gives the same target applied at once (no
rate limit) instead of turned toward.
"""
from ._stubs import pb

_FORWARD = {"+z": pb.FORWARD_AXIS_PLUS_Z, "-z": pb.FORWARD_AXIS_MINUS_Z}
_FRAME = {"world": pb.RELATIVE_FRAME_WORLD, "local": pb.RELATIVE_FRAME_LOCAL}


def _vec(v, name):
    x, y, z = (float(c) for c in _three(v, name))
    return pb.Vector3(x=x, y=y, z=z)


def _three(v, name):
    v = tuple(v)
    if len(v) != 3:
        raise ValueError(f"{name} must have 3 components, got {len(v)}")
    return v


def _unit(degrees):
    return pb.ANGLE_UNIT_DEGREES if degrees else pb.ANGLE_UNIT_RADIANS


def quaternion_message(q):
    """A rotsync.v1.Quaternion from (x, y, z, w)."""
    q = tuple(q)
    if len(q) != 4:
        raise ValueError(f"a quaternion has 4 components (x, y, z, w), got {len(q)}")
    x, y, z, w = (float(c) for c in q)
    return pb.Quaternion(x=x, y=y, z=z, w=w)


class Target:
    """One target for an object; build it with the class methods."""

    __slots__ = ("_message",)

    def __init__(self, message):
        self._message = message

    @classmethod
    def quaternion(cls, q):
        """Turn toward the orientation q = (x, y, z, w)."""
        return cls(pb.Target(quaternion=quaternion_message(q)))

    @classmethod
    def euler(cls, sequence, first, second, third, degrees=False):
        """Turn toward Euler angles in `sequence` ("YXZ", "xyz", ...)."""
        return cls(pb.Target(euler=_euler(sequence, first, second, third, degrees)))

    @classmethod
    def axis_angle(cls, axis, angle, degrees=False):
        """Turn toward the rotation of `angle` about `axis` (any length but 0)."""
        return cls(pb.Target(axis_angle=_axis_angle(axis, angle, degrees)))

    @classmethod
    def relative(cls, rotation, frame="world"):
        """Rotate the current target by `rotation` (a Target built by
        quaternion(), euler() or axis_angle()), about world axes
        (frame="world": target = rotation * target) or the object's own
        (frame="local": target = target * rotation). Several relative
        targets in one tick add up in arrival order."""
        if frame not in _FRAME:
            raise ValueError(f"frame must be 'world' or 'local', got {frame!r}")
        kind = rotation._message.WhichOneof("kind")
        if kind not in ("quaternion", "euler", "axis_angle"):
            raise ValueError("a relative rotation is a quaternion, euler or axis_angle target")
        r = pb.RelativeRotation(frame=_FRAME[frame])
        getattr(r, kind).CopyFrom(getattr(rotation._message, kind))
        return cls(pb.Target(relative=r))

    @classmethod
    def look_at_direction(cls, direction, up=(0, 1, 0), forward="+z"):
        """Turn the forward axis toward `direction`, +Y toward `up`."""
        return cls(pb.Target(look_at_direction=pb.LookAtDirection(
            direction=_vec(direction, "direction"), up=_vec(up, "up"),
            forward=_forward(forward))))

    @classmethod
    def look_at_point(cls, point, up=(0, 1, 0), forward="+z"):
        """Turn the forward axis toward `point` (world coordinates), seen
        from the object's position (given when it was created)."""
        return cls(pb.Target(look_at_point=pb.LookAtPoint(
            point=_vec(point, "point"), up=_vec(up, "up"), forward=_forward(forward))))

    def snapped(self):
        """The same target, set at once instead of turned toward."""
        m = pb.Target()
        m.CopyFrom(self._message)
        m.snap = True
        return Target(m)

    @property
    def message(self):
        """The rotsync.v1.Target (a copy: Targets are immutable)."""
        m = pb.Target()
        m.CopyFrom(self._message)
        return m

    def __repr__(self):
        return f"Target({self._message.WhichOneof('kind')}{', snap' if self._message.snap else ''})"


def _euler(sequence, first, second, third, degrees):
    return pb.EulerAngles(sequence=str(sequence), first=float(first), second=float(second),
                          third=float(third), unit=_unit(degrees))


def _axis_angle(axis, angle, degrees):
    return pb.AxisAngle(axis=_vec(axis, "axis"), angle=float(angle), unit=_unit(degrees))


def _forward(forward):
    if forward not in _FORWARD:
        raise ValueError(f"forward must be '+z' or '-z', got {forward!r}")
    return _FORWARD[forward]
