"""rosbag2 recording and export of contact loads with the pure-Python ``rosbags`` library.

Recording takes serialized (CDR) messages straight from rclpy subscriptions (``raw=True``), so the
bag holds exactly the bytes that were published; it is a standard rosbag2 directory (sqlite3 or
MCAP storage) that ``ros2 bag info/play`` reads. Export reads ``contact/<wheel>/wrench`` and
``contact/<wheel>/point`` and writes one CSV row per stamp: ``t`` (s, header stamp), then per
wheel ``x_<wheel>`` (chainage, m) and ``F_<wheel>`` (contact force, N, compression positive).
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Iterable

import numpy as np

STORAGES = ('sqlite3', 'mcap')
_LOAD_TOPIC = re.compile(r'^(?P<ns>.*)/contact/(?P<wheel>[^/]+)/(?P<kind>wrench|point)$')


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def recording_qos(node, topic: str, depth: int = 1000):
    """The QoS to record ``topic`` with: what its publishers offer, as ``ros2 bag record`` does.

    Reliable if every publisher of ``topic`` seen by ``node`` offers reliable (or none is seen
    yet), else best effort: a reliable reader would not match a best-effort publisher (e.g. a
    vehicle_node with ``qos_reliability:=best_effort``), a best-effort reader matches both.
    Keep last ``depth``.
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    offered = [i.qos_profile.reliability for i in node.get_publishers_info_by_topic(topic)]
    reliable = all(r == ReliabilityPolicy.RELIABLE for r in offered)
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT)


class BagRecorder:
    """Record topics of ``node`` into a new rosbag2 at ``path`` (must not exist).

    ``topics`` maps topic names to message classes (e.g. ``WrenchStamped``); ``qos`` is one
    QoSProfile for all, or a mapping topic -> QoSProfile (see :func:`recording_qos`). Call
    ``close()`` to finish the bag (also on failure: the bag then holds what was received).
    """

    def __init__(self, node, path: str | os.PathLike, topics: dict, qos,
                 storage: str = 'sqlite3') -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        if storage not in STORAGES:
            raise ValueError(f'storage must be one of {", ".join(STORAGES)}, got {storage!r}')
        plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
        self._writer = Writer(Path(path), version=9, storage_plugin=plugin)
        self._writer.open()
        store = _typestore()
        self.counts: dict[str, int] = {}
        self._subs = []
        for topic, msg_class in topics.items():
            name = f'{msg_class.__module__.split(".")[0]}/msg/{msg_class.__name__}'
            holder = {}
            sub = node.create_subscription(msg_class, topic, self._callback(holder, topic, node),
                                           qos[topic] if isinstance(qos, dict) else qos, raw=True)
            # The bag stores the fully resolved name (namespace and remapping applied).
            holder['conn'] = self._writer.add_connection(sub.topic_name, name, typestore=store)
            self.counts[topic] = 0
            self._subs.append(sub)

    def _callback(self, holder, topic, node):
        clock = node.get_clock()

        def write(data: bytes) -> None:
            self._writer.write(holder['conn'], clock.now().nanoseconds, data)
            self.counts[topic] += 1
        return write

    def close(self) -> None:
        """Finish the bag (writes its metadata)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def read_contact_loads(bag: str | os.PathLike, namespace: str | None = None):
    """Return ``(wheels, table)``: wheel names and ``{stamp_ns: {column: value}}`` of a bag.

    ``namespace`` selects one vehicle when the bag holds several (e.g. ``/car``); by default the
    bag must hold exactly one.
    """
    from rosbags.rosbag2 import Reader

    store = _typestore()
    rows: dict[int, dict[str, float]] = {}
    try:
        reader = Reader(Path(bag))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for unreadable bags
        raise ValueError(f'{bag}: not a readable rosbag2 ({exc})') from None
    try:
        chosen = [c for c in reader.connections if _LOAD_TOPIC.match(c.topic)]
        spaces = sorted({_LOAD_TOPIC.match(c.topic)['ns'] for c in chosen})
        if namespace is not None:
            want = '/' + namespace.strip('/') if namespace.strip('/') else ''
            chosen = [c for c in chosen if _LOAD_TOPIC.match(c.topic)['ns'] == want]
        elif len(spaces) > 1:
            raise ValueError(f'{bag}: loads of several vehicles ({", ".join(spaces)}): choose one '
                             'with --namespace')
        if not chosen:
            raise ValueError(f'{bag}: no contact/<wheel>/wrench topics')
        wheels = sorted({_LOAD_TOPIC.match(c.topic)['wheel'] for c in chosen},
                        key=lambda w: (w not in ('front', 'wheel'), w))
        for conn, _, raw in reader.messages(connections=chosen):
            m = _LOAD_TOPIC.match(conn.topic)
            msg = store.deserialize_cdr(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            row = rows.setdefault(stamp, {})
            if m['kind'] == 'wrench':
                row[f'F_{m["wheel"]}'] = -msg.wrench.force.z
            else:
                row[f'x_{m["wheel"]}'] = msg.point.x
    finally:
        reader.close()
    return wheels, rows


def export_csv(bag, out: str | os.PathLike, namespace: str | None = None) -> int:
    """Write the contact loads of ``bag`` to CSV ``out``; return the number of rows.

    Missing samples (a stamp seen on one topic only) are written as empty fields. The file is
    written to a temporary name and renamed when complete.
    """
    wheels, rows = read_contact_loads(bag, namespace)
    columns = ['t'] + [c for w in wheels for c in (f'x_{w}', f'F_{w}')]
    out = Path(out)
    tmp = out.with_name('.' + out.name + '.part')
    try:
        with open(tmp, 'w', encoding='utf-8') as fh:
            fh.write(','.join(columns) + '\n')
            for stamp in sorted(rows):
                row = rows[stamp]
                fields = [repr(stamp * 1e-9)] + [
                    repr(row[c]) if c in row else '' for c in columns[1:]]
                fh.write(','.join(fields) + '\n')
        os.replace(tmp, out)
    except BaseException:
        # A full disk (or Ctrl-C) mid-write leaves neither a partial file nor the temporary one.
        tmp.unlink(missing_ok=True)
        raise
    return len(rows)


def load_columns(csv_path) -> dict[str, np.ndarray]:
    """Read an exported CSV back into columns (NaN for empty fields)."""
    with open(csv_path, encoding='utf-8') as fh:
        header = fh.readline().strip().split(',')
    data = np.genfromtxt(csv_path, delimiter=',', skip_header=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def topics_of(wheels: Iterable[str], namespace: str = '') -> list[str]:
    """Load topic names of the given wheels (wrench and point) under ``namespace``."""
    ns = namespace.rstrip('/')
    return [f'{ns}/contact/{w}/{k}' for w in wheels for k in ('wrench', 'point')]
