"""Arrays <-> ROS messages: road profiles as PointCloud2 chunks, their road/info, pitch angles.

Road profile wire format (topic ``road/profile``, ``sensor_msgs/PointCloud2``)
------------------------------------------------------------------------------
- fields ``x`` (chainage, m), ``y`` (lateral position of the track, m), ``z`` (elevation, m), all
  ``FLOAT64``, count 1, offsets 0, 8, 16; ``point_step`` 24, little-endian, ``height`` 1,
  ``width`` = points in this message, ``row_step`` = 24 ``width``, ``is_dense`` true;
- rows sorted by strictly increasing x;
- a road with more points than ``max_points_per_msg`` goes as consecutive chunks (each a valid
  cloud on its own, together covering the road in x order) that share ONE ``header.stamp``; a
  new stamp means a new road (publishers make them increase; subscribers do not rely on it).
  ``header.frame_id`` is the road frame, nothing else.

How a subscriber knows a road is complete: a companion ``diagnostic_msgs/DiagnosticStatus`` on
``road/info`` (same QoS: reliable, transient_local) is published after the chunks of each road,
with key/values ``stamp`` (``sec.nanosec`` of the chunks' header.stamp), ``frame_id``, ``chunks``
(count), ``points`` (total), ``x_first``/``x_last`` (m), plus descriptive keys (type, rms, IRI)
and a one-line ``message``.  Chunk order is recovered from x, so neither delivery order nor the
arrival order of info and chunks matters.  :class:`RoadAssembler` implements this: feed it both
topics, it returns each road once all chunks of its announced stamp are in.  This keeps the
cloud a plain XYZ cloud (no extra per-point field, no metadata in frame_id or row_step) that any
PointCloud2 tool can show.

No sensor_msgs_py on PyPI: encoding and decoding are numpy structured dtypes over the byte buffer.
Decoding validates everything and raises ValueError with a reason (subscribers log and ignore).

Angles: the vehicle core's theta lifts the FRONT (paper convention); REP 103 pitch about +y with x
forward lifts the front for NEGATIVE angles, so ROS pitch = -theta (:func:`ros_pitch_from_theta`,
:func:`quaternion_from_theta`).  This is the only place that conversion happens.
"""

from __future__ import annotations

import collections
import itertools
import math
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion
from sensor_msgs.msg import PointCloud2, PointField

__all__ = [
    'PROFILE_FIELDS', 'POINT_STEP', 'DEFAULT_MAX_POINTS_PER_MSG',
    'profile_to_pointcloud2', 'pointcloud2_to_arrays', 'profile_to_pointcloud',
    'pointcloud_to_arrays', 'road_info_msg', 'parse_road_info', 'RoadInfo', 'AssembledRoad',
    'RoadAssembler', 'stamp_to_msg', 'stamp_to_ns', 'ros_pitch_from_theta',
    'theta_from_ros_pitch', 'quaternion_from_theta',
]

#: Field names of a road profile cloud: chainage x (m), lateral y (m), elevation z (m).
PROFILE_FIELDS = ('x', 'y', 'z')
#: Bytes per profile point (3 x FLOAT64).
POINT_STEP = 24
#: Default points per PointCloud2 message (480 kB): big roads are sent as several chunks.
DEFAULT_MAX_POINTS_PER_MSG = 20000

# PointField datatype -> (numpy kind, size in bytes).
_DATATYPES = {
    PointField.INT8: ('i1', 1), PointField.UINT8: ('u1', 1),
    PointField.INT16: ('i2', 2), PointField.UINT16: ('u2', 2),
    PointField.INT32: ('i4', 4), PointField.UINT32: ('u4', 4),
    PointField.FLOAT32: ('f4', 4), PointField.FLOAT64: ('f8', 8),
}
_DATATYPE_NAMES = {PointField.INT8: 'INT8', PointField.UINT8: 'UINT8', PointField.INT16: 'INT16',
                   PointField.UINT16: 'UINT16', PointField.INT32: 'INT32',
                   PointField.UINT32: 'UINT32', PointField.FLOAT32: 'FLOAT32',
                   PointField.FLOAT64: 'FLOAT64'}
_UNITS = {'x': 'chainage, m', 'y': 'lateral, m', 'z': 'elevation, m'}


