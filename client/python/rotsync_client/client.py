"""Client: every rotsync.v1 call, with plain Python values in and out.

    with Client("127.0.0.1:50051") as c:
        c.create_room("arena", tick_hz=60)
        c.create_object("arena", "ship", max_speed=1.5)
        c.set_target("arena", "ship", Target.euler("YXZ", 90, 0, 0, degrees=True))
        with c.subscribe("arena") as frames:
            for frame in frames: ...

Every call takes an optional `timeout` (seconds; default the client's,
10 s) and raises RotsyncError on failure. One Client holds one channel;
it is thread-safe, as gRPC channels are.
"""
import grpc

from ._stubs import health_pb2, health_pb2_grpc, pb, pb_grpc
from .errors import from_rpc_error
from .streams import Subscription, SyncStream, TargetPusher, object_targets
from .targets import quaternion_message
from .types import ObjectInfo, RoomInfo, quat_tuple


class Client:
    def __init__(self, target, timeout=10.0, channel=None, options=()):
        """`target` is HOST:PORT (plaintext; pass `channel` for TLS or other
        options)."""
        self._channel = channel or grpc.insecure_channel(target, options=list(options))
        self._owns_channel = channel is None
        self._stub = pb_grpc.RotsyncServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)
        self.timeout = timeout

    def close(self):
        if self._owns_channel:
            self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def wait_ready(self, timeout=10.0):
        """Blocks until the channel connects; TimeoutError after `timeout`."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout)
        except grpc.FutureTimeoutError:
            raise TimeoutError(f"not connected within {timeout} s") from None

    def _call(self, method, request, timeout):
        try:
            return method(request, timeout=self.timeout if timeout is None else timeout)
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None

    # Rooms.
    def create_room(self, room_id, tick_hz=0.0, timeout=None):
        """tick_hz 0: the server's default."""
        r = self._call(self._stub.CreateRoom,
                       pb.CreateRoomRequest(room_id=room_id, tick_hz=tick_hz), timeout)
        return RoomInfo.from_message(r.room)

    def get_room(self, room_id, timeout=None):
        return RoomInfo.from_message(
            self._call(self._stub.GetRoom, pb.GetRoomRequest(room_id=room_id), timeout).room)

    def list_rooms(self, page_size=0, timeout=None):
        """Every room, fetching page after page as the iteration goes."""
        token = ""
        while True:
            r = self._call(self._stub.ListRooms,
                           pb.ListRoomsRequest(page_size=page_size, page_token=token), timeout)
            for room in r.rooms:
                yield RoomInfo.from_message(room)
            token = r.next_page_token
            if not token:
                return

    def delete_room(self, room_id, timeout=None):
        self._call(self._stub.DeleteRoom, pb.DeleteRoomRequest(room_id=room_id), timeout)

    # Objects.
    def create_object(self, room_id, object_id, orientation=(0.0, 0.0, 0.0, 1.0), max_speed=0.0,
                      owner="", position=None, timeout=None):
        """max_speed in rad/s (0 holds it still); position (x, y, z) is what
        look-at-point targets are seen from."""
        request = pb.CreateObjectRequest(room_id=room_id, object_id=object_id,
                                         orientation=quaternion_message(orientation),
                                         max_speed_rad_per_s=max_speed, owner=owner)
        if position is not None:
            x, y, z = (float(c) for c in position)
            request.position.CopyFrom(pb.Vector3(x=x, y=y, z=z))
        return ObjectInfo.from_message(self._call(self._stub.CreateObject, request, timeout).object)

    def get_object(self, room_id, object_id, timeout=None):
        request = pb.GetObjectRequest(room_id=room_id, object_id=object_id)
        return ObjectInfo.from_message(self._call(self._stub.GetObject, request, timeout).object)

    def list_objects(self, room_id, page_size=0, timeout=None):
        """Every object of the room, by id, page after page."""
        token = ""
        while True:
            r = self._call(self._stub.ListObjects,
                           pb.ListObjectsRequest(room_id=room_id, page_size=page_size,
                                                 page_token=token), timeout)
            for o in r.objects:
                yield ObjectInfo.from_message(o)
            token = r.next_page_token
            if not token:
                return

    def delete_object(self, room_id, object_id, timeout=None):
        self._call(self._stub.DeleteObject,
                   pb.DeleteObjectRequest(room_id=room_id, object_id=object_id), timeout)

    def set_speed(self, room_id, object_id, max_speed, timeout=None):
        self._call(self._stub.SetObjectSpeed,
                   pb.SetObjectSpeedRequest(room_id=room_id, object_id=object_id,
                                            max_speed_rad_per_s=max_speed), timeout)

    # Targets.
    def set_target(self, room_id, object_id, target, timeout=None):
        """Applies at the room's next tick. Returns the target resolved to a
        quaternion (for a relative target: the rotation)."""
        r = self._call(self._stub.SetTarget,
                       pb.SetTargetRequest(room_id=room_id, object_id=object_id,
                                           target=target.message), timeout)
        return quat_tuple(r.resolved)

    def batch_set_targets(self, room_id, targets, timeout=None):
        """All or nothing: {object_id: Target} or [(object_id, Target)].
        Returns how many were accepted."""
        r = self._call(self._stub.BatchSetTargets,
                       pb.BatchSetTargetsRequest(room_id=room_id, targets=object_targets(targets)),
                       timeout)
        return r.accepted_count

    def push_targets(self, room_id):
        """A TargetPusher (PushTargets stream): send() targets, close()."""
        return TargetPusher(self._stub, room_id)

    # Streams.
    def subscribe(self, room_id, object_ids=(), euler_sequence=""):
        """A Subscription: iterate it for Frames (a snapshot first). Only
        the objects named, when any are; with euler_sequence ("YXZ"),
        frames also carry Euler angles in degrees."""
        request = pb.SubscribeRequest(room_id=room_id, object_ids=list(object_ids),
                                      euler_sequence=euler_sequence)
        return Subscription(self._stub.Subscribe(request))

    def sync(self, room_id, object_ids=(), euler_sequence=""):
        """A SyncStream: frames as subscribe(), and send() to push targets."""
        request = pb.SubscribeRequest(room_id=room_id, object_ids=list(object_ids),
                                      euler_sequence=euler_sequence)
        return SyncStream(self._stub, request)

    # Health.
    def health(self, service="", timeout=None):
        """The gRPC health status name: "SERVING", "NOT_SERVING", ... for the
        server (service "") or "rotsync.v1.RotsyncService"."""
        r = self._call(self._health.Check, health_pb2.HealthCheckRequest(service=service), timeout)
        return health_pb2.HealthCheckResponse.ServingStatus.Name(r.status)
