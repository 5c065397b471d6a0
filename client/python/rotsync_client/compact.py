"""Decoding COMPACT frames (rotsync.v1.CompactFrame) into the values PROTO
frames give: objects by id with (x, y, z, w) orientations, removed ids.

The wire format is the one proto/rotsync/v1/rotsync.proto states at
CompactFrame (normative): objects are named by a room-scoped index, which a
per-stream table maps to object ids; index lists are varint pairs (gap,
extra); orientations are smallest-three, 2 + 3 * component_bits bits each,
packed least significant bit first.

Decoding is strict: every length, index and count is checked against the
bytes at hand before anything is built, so a malformed payload raises
CompactFrameError (naming the field and what is wrong) instead of producing
garbage, and the work is bounded by the payload's size, whatever it claims.
A frame that fails changes nothing in the decoder's table.

The index lists, the smallest-three orientations and the index table's
updates (TableUpdate) are shared with the SEGMENTS decoder (segments.py),
whose frames use them as COMPACT frames do; each helper takes the error
class to raise.

Thread-safety: a CompactDecoder belongs to one stream and is not
thread-safe; feed it that stream's frames in order, from one thread.
"""
import math
from types import MappingProxyType

from .types import Frame, ObjectState

MIN_COMPONENT_BITS = 4
MAX_COMPONENT_BITS = 16
MAX_INDEX = 2 ** 32 - 1  # CompactIndexEntry.index is a uint32
_MAX_VARINT_BYTES = 10   # a 64-bit varint
_SNAPSHOT = 1            # rotsync.v1.FRAME_KIND_SNAPSHOT
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


class CompactFrameError(ValueError):
    """A COMPACT frame that does not follow rotsync.v1.CompactFrame (a bug
    in the server, or corrupted data). The stream it came from cannot be
    decoded further: its index table may no longer match the server's."""


def read_varint(data, pos, name, error=CompactFrameError):
    """(value, next position) of the varint at data[pos:]; `error` (a
    CompactFrameError class) naming field `name` for a truncated or
    over-long one."""
    value = 0
    for i in range(_MAX_VARINT_BYTES):
        if pos + i >= len(data):
            raise error(f"{name}: truncated varint at byte {pos} (the bytes end inside it)")
        b = data[pos + i]
        value |= (b & 0x7F) << (7 * i)
        if b < 0x80:
            return value, pos + i + 1
    raise error(f"{name}: varint at byte {pos} is longer than {_MAX_VARINT_BYTES} bytes")


def index_runs(data, name="index list", error=CompactFrameError):
    """The runs of an index list (bytes of varint pairs (gap, extra)) as
    [(first index, count)], in increasing order, without expanding them.

    Raises `error` (CompactFrameError, or the SEGMENTS decoder's subclass)
    naming field `name` for a truncated varint, a pair cut in half, or an
    index past MAX_INDEX (which a decoder of 32-bit indexes would wrap
    into a list that is not strictly increasing)."""
    data = bytes(data)
    runs = []
    pos = 0
    end = 0  # the previous run's last index + 1 (0 before the first)
    while pos < len(data):
        gap, pos = read_varint(data, pos, name, error)
        if pos >= len(data):
            raise error(f"{name}: run {len(runs)} has a gap but no extra "
                        f"(the bytes end after {len(data)})")
        extra, pos = read_varint(data, pos, name, error)
        first = end + gap
        last = first + extra
        if last > MAX_INDEX:
            raise error(
                f"{name}: run {len(runs)} (gap {gap}, extra {extra}) reaches index {last}, "
                f"past the largest index {MAX_INDEX}: the list is not strictly increasing "
                f"in 32-bit indexes")
        runs.append((first, extra + 1))
        end = last + 1
    return runs


def decode_index_list(data, name="index list"):
    """Every index of an index list, in increasing order. Only for lists
    whose length is bounded otherwise (the decoder never expands a list
    before checking its count); see index_runs."""
    return [i for first, count in index_runs(data, name) for i in range(first, first + count)]