# --------------------------------------------------------------------------------------------------
# stamps
# --------------------------------------------------------------------------------------------------


def stamp_to_msg(stamp) -> Time:
    """Return ``stamp`` as ``builtin_interfaces/Time``.

    :param stamp: a ``builtin_interfaces/Time``, an ``rclpy.time.Time`` or integer nanoseconds
    """
    if isinstance(stamp, Time):
        return Time(sec=stamp.sec, nanosec=stamp.nanosec)
    if hasattr(stamp, 'to_msg'):
        return stamp.to_msg()
    if isinstance(stamp, (int, np.integer)) and not isinstance(stamp, bool) and stamp >= 0:
        sec, nsec = divmod(int(stamp), 1_000_000_000)
        return Time(sec=sec, nanosec=nsec)
    raise ValueError(f'stamp must be a builtin_interfaces/Time, rclpy Time or ns >= 0, got '
                     f'{stamp!r}')


def stamp_to_ns(stamp) -> int:
    """Return a ``builtin_interfaces/Time`` (or anything :func:`stamp_to_msg` takes) in ns."""
    t = stamp_to_msg(stamp)
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def _stamp_text(stamp: Time) -> str:
    return f'{int(stamp.sec)}.{int(stamp.nanosec):09d}'


# --------------------------------------------------------------------------------------------------
# PointCloud2 encode / decode
# --------------------------------------------------------------------------------------------------


def _profile_fields() -> list:
    return [PointField(name=n, offset=8 * i, datatype=PointField.FLOAT64, count=1)
            for i, n in enumerate(PROFILE_FIELDS)]


def profile_to_pointcloud2(x, y, z, frame_id: str, stamp,
                           max_points_per_msg: int = DEFAULT_MAX_POINTS_PER_MSG) -> list:
    """Encode a road profile as one or more ``PointCloud2`` chunks sharing one header.stamp.

    :param x: chainage, m (1-D); rows are sorted by x (stable) if not already
    :param y: lateral position, m: an array like x or a scalar (one track)
    :param z: elevation, m, like x
    :param frame_id: header.frame_id (the road frame)
    :param stamp: header.stamp (see :func:`stamp_to_msg`)
    :param max_points_per_msg: points per message (>= 1); more points go as consecutive chunks
    :return: list of PointCloud2, in x order
    :raises ValueError: shapes differ, fewer than 1 point, non-finite values or duplicate x
    """
    xa = np.asarray(x, dtype=np.float64)
    if xa.ndim != 1 or xa.size < 1:
        raise ValueError(f'x (chainage, m) must be 1-D with at least one point, got shape '
                         f'{xa.shape}')
    try:
        ya = np.broadcast_to(np.asarray(y, dtype=np.float64), xa.shape)
        za = np.broadcast_to(np.asarray(z, dtype=np.float64), xa.shape)
    except ValueError:
        raise ValueError(f'y (m) and z (m) must be scalars or have the shape of x {xa.shape}, '
                         f'got {np.shape(y)} and {np.shape(z)}') from None
    if np.ndim(z) != 1:
        raise ValueError(f'z (elevation, m) must be 1-D like x, got shape {np.shape(z)}')
    for name, a in zip(PROFILE_FIELDS, (xa, ya, za)):
        if not np.all(np.isfinite(a)):
            k = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f'{name} ({_UNITS[name]}) must be finite: point {k} is {a[k]}')
    if isinstance(max_points_per_msg, bool) or int(max_points_per_msg) != max_points_per_msg \
            or max_points_per_msg < 1:
        raise ValueError(f'max_points_per_msg must be an integer >= 1, got {max_points_per_msg!r}')
    max_points_per_msg = int(max_points_per_msg)
    pts = np.empty((xa.size, 3), dtype='<f8')
    pts[:, 0] = xa
    pts[:, 1] = ya
    pts[:, 2] = za
    if xa.size > 1 and not np.all(np.diff(xa) > 0.0):
        pts = pts[np.argsort(xa, kind='stable')]
        if not np.all(np.diff(pts[:, 0]) > 0.0):
            raise ValueError('x (chainage, m) has duplicate values: a profile needs distinct x')
    header_stamp = stamp_to_msg(stamp)
    fields = _profile_fields()
    chunks = []
    for start in range(0, xa.size, max_points_per_msg):
        part = pts[start:start + max_points_per_msg]
        msg = PointCloud2()
        msg.header.stamp = header_stamp
        msg.header.frame_id = str(frame_id)
        msg.height = 1
        msg.width = part.shape[0]
        msg.fields = fields
        msg.is_bigendian = False
        msg.point_step = POINT_STEP
        msg.row_step = POINT_STEP * part.shape[0]
        msg.data = part.tobytes()
        msg.is_dense = True
        chunks.append(msg)
    return chunks


