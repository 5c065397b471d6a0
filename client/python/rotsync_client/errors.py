"""Errors: every failed call raises RotsyncError (or a subclass by code).

The server answers a bad request with the most specific gRPC status and a
message naming the field and the value (proto/rotsync/v1/rotsync.proto,
"Errors"); `code` is the grpc.StatusCode and `details` that message.
"""
import grpc


class RotsyncError(Exception):
    def __init__(self, code, details):
        super().__init__(f"{code.name}: {details}")
        self.code = code
        self.details = details


class InvalidArgumentError(RotsyncError):
    pass


class NotFoundError(RotsyncError):
    pass


class AlreadyExistsError(RotsyncError):
    pass


class ResourceExhaustedError(RotsyncError):
    pass


class UnavailableError(RotsyncError):
    pass


class UnauthenticatedError(RotsyncError):
    """No valid credential: no token, or one malformed, expired, badly
    signed, for another audience or issuer... (the details say which; a
    stream whose token expired ends with it too)."""


class PermissionDeniedError(RotsyncError):
    """A valid credential whose role, rooms or owner labels do not allow
    the call (the details name the role, room or object)."""


_BY_CODE = {
    grpc.StatusCode.INVALID_ARGUMENT: InvalidArgumentError,
    grpc.StatusCode.NOT_FOUND: NotFoundError,
    grpc.StatusCode.ALREADY_EXISTS: AlreadyExistsError,
    grpc.StatusCode.RESOURCE_EXHAUSTED: ResourceExhaustedError,
    grpc.StatusCode.UNAVAILABLE: UnavailableError,
    grpc.StatusCode.UNAUTHENTICATED: UnauthenticatedError,
    grpc.StatusCode.PERMISSION_DENIED: PermissionDeniedError,
}


def from_rpc_error(e):
    """The RotsyncError for a grpc.RpcError raised by a call."""
    code, details = e.code(), e.details() or ""
    return _BY_CODE.get(code, RotsyncError)(code, details)