def orientation_bytes(count, component_bits):
    """Bytes that `count` packed orientations of `component_bits` take."""
    return (count * (2 + 3 * component_bits) + 7) // 8


def _check_bits(component_bits, error=CompactFrameError):
    if not MIN_COMPONENT_BITS <= component_bits <= MAX_COMPONENT_BITS:
        raise error(f"component_bits is {component_bits}, not within "
                    f"{MIN_COMPONENT_BITS}..{MAX_COMPONENT_BITS}")


def check_length(data, need, count, what, name, error=CompactFrameError):
    """Raises `error` naming field `name` unless `data` holds exactly `need`
    bytes, the size of `count` items described by `what`."""
    if len(data) < need:
        raise error(f"{name}: {len(data)} bytes, too short for {count} {what} ({need} bytes)")
    if len(data) > need:
        raise error(f"{name}: {len(data)} bytes, {len(data) - need} more than {count} "
                    f"{what} take ({need} bytes)")


def check_max_error_deg(value, error=CompactFrameError):
    """Raises `error` unless a frame's max_error_deg is finite and > 0."""
    if not (math.isfinite(value) and value > 0):
        raise error(f"max_error_deg is {value}, not a positive finite number of degrees")


def decode_orientations(data, count, component_bits, name="orientations",
                        error=CompactFrameError):
    """`count` smallest-three orientations from their packed bytes, each a
    unit quaternion (x, y, z, w). `data` must hold exactly
    orientation_bytes(count, component_bits) bytes; else, or for
    component_bits outside 4..16, `error` naming field `name` (the count
    is checked against the bytes before anything is decoded)."""
    _check_bits(component_bits, error)
    data = bytes(data)
    check_length(data, orientation_bytes(count, component_bits), count,
                 f"orientations of {component_bits}-bit components", name, error)
    mask = (1 << component_bits) - 1
    scale = 2.0 / mask
    out = []
    acc = 0   # bits read from data and not yet used, least significant first
    nacc = 0  # how many
    pos = 0

    def take(n):
        nonlocal acc, nacc, pos
        while nacc < n:
            acc |= data[pos] << nacc
            pos += 1
            nacc += 8
        value = acc & ((1 << n) - 1)
        acc >>= n
        nacc -= n
        return value

    for _ in range(count):
        largest = take(2)
        q = [0.0, 0.0, 0.0, 0.0]
        squares = 0.0
        for k in range(4):
            if k != largest:
                c = (take(component_bits) * scale - 1.0) * _INV_SQRT2
                q[k] = c
                squares += c * c
        q[largest] = math.sqrt(max(0.0, 1.0 - squares))
        # Only bits no encoder makes (three components whose squares sum
        # past 1) give a non-unit result; normalised, it is still a rotation.
        norm = math.sqrt(squares + q[largest] * q[largest])
        out.append((q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm))
    return out


class TableUpdate:
    """One frame's changes to a stream's index table (index -> object id),
    checked but not yet made: removed indexes (those the table knows), then
    index_entries, as CompactFrame says (a SNAPSHOT starts from an empty
    table). Both decoders build one from a frame, look its indexes up with
    id_of() while checking the rest of the frame, and only then commit(),
    so that a frame that fails changes nothing. Never copies the table."""

    def __init__(self, table, snapshot, removed_runs, index_entries,
                 error=CompactFrameError):
        self.base = {} if snapshot else table
        base = self.base
        self.gone = []  # indexes of base the frame removes, in order
        for first, n in removed_runs:
            if n <= len(base):
                self.gone.extend(i for i in range(first, first + n) if i in base)
            else:  # a long run: look the table up instead of the run
                self.gone.extend(sorted(i for i in base if first <= i < first + n))
        self.entries = {}
        for e in index_entries:
            if e.index in self.entries:
                raise error(f"index_entries: index {e.index} is given twice")
            if not e.object_id:
                raise error(f"index_entries: index {e.index} has an empty object_id")
            self.entries[e.index] = e.object_id
        self._gone = set(self.gone)

    def id_of(self, index):
        """The object id of `index` after the frame, or None."""
        object_id = self.entries.get(index)
        if object_id is None and index not in self._gone:
            object_id = self.base.get(index)
        return object_id

    def removed_ids(self):
        """The ids of the removed indexes, in index order."""
        return [self.base[i] for i in self.gone]

    def commit(self, table):
        """Makes the changes to `table` (the one given to the constructor);
        returns the table after the frame (a new dict for a SNAPSHOT)."""
        if self.base is not table:
            table = {}
        for i in self.gone:
            del table[i]
        table.update(self.entries)
        return table