def pointcloud2_to_arrays(msg: PointCloud2, required: Sequence[str] = PROFILE_FIELDS,
                          sorted_by: Optional[str] = 'x') -> dict:
    """Decode the FLOAT64 fields ``required`` of ``msg`` into float64 numpy arrays.

    Validates: layout (height/width/point_step/row_step/data length, no row padding), field
    table (unique names, known datatypes, every field inside point_step), each required field
    present as FLOAT64 with count 1 and not overlapping another required field, finite values,
    and strictly increasing ``sorted_by`` (None: no order check).  Other fields are ignored.

    :return: ``{name: np.ndarray float64 (width * height,)}`` (copies, native byte order)
    :raises ValueError: with the reason; the message is unusable
    """
    height, width, step = int(msg.height), int(msg.width), int(msg.point_step)
    n = height * width
    if n < 1:
        raise ValueError(f'empty cloud (height {height}, width {width})')
    if step < 1:
        raise ValueError(f'point_step must be > 0, got {step}')
    if int(msg.row_step) != width * step:
        raise ValueError(f'row_step {msg.row_step} != width {width} * point_step {step} (row '
                         f'padding is not supported)')
    nbytes = len(msg.data)
    if nbytes != n * step:
        raise ValueError(f'data has {nbytes} bytes, expected height {height} * width {width} * '
                         f'point_step {step} = {n * step}')
    order = '>' if msg.is_bigendian else '<'
    by_name = {}
    for f in msg.fields:
        if f.name in by_name:
            raise ValueError(f'duplicate field {f.name!r}')
        if f.datatype not in _DATATYPES:
            raise ValueError(f'field {f.name!r} has unknown datatype {f.datatype}')
        size = _DATATYPES[f.datatype][1] * max(int(f.count), 1)
        if f.offset < 0 or f.offset + size > step:
            raise ValueError(f'field {f.name!r} (offset {f.offset}, {size} bytes) does not fit in '
                             f'point_step {step}')
        by_name[f.name] = f
    spans = []
    for name in required:
        f = by_name.get(name)
        if f is None:
            raise ValueError(f'missing field {name!r} (have {", ".join(by_name) or "none"})')
        if f.datatype != PointField.FLOAT64:
            raise ValueError(f'field {name!r} must be FLOAT64, got '
                             f'{_DATATYPE_NAMES.get(f.datatype, f.datatype)}')
        if f.count != 1:
            raise ValueError(f'field {name!r} must have count 1, got {f.count}')
        spans.append((int(f.offset), name))
    spans.sort()
    for (o1, n1), (o2, n2) in zip(spans, spans[1:]):
        if o2 < o1 + 8:
            raise ValueError(f'fields {n1!r} (offset {o1}) and {n2!r} (offset {o2}) overlap')
    dtype = np.dtype({'names': [name for _, name in spans],
                      'formats': [order + 'f8'] * len(spans),
                      'offsets': [o for o, _ in spans], 'itemsize': step})
    records = np.frombuffer(msg.data, dtype=dtype, count=n)
    out = {}
    for name in required:
        a = records[name].astype(np.float64)  # copy to native order, contiguous
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(f'field {name!r} ({_UNITS.get(name, "-")}) is not finite at point '
                             f'{k}: {a[k]}')
        out[name] = a
    if sorted_by is not None:
        if sorted_by not in out:
            raise ValueError(f'sort field {sorted_by!r} is not among the required fields')
        s = out[sorted_by]
        d = np.diff(s)
        if d.size and not np.all(d > 0.0):
            k = int(np.flatnonzero(~(d > 0.0))[0])
            raise ValueError(f'field {sorted_by!r} must be strictly increasing: point {k + 1} '
                             f'({float(s[k + 1])!r}) after point {k} ({float(s[k])!r})')
    return out


