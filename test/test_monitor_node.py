"""load_monitor: finds the tyre topics and reports per-window statistics."""
import numpy as np
import pytest

from ros_helpers import import_rclpy, spin_until

rclpy = import_rclpy()

from rclpy.parameter import Parameter  # noqa: E402

from vload_ros.core.models import build_model  # noqa: E402
from vload_ros.core.road import RoadProfile  # noqa: E402
from vload_ros.monitor_node import LoadMonitor  # noqa: E402
from vload_ros.vehicle_node import VehicleNode  # noqa: E402

from _road_source import RoadSource  # noqa: E402


@pytest.mark.parametrize('reliability', ['reliable', 'best_effort'])
def test_monitor_reports_static_loads_on_flat_road(make_node, ros_executor, reliability):
    monitor = make_node(LoadMonitor, parameter_overrides=[Parameter('period', value=0.3)])
    helper = make_node('test_helper')
    make_node(VehicleNode, parameter_overrides=[Parameter('model', value='hcm2'),
                                                Parameter('qos_reliability', value=reliability)])
    RoadSource(helper).publish(RoadProfile(0.0, 0.1, np.zeros(5001)), 1)

    def full_table():
        return any(len(t) == 3 and int(t[1].split()[1]) > 50 and int(t[2].split()[1]) > 50
                   for t in monitor.tables)
    assert spin_until(ros_executor, full_table, timeout_s=15)
    table = next(t for t in monitor.tables if len(t) == 3 and int(t[1].split()[1]) > 50)
    static = build_model('hcm2').static_loads
    for row, expected in zip(table[1:], static):
        wheel, n, mean, std, dlc, fmin, fmax, lifts = row.split()
        assert wheel in ('front', 'rear')
        assert float(mean) == round(expected, 2) and float(std) == 0.0 and lifts == '0'
    assert [r.split()[0] for r in table[1:]] == ['front', 'rear']
