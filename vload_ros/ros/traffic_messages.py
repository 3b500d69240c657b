"""
traffic_node's messages: every tyre load of a step in one PointCloud2, and the vehicle list.

``contact/loads`` (sensor_msgs/PointCloud2, frame ``road``, height 1, one point per tyre of
every vehicle on the road, ordered by vehicle id, then wheel index; little endian, dense):

=========  ========  ======  ====================================================
field      type      offset  meaning
=========  ========  ======  ====================================================
x          FLOAT64   0       contact centre: road chainage, m
y          FLOAT64   8       contact centre: lateral position, m (REP 103, + left)
z          FLOAT64   16      contact centre: road elevation, m
force      FLOAT64   24      contact force, N, compression positive (0 in the air)
vehicle    UINT32    32      vehicle id (``traffic/vehicles``)
wheel      UINT16    36      wheel index of the vehicle, front first
=========  ========  ======  ====================================================

``point_step`` is 40 (2 bytes of padding). A step with no vehicle on the road is a cloud of
width 0: still a stamp, so a lost message stays visible on the dt grid.

:class:`LoadCloud` builds the point bytes with numpy (a structured array, :class:`PointBuffer`,
whose ids, wheels and y are rewritten only when vehicles enter or leave) and, with
``fast``, the whole CDR message: the template message is serialized by rclpy once with
sentinels in the stamp, ``width`` and ``row_step``, and the bytes around them are reused; the
point data and its length go in between. The start-up self-check (:func:`cloud_cases`,
``fast_publish.decode_mismatches``) compares them with rclpy's own serialization.
"""
from __future__ import annotations

import json
import struct

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

#: (name, PointField datatype, offset, numpy type) of the points.
POINT_FIELDS = (('x', PointField.FLOAT64, 0, '<f8'), ('y', PointField.FLOAT64, 8, '<f8'),
                ('z', PointField.FLOAT64, 16, '<f8'), ('force', PointField.FLOAT64, 24, '<f8'),
                ('vehicle', PointField.UINT32, 32, '<u4'),
                ('wheel', PointField.UINT16, 36, '<u2'))
POINT_STEP = 40
POINT_DTYPE = np.dtype({'names': [f[0] for f in POINT_FIELDS],
                        'formats': [f[3] for f in POINT_FIELDS],
                        'offsets': [f[2] for f in POINT_FIELDS], 'itemsize': POINT_STEP})
# Sentinels of the template: stamp, width, row_step.
_SEC, _NSEC, _WIDTH, _ROW_STEP = 0x5A3C_1E0F, 0x1B2D_3F41, 0x5B2E_7C13, 0x3D1A_6F27
_TEMPLATE_POINTS = 3


def cloud_message(frame_id: str) -> PointCloud2:
    """Return an empty ``contact/loads`` cloud (fields, steps, frame) to fill."""
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.fields = [PointField(name=name, offset=offset, datatype=kind, count=1)
                  for name, kind, offset, _ in POINT_FIELDS]
    msg.is_bigendian = False
    msg.point_step = POINT_STEP
    msg.is_dense = True
    return msg


class PointBuffer:
    """
    The structured points (``POINT_DTYPE``) of a ``StepLoads``, refilled step by step.

    ``vehicle``, ``wheel`` and ``y`` change only when a vehicle enters or leaves, and then
    ``TrafficSim.loads`` hands out new arrays: they are copied only then.
    """

    def __init__(self) -> None:
        self._points = np.zeros(0, dtype=POINT_DTYPE)
        self._layout: tuple = (None, None, None)

    def fill(self, loads) -> np.ndarray:
        """Return the points of ``loads`` (the buffer itself: valid until the next fill)."""
        layout = (loads.vehicle, loads.wheel, loads.y)
        out = self._points
        # The buffer holds the last layout's arrays, so their ids cannot be reused meanwhile.
        if any(a is not b for a, b in zip(layout, self._layout)):
            out = self._points = np.zeros(loads.force.size, dtype=POINT_DTYPE)
            for name, values in zip(('vehicle', 'wheel', 'y'), layout):
                out[name] = values
            self._layout = layout
        for name in ('x', 'z', 'force'):
            out[name] = getattr(loads, name)
        return out


def _find(buffer: bytes, pattern: bytes, what: str) -> int:
    first = buffer.find(pattern)
    if first < 0 or buffer.find(pattern, first + 1) >= 0:
        raise ValueError(f'cannot locate the {what} in the serialized cloud template')
    return first