#: Names used by docs/ARCHITECTURE.md.
profile_to_pointcloud = profile_to_pointcloud2
pointcloud_to_arrays = pointcloud2_to_arrays


# --------------------------------------------------------------------------------------------------
# road/info and reassembly
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RoadInfo:
    """Decoded ``road/info``: what makes up the road published with ``stamp``."""

    stamp: Time
    frame_id: str
    chunks: int
    points: int
    x_first: float  # m
    x_last: float  # m
    message: str = ''
    extra: Mapping[str, str] = field(default_factory=dict)

    @property
    def stamp_ns(self) -> int:
        """Header stamp of the road's chunks, ns."""
        return stamp_to_ns(self.stamp)


def road_info_msg(stamp, frame_id: str, chunks: int, points: int, x_first: float,
                  x_last: float, name: str = 'road', message: str = '',
                  extra: Optional[Mapping[str, object]] = None) -> DiagnosticStatus:
    """Return the ``road/info`` DiagnosticStatus announcing a road (see the module docstring).

    :param stamp: header.stamp shared by the road's chunks
    :param frame_id: their header.frame_id
    :param chunks: number of PointCloud2 chunks
    :param points: total points
    :param x_first: first chainage, m
    :param x_last: last chainage, m
    :param name: DiagnosticStatus.name (e.g. the publishing node)
    :param message: one-line human summary
    :param extra: descriptive keys (type, rms, ...), values stringified
    """
    values = {'stamp': _stamp_text(stamp_to_msg(stamp)), 'frame_id': str(frame_id),
              'chunks': str(int(chunks)), 'points': str(int(points)),
              'x_first': repr(float(x_first)), 'x_last': repr(float(x_last))}
    for k, v in (extra or {}).items():
        if k in values:
            raise ValueError(f'road info key {k!r} is reserved')
        values[str(k)] = repr(v) if isinstance(v, float) else str(v)
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=name, message=message,
                            hardware_id='',
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def parse_road_info(msg: DiagnosticStatus) -> RoadInfo:
    """Decode a ``road/info`` message; ValueError with the reason if malformed."""
    kv = {v.key: v.value for v in msg.values}
    try:
        sec_text, _, nsec_text = kv['stamp'].partition('.')
        sec, nsec = int(sec_text), int(nsec_text or 0)
        # Time() does not check its ranges: '5.-3' would be a stamp 3 ns before 5 s.
        if not (-2 ** 31 <= sec < 2 ** 31 and 0 <= nsec < 1_000_000_000):
            raise ValueError(f'stamp {kv["stamp"]!r} is not sec.nanosec (int32, 0..999999999)')
        stamp = Time(sec=sec, nanosec=nsec)
        info = RoadInfo(stamp=stamp, frame_id=kv['frame_id'], chunks=int(kv['chunks']),
                        points=int(kv['points']), x_first=float(kv['x_first']),
                        x_last=float(kv['x_last']), message=msg.message,
                        extra={k: v for k, v in kv.items()
                               if k not in ('stamp', 'frame_id', 'chunks', 'points', 'x_first',
                                            'x_last')})
    except KeyError as exc:
        raise ValueError(f'road info lacks key {exc.args[0]!r}') from None
    except (ValueError, AssertionError) as exc:
        raise ValueError(f'road info has a malformed value: {exc}') from None
    if info.chunks < 1 or info.points < info.chunks:
        raise ValueError(f'road info: chunks ({info.chunks}) must be >= 1 and <= points '
                         f'({info.points})')
    if not (math.isfinite(info.x_first) and math.isfinite(info.x_last)
            and info.x_first <= info.x_last):
        raise ValueError(f'road info: x_first ({info.x_first!r} m) and x_last ({info.x_last!r} m) '
                         'must be finite with x_first <= x_last')
    return info


@dataclass(frozen=True)
class AssembledRoad:
    """A complete road: all chunks of one stamp, concatenated in x order."""

    info: RoadInfo
    x: np.ndarray  # chainage, m
    y: np.ndarray  # lateral, m
    z: np.ndarray  # elevation, m

    @property
    def stamp_ns(self) -> int:
        """Header stamp of the road, ns."""
        return self.info.stamp_ns


