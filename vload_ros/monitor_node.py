"""load_monitor: live per-tyre load statistics, one table per second (used by ``make run``).

Subscribes every ``contact/<wheel>/wrench`` topic it finds under its namespace (rescanned each
second, so it may start before the vehicle) and logs, per tyre and per ``period`` seconds: sample
count, mean, standard deviation, dynamic load coefficient DLC = std / mean, min and max of the
contact force F = -force.z (N), and lift-offs (transitions to F = 0).
"""
from __future__ import annotations

import sys

import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .core.stats import TABLE_HEADER, RunningLoadStats, format_row
from .ros.node_main import run_node
from .ros.parameters import ParamSpec, declare_all

MONITOR_SPECS = (
    ParamSpec('period', 1.0, 'statistics window and print period', 's', (0.1, 3600.0),
              read_only=True),
)
#: Best effort: it matches a vehicle_node of either ``qos_reliability`` (a reliable reader would
#: not match a best-effort writer), and spares a reliable writer its acknowledgements. A lost
#: sample only thins a window's statistics (the ``samples`` column shows it).
LOAD_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'


class LoadMonitor(Node):
    """Accumulate tyre forces per window and log a statistics table each period."""

    def __init__(self, **kwargs) -> None:
        super().__init__('load_monitor', **kwargs)
        period = declare_all(self, MONITOR_SPECS)['period']
        self._topics: list[str] = []
        self._forces: list[list[float]] = []
        self._stats = RunningLoadStats(0)
        self.tables: list[list[str]] = []   # every logged table, for tests and embedding
        self._scan()
        self.create_timer(period, self._report)

    def _scan(self) -> None:
        prefix = self.get_namespace().rstrip('/') + '/contact/'
        found = sorted(name for name, types in self.get_topic_names_and_types()
                       if name.startswith(prefix) and name.endswith('/wrench')
                       and WRENCH_TYPE in types and name not in self._topics)
        for topic in found:
            index = len(self._topics)
            self._topics.append(topic)
            self._forces.append([])
            self.create_subscription(WrenchStamped, topic,
                                     lambda msg, i=index: self._forces[i].append(-msg.wrench.force.z),
                                     LOAD_QOS)
            self.get_logger().info(f'monitoring {topic}')
        if found:
            self._stats.grow(len(self._topics))

    def _report(self) -> None:
        self._scan()
        if not self._topics:
            self.get_logger().info('waiting for contact/<wheel>/wrench topics',
                                   throttle_duration_sec=5.0)
            return
        self._stats.reset()
        for i, samples in enumerate(self._forces):
            self._stats.add(i, samples)
            samples.clear()
        prefix = self.get_namespace().rstrip('/') + '/contact/'
        rows = [TABLE_HEADER] + [
            format_row(topic[len(prefix):-len('/wrench')], self._stats.summary(i))
            for i, topic in enumerate(self._topics)]
        self.tables.append(rows)
        self.get_logger().info('tyre loads over the last window:\n' + '\n'.join(rows))


def main(args=None) -> int:
    """Entry point of ``ros2 run vload_ros load_monitor``; returns the exit code."""
    return run_node(LoadMonitor, 'load_monitor', args)


if __name__ == '__main__':
    sys.exit(main())
