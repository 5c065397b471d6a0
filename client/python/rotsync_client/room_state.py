"""RoomState: a room's objects as one subscriber's frames describe them."""
from types import MappingProxyType
from typing import Mapping, Optional

from .types import Frame, ObjectState


class RoomState:
    """The watched objects of one stream, kept up to date from its frames.

    Feed it every Frame of one Subscription or SyncStream, in order::

        state = RoomState()
        for frame in client.subscribe("arena"):
            state.apply(frame)
            for object_id, s in state.objects.items():
                ...  # s.orientation

    apply() follows rotsync.v1.Frame: a SNAPSHOT replaces the state; a DELTA
    or COALESCED frame removes its `removed` ids first, then sets its
    `objects`. So an id in both (deleted and created again between two
    frames) ends present with the new object's state; an id only among the
    removals ends absent (removing one never seen does nothing). An empty
    DELTA (a heartbeat) changes nothing but `tick`. Not thread-safe.
    """

    def __init__(self):
        self._objects = {}
        self.tick = 0  # of the last frame applied; 0 before the first
        self.has_snapshot = False  # before one, only what deltas told

    def apply(self, frame: Frame) -> None:
        if frame.kind == "SNAPSHOT":
            self._objects.clear()
            self.has_snapshot = True
        # Removals first: an id in both lists is a new object of that id.
        for object_id in frame.removed:
            self._objects.pop(object_id, None)
        self._objects.update(frame.objects)
        self.tick = frame.tick

    @property
    def objects(self) -> Mapping[str, ObjectState]:
        """A read-only view: object id -> ObjectState."""
        return MappingProxyType(self._objects)

    def get(self, object_id: str) -> Optional[ObjectState]:
        return self._objects.get(object_id)

    def __contains__(self, object_id) -> bool:
        return object_id in self._objects

    def __len__(self) -> int:
        return len(self._objects)

    def clear(self) -> None:
        """Forgets everything (for a new stream)."""
        self._objects.clear()
        self.tick = 0
        self.has_snapshot = False
