"""rotsync_client: the Python client of rotsync.v1 (Debian's python3-grpcio).

    from rotsync_client import Client, Target

See client/python/README.md; the conventions are those of
proto/rotsync/v1/rotsync.proto (quaternions (x, y, z, w), radians unless
degrees=True, right-handed, +Z forward for look-at).
"""
from .auth import PlaintextTokenError, is_loopback_target, tls_files
from .client import Client
from .compact import CompactDecoder, CompactFrameError
from .errors import (AlreadyExistsError, InvalidArgumentError, NotFoundError,
                     PermissionDeniedError, ResourceExhaustedError, RotsyncError,
                     UnauthenticatedError, UnavailableError)
from .interpolation import (EXTRAPOLATED, HELD, INTERPOLATED, InterpolatedRoom,
                            InterpolatedSample, slerp)
from .room_state import RoomState
from .segments import Rest, SegmentsDecoder, SegmentsFrameError, Turn
from .streams import Subscription, SyncStream, TargetPusher
from .targets import Target
from .types import EulerState, Frame, ObjectInfo, ObjectState, RoomInfo

__all__ = [
    "Client", "Target", "RoomState", "Frame", "ObjectState", "EulerState", "ObjectInfo",
    "RoomInfo",
    "Subscription", "SyncStream", "TargetPusher", "RotsyncError", "InvalidArgumentError",
    "NotFoundError", "AlreadyExistsError", "ResourceExhaustedError", "UnavailableError",
    "UnauthenticatedError", "PermissionDeniedError", "PlaintextTokenError", "tls_files",
    "is_loopback_target", "CompactDecoder", "CompactFrameError", "InterpolatedRoom",
    "InterpolatedSample", "slerp", "INTERPOLATED", "HELD", "EXTRAPOLATED", "SegmentsDecoder",
    "SegmentsFrameError", "Rest", "Turn",
]