class RoadAssembler:
    """Collect ``road/profile`` chunks and ``road/info`` into complete roads.

    ``add_cloud(msg)`` and ``add_info(msg)`` return the :class:`AssembledRoad` when that message
    completes a road, else None; malformed messages raise ValueError (log and ignore; the
    assembler stays usable, a corrected resend of the same stamp still completes).  The road
    completed last is the road in use (``latest``): data with its stamp is ignored (a re-sent
    road), and a road of any other stamp, older or newer, replaces it once complete.  Stamps only
    group chunks; their order does not matter, so a publisher whose clock went back (a simulation
    restarted with it, a road stamped in the future by mistake) is still followed.  With one
    publisher, roads complete in publication order (each topic keeps it), so a late joiner that
    gets old history first still ends with the newest road.  At most ``max_pending`` incomplete
    roads are kept (the one seen first is dropped first).

    A road announced by its info whose chunks never all come raises nothing when its messages
    arrive: it is given up later, when a road seen after it completes or too many are pending, and
    :meth:`pop_abandoned` returns why, for the caller to log.

    :param max_pending: incomplete roads kept at once
    :param max_pending_points: points of incomplete roads kept at once; a chunk beyond it is
        refused (ValueError), so a flood of chunks that never complete cannot exhaust memory
    """

    def __init__(self, max_pending: int = 4, max_pending_points: int = 20_000_000):
        """Start empty."""
        self.max_pending = int(max_pending)
        self.max_pending_points = int(max_pending_points)
        self.latest: Optional[AssembledRoad] = None
        self._chunks = {}  # stamp_ns -> {x_first: (frame_id, arrays)}
        self._infos = {}  # stamp_ns -> RoadInfo
        # stamp_ns -> arrival rank of its first message: "older" means "seen earlier" here, since
        # stamps need not increase (a restarted simulation clock).
        self._seen = {}
        self._arrivals = itertools.count()
        self._abandoned = []  # reasons incomplete roads were given up, until pop_abandoned()
        # Stamps of roads already reported (a bad chunk, an inconsistent road): not reported a
        # second time when what is left of them is given up incomplete.
        self._failed = collections.deque(maxlen=64)

    def pop_abandoned(self) -> list:
        """Return (and forget) why incomplete roads were given up since the last call."""
        out, self._abandoned = self._abandoned, []
        return out

    def _stale(self, key: int) -> bool:
        # Only the road in use: its chunks or info again (a re-sent road) change nothing.
        return self.latest is not None and key == self.latest.stamp_ns

    def _arrived(self, key: int) -> None:
        if key not in self._seen:
            self._seen[key] = next(self._arrivals)

    def _pending_by_arrival(self) -> list:
        return sorted(set(self._chunks) | set(self._infos), key=self._seen.__getitem__)

    def _fail(self, key: int) -> None:
        self._drop(key)
        if key not in self._failed:
            self._failed.append(key)

    def add_cloud(self, msg: PointCloud2) -> Optional[AssembledRoad]:
        """Add one chunk; return the road if it is now complete."""
        key = stamp_to_ns(msg.header.stamp)
        if self._stale(key):
            return None
        try:
            arrays = pointcloud2_to_arrays(msg)
        except ValueError:
            self._fail(key)
            raise
        self._arrived(key)
        pending = sum(a['x'].size for parts in self._chunks.values() for _, a in parts.values())
        if pending + arrays['x'].size > self.max_pending_points:
            # Make room by dropping incomplete roads seen earlier; refuse the chunk if that is
            # not enough (its own road is already too big).
            for k in self._pending_by_arrival():
                if (self._seen[k] >= self._seen[key]
                        or pending + arrays['x'].size <= self.max_pending_points):
                    break
                pending -= sum(a['x'].size for _, a in self._chunks.get(k, {}).values())
                self._drop(k, 'too many points of incomplete roads')
            if pending + arrays['x'].size > self.max_pending_points:
                self._fail(key)
                raise ValueError(f'chunk of {arrays["x"].size} points with stamp '
                                 f'{_stamp_text(msg.header.stamp)} would exceed '
                                 f'{self.max_pending_points} points of incomplete roads')
        self._chunks.setdefault(key, {})[float(arrays['x'][0])] = (msg.header.frame_id, arrays)
        return self._complete(key)

    def add_info(self, msg: DiagnosticStatus) -> Optional[AssembledRoad]:
        """Add the info of a road; return the road if it is now complete."""
        info = parse_road_info(msg)
        key = info.stamp_ns
        if self._stale(key):
            return None
        self._arrived(key)
        self._infos[key] = info
        return self._complete(key)

    def _drop(self, key: int, why: Optional[str] = None) -> None:
        # Only announced roads (their road/info came) are reported: chunks without an info are
        # normal for a late joiner, whose transient_local history holds older roads' chunks
        # but only the newest info.
        info = self._infos.get(key)
        if why is not None and info is not None and key not in self._failed:
            self._abandoned.append(
                f'road with stamp {_stamp_text(info.stamp)} given up incomplete '
                f'({len(self._chunks.get(key, {}))} of {info.chunks} chunk(s) came): {why}')
        self._chunks.pop(key, None)
        self._infos.pop(key, None)
        self._seen.pop(key, None)

    def _complete(self, key: int) -> Optional[AssembledRoad]:
        info = self._infos.get(key)
        parts = self._chunks.get(key, {})
        if info is None or len(parts) < info.chunks:
            self._prune()
            return None
        ordered = [parts[k] for k in sorted(parts)]
        points = sum(a['x'].size for _, a in ordered)
        reason = None
        if len(ordered) != info.chunks or points != info.points:
            reason = (f'{len(ordered)} chunks / {points} points, info announced {info.chunks} / '
                      f'{info.points}')
        elif any(fid != info.frame_id for fid, _ in ordered):
            reason = f'chunk frame_id differs from the info frame_id {info.frame_id!r}'
        if reason is None:
            x = np.concatenate([a['x'] for _, a in ordered])
            if not np.all(np.diff(x) > 0.0):
                reason = 'chunks overlap in x (chainage must be strictly increasing)'
            else:
                # The announced extent must be the chunks' one: a road that lost its first or
                # last chunk while the counts still match (a lying or buggy publisher) is caught
                # here.  Other publishers may print fewer digits than repr: allow a millionth of
                # a sample spacing, or 1e-9 relative.
                spacing = (x[-1] - x[0]) / max(x.size - 1, 1)
                tol = max(1e-6 * spacing, 1e-9 * max(1.0, abs(x[0]), abs(x[-1])))
                if abs(x[0] - info.x_first) > tol or abs(x[-1] - info.x_last) > tol:
                    reason = (f'chunks span {float(x[0])!r} .. {float(x[-1])!r} m, info '
                              f'announced x_first {info.x_first!r} .. x_last {info.x_last!r} m')
        if reason is not None:
            self._fail(key)
            raise ValueError(f'road with stamp {_stamp_text(info.stamp)} is inconsistent: '
                             f'{reason}')
        road = AssembledRoad(info=info, x=x,
                             y=np.concatenate([a['y'] for _, a in ordered]),
                             z=np.concatenate([a['z'] for _, a in ordered]))
        self.latest = road
        rank = self._seen[key]
        for k in [k for k in self._pending_by_arrival() if self._seen[k] <= rank]:
            self._drop(k, None if k == key else 'a road seen after it is complete')
        return road

    def _prune(self) -> None:
        keys = self._pending_by_arrival()
        for k in keys[:max(0, len(keys) - self.max_pending)]:
            self._drop(k, f'more than {self.max_pending} incomplete roads')


# --------------------------------------------------------------------------------------------------
# pitch
# --------------------------------------------------------------------------------------------------


def ros_pitch_from_theta(theta: float) -> float:
    """Return the REP 103 pitch (rad) of a body with paper angle theta (rad, > 0 lifts front)."""
    return -theta


def theta_from_ros_pitch(pitch: float) -> float:
    """Return the paper angle theta (rad) of a REP 103 pitch (rad)."""
    return -pitch


def quaternion_from_theta(theta: float) -> Quaternion:
    """Return the orientation quaternion of a body pitched by paper angle theta (rad)."""
    half = 0.5 * ros_pitch_from_theta(theta)
    return Quaternion(x=0.0, y=math.sin(half), z=0.0, w=math.cos(half))