class CompactDecoder:
    """One stream's COMPACT state: the index -> object id table.

    decode(frame message) returns the stream's next Frame (types.Frame),
    with objects and removed ids as a PROTO frame has them, and
    component_bits and max_error_deg (None for a frame without compact).
    PROTO frames pass through unchanged, so one decoder serves any stream;
    Subscription and SyncStream use one each, automatically.

    The table must follow every frame of the stream, in order, from its
    first (a SNAPSHOT, which replaces the table), or, for a stream resumed
    with resume_from_tick, from a copy of the previous stream's decoder as
    it was after the frame resumed from (the first frame is then a
    COALESCED frame against that table, or a SNAPSHOT). Not thread-safe.
    """

    def __init__(self):
        self._ids = {}  # index -> object id
        self.component_bits = None  # of the last COMPACT frame decoded
        self.max_error_deg = None

    @property
    def table(self):
        """A read-only view: index -> object id."""
        return MappingProxyType(self._ids)

    def copy(self):
        """A new decoder with a copy of this one's table (and precision):
        what a resumed COMPACT stream starts from (subscribe(...,
        decoder=previous.decoder) makes one), so that the two never share
        a table."""
        other = CompactDecoder()
        other._ids = dict(self._ids)
        other.component_bits = self.component_bits
        other.max_error_deg = self.max_error_deg
        return other

    def reset(self):
        """Forgets the table (a new stream that does not resume)."""
        self._ids.clear()
        self.component_bits = None
        self.max_error_deg = None

    def decode(self, frame_message):
        """A rotsync.v1.Frame message -> types.Frame; see the class."""
        return Frame.from_message(frame_message, decoder=self)

    def apply(self, frame_message):
        """Applies a Frame message that carries `compact` to the table.
        Returns (objects {id: ObjectState}, removed ids, component_bits,
        max_error_deg). Raises CompactFrameError, leaving the table as it
        was, for a malformed one."""
        if frame_message.objects or frame_message.removed_object_ids:
            raise CompactFrameError("a frame with compact must not also carry objects or "
                                    "removed_object_ids")
        c = frame_message.compact
        _check_bits(c.component_bits)
        check_max_error_deg(c.max_error_deg)
        removed_runs = index_runs(c.removed, "removed")
        changed_runs = index_runs(c.changed, "changed")
        # The count of `changed` is checked against the bytes of orientations
        # (decode_orientations does so first) before the list is expanded.
        count = sum(n for _, n in changed_runs)
        orientations = decode_orientations(c.orientations, count, c.component_bits)

        # Everything is checked before the table changes (so a frame that
        # fails leaves it as it was), without copying it.
        update = TableUpdate(self._ids, frame_message.kind == _SNAPSHOT, removed_runs,
                             c.index_entries)
        objects = {}
        k = 0
        for first, n in changed_runs:
            for i in range(first, first + n):
                object_id = update.id_of(i)
                if object_id is None:
                    raise CompactFrameError(f"changed: index {i} has no index table entry")
                if object_id in objects:
                    raise CompactFrameError(f"changed: object {object_id!r} (index {i}) is "
                                            f"listed under two indexes")
                objects[object_id] = ObjectState(orientations[k])
                k += 1
        removed = update.removed_ids()
        self._ids = update.commit(self._ids)
        self.component_bits = c.component_bits
        self.max_error_deg = c.max_error_deg
        return objects, removed, c.component_bits, c.max_error_deg