class LoadCloud:
    """
    ``pack(sec, nanosec, data)``: the ``contact/loads`` message of one step's points.

    CDR bytes with ``fast``, else the plain PointCloud2 (filled in place: publish it before the
    next pack).
    """

    def __init__(self, frame_id: str, fast: bool = True) -> None:
        self.fast = fast
        self._msg = cloud_message(frame_id)
        if fast:
            self._init_fast()

    def _init_fast(self) -> None:
        from rclpy.serialization import serialize_message

        msg = cloud_message(self._msg.header.frame_id)
        msg.header.stamp.sec, msg.header.stamp.nanosec = _SEC, _NSEC
        msg.width, msg.row_step = _WIDTH, _ROW_STEP
        pattern = bytes((i * 7 + 3) % 251 for i in range(_TEMPLATE_POINTS * POINT_STEP))
        msg.data = pattern
        buf = serialize_message(msg)
        stamp = _find(buf, struct.pack('<iI', _SEC, _NSEC), 'stamp')
        width = _find(buf, struct.pack('<I', _WIDTH), 'width')
        row = _find(buf, struct.pack('<I', _ROW_STEP), 'row_step')
        data = _find(buf, pattern, 'data')
        if not stamp < width < row < data - 4 or struct.unpack_from('<I', buf, data - 4) != (
                len(pattern),):
            raise ValueError('unexpected layout of the serialized cloud template')
        # [head][stamp][..][width][..][row_step][..][data length] data [tail]
        self._head = struct.Struct(f'<{stamp}siI{width - stamp - 8}sI{row - width - 4}sI'
                                   f'{data - 4 - row - 4}sI')
        self._consts = (buf[:stamp], buf[stamp + 8:width], buf[width + 4:row],
                        buf[row + 4:data - 4])
        self._tail = buf[data + len(pattern):]

    def pack(self, sec: int, nanosec: int, data: bytes):
        """Return the cloud of the points ``data`` (``POINT_DTYPE`` bytes) stamped sec.nanosec."""
        n = len(data) // POINT_STEP
        if self.fast:
            c = self._consts
            head = self._head.pack(c[0], sec, nanosec, c[1], n, c[2], n * POINT_STEP, c[3],
                                   len(data))
            return b''.join((head, data, self._tail))
        msg = self._msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.width, msg.row_step = n, n * POINT_STEP
        msg.data = data
        return msg


def cloud_arrays(msg_or_data, point_step: int = POINT_STEP) -> np.ndarray:
    """Return the points of a ``contact/loads`` cloud's data bytes as a ``POINT_DTYPE`` array."""
    data = msg_or_data.data if hasattr(msg_or_data, 'data') else msg_or_data
    raw = np.frombuffer(bytes(data), dtype=np.uint8)
    if point_step != POINT_STEP or raw.size % POINT_STEP:
        raise ValueError(f'contact/loads: {raw.size} data bytes are not points of '
                         f'{POINT_STEP} bytes (point_step {point_step})')
    return raw.view(POINT_DTYPE)


def vehicles_text(t_ns: int, origin_ns: int, dt_s: float, records: dict, entered,
                  left) -> str:
    """
    Return the ``traffic/vehicles`` JSON: the vehicles on the road at stamp ``t_ns``.

    ``origin_ns``: the stamp of the traffic's step 0 (a vehicle's ``entry_step`` counts from
    it), ``dt_s`` the step. ``records`` maps id -> the vehicle's JSON text
    (``core.traffic.vehicle_record``), in id order; ``entered`` / ``left`` the ids that entered
    at this step and those whose last sample was the step before.
    """
    head = json.dumps({'stamp_ns': int(t_ns), 'origin_ns': int(origin_ns), 'dt_s': dt_s,
                       'list': 'on_road', 'entered': [int(i) for i in entered],
                       'left': [int(i) for i in left]})
    return f'{head[:-1]}, "vehicles": [{", ".join(records.values())}]}}'


def cloud_cases(frame_id: str) -> list:
    """Self-check cases (label, type, CDR bytes, plain message) of clouds of 0, 1 and 5 points."""
    from ..core.traffic import StepLoads

    fast = LoadCloud(frame_id, True)
    cases = []
    for n in (0, 1, 5):
        k = np.arange(n)
        loads = StepLoads(0.5, k // 2 + 7, k % 2, 12.5 - 1.25 * k, 1.75 - 0.5 * k,
                          1e-3 * (k + 1), 1000.0 + 17.25 * k, np.ones(n, bool))
        data = PointBuffer().fill(loads).tobytes()
        # A plain LoadCloud per case: its message is filled in place.
        cases.append((f'contact/loads ({n} points)', PointCloud2,
                      fast.pack(1_700_000_123, 987_654_321, data),
                      LoadCloud(frame_id, False).pack(1_700_000_123, 987_654_321, data)))
    return cases
