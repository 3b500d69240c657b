"""
traffic_node's publishers, and how one step's loads reach them.

:class:`TrafficTopics` creates ``contact/loads`` (every step, the load QoS of vehicle_node's
``qos_depth`` / ``qos_reliability``), the latched ``traffic/vehicles`` (reliable, transient
local, depth 1: a late subscriber gets the current list) and ``/diagnostics``; it chooses the
cloud encoder (``fast_publish`` and the start-up self-check: on a mismatch one warning and plain
messages).

With ``per_vehicle_topics``, :class:`PerVehicleTopics` also publishes what a vehicle_node of each
vehicle would: ``vehicles/v<id>/contact/<wheel>/wrench`` and ``.../point`` (point.y: the lane's
y), made as the vehicle enters and destroyed as it leaves.
"""
from __future__ import annotations

import types

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

from .fast_publish import (decode_mismatches, diagnostic_array_encoder, diagnostics_cases,
                           publish_function)
from .traffic_messages import cloud_arrays, cloud_cases, LoadCloud
from .vehicle_messages import VehicleMessages
from .vehicle_topics import BODY_QOS, NO_EVENTS, qos_profiles
from ..core.traffic.fleet import tyre_y

LOADS_TOPIC = 'contact/loads'
VEHICLES_TOPIC = 'traffic/vehicles'
#: The vehicle list: every change is delivered, the last one is kept for late subscribers.
VEHICLES_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL,
                          history=HistoryPolicy.KEEP_LAST)


def choose_cloud(config, logger) -> tuple[bool, LoadCloud]:
    """Return (fast, LoadCloud) as ``config.fast_publish`` and the self-check allow."""
    if config.fast_publish:
        bad = decode_mismatches(cloud_cases(config.road_frame) + diagnostics_cases())
        if not bad:
            return True, LoadCloud(config.road_frame, True)
        logger.warning(f'fast_publish: the preserialized {", ".join(bad)} do not decode to the '
                       'messages rclpy serializes; publishing plain rclpy messages instead')
    return False, LoadCloud(config.road_frame, False)


class TrafficTopics:
    """
    The publishers of one traffic_node.

    :param node: the node
    :param config: the node's typed config
    """

    def __init__(self, node, config) -> None:
        self.fast, self._cloud = choose_cloud(config, node.get_logger())
        self._encode_diagnostics = diagnostic_array_encoder(self.fast)
        self.load_qos = qos_profiles(config)[0]
        self._loads = publish_function(node.create_publisher(
            PointCloud2, LOADS_TOPIC, self.load_qos, event_callbacks=NO_EVENTS), self.fast)
        self._vehicles = node.create_publisher(String, VEHICLES_TOPIC, VEHICLES_QOS)
        self._diagnostics = publish_function(
            node.create_publisher(DiagnosticArray, '/diagnostics', BODY_QOS), self.fast)
        self.per_vehicle = (PerVehicleTopics(node, config, self.load_qos, self.fast)
                            if config.per_vehicle_topics else None)

    def pack_loads(self, points: bytes, t_ns: int):
        """Return the cloud of one step's points, stamped ``t_ns`` (bytes or message)."""
        return self._cloud.pack(*divmod(t_ns, 1_000_000_000), points)

    def publish_loads(self, cloud) -> None:
        """Publish a packed cloud."""
        self._loads(cloud)

    def publish_vehicles(self, text: str) -> None:
        """Publish the ``traffic/vehicles`` JSON ``text``."""
        self._vehicles.publish(String(data=text))

    def publish_diagnostics(self, status: tuple, t_ns: int) -> None:
        """Publish one DiagnosticArray holding ``status``, stamped ``t_ns``."""
        sec, nanosec = divmod(t_ns, 1_000_000_000)
        self._diagnostics(self._encode_diagnostics(sec, nanosec, '', [status]))


class PerVehicleTopics:
    """``vehicles/v<id>/contact/<wheel>/{wrench,point}`` of every vehicle on the road."""

    def __init__(self, node, config, qos, fast: bool) -> None:
        self._node, self._config, self._qos, self._fast = node, config, qos, fast
        self._vehicles: dict[int, tuple] = {}

    def add(self, vehicle) -> None:
        """Create the publishers and messages of ``vehicle`` (a ``VehicleInstance``)."""
        node, prefix = self._node, f'vehicles/v{vehicle.vid}/contact'
        messages = VehicleMessages(vehicle.model, self._config.road_frame, '',
                                   vehicle.track.lane.y, self._fast, tyre_y=tyre_y(vehicle))
        pubs = [node.create_publisher(msg_type, f'{prefix}/{w}/{kind}', self._qos,
                                      event_callbacks=NO_EVENTS)
                for w in vehicle.model.wheel_names
                for msg_type, kind in ((WrenchStamped, 'wrench'), (PointStamped, 'point'))]
        self._vehicles[vehicle.vid] = (messages, pubs,
                                       [publish_function(p, self._fast) for p in pubs])

    def remove(self, vid: int) -> None:
        """Destroy the publishers of vehicle ``vid``."""
        entry = self._vehicles.pop(vid, None)
        if entry is not None:
            for pub in entry[1]:
                self._node.destroy_publisher(pub)

    def step(self, sim, points: bytes, t_ns: int) -> None:
        """Follow ``sim``'s vehicles (a ``TrafficSim``), publish the step's cloud ``points``."""
        for v in sim.left:
            self.remove(v.vid)
        for v in sim.entered:
            self.add(v)
        self.publish(cloud_arrays(points), *divmod(t_ns, 1_000_000_000))

    def clear(self) -> None:
        """Destroy every vehicle's publishers."""
        for vid in list(self._vehicles):
            self.remove(vid)

    def publish(self, points: np.ndarray, sec: int, nanosec: int) -> None:
        """Publish every vehicle's wrenches and points of one step (``POINT_DTYPE``, ordered)."""
        if not points.size:
            return
        vehicle = points['vehicle']
        starts = np.flatnonzero(np.r_[True, vehicle[1:] != vehicle[:-1]])
        ends = np.r_[starts[1:], points.size]
        force, x, z = points['force'].tolist(), points['x'].tolist(), points['z'].tolist()
        for vid, a, b in zip(vehicle[starts].tolist(), starts.tolist(), ends.tolist()):
            entry = self._vehicles.get(vid)
            if entry is None:
                continue
            values = types.SimpleNamespace(force=force[a:b], wheel_x=x[a:b], wheel_y=z[a:b])
            for publish, data in zip(entry[2], entry[0].pack_loads(values, sec, nanosec)):
                publish(data)
