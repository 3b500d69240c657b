"""
traffic_node: every step of every tyre in one cloud, each vehicle equal to its own run.

In lockstep with ``/clock`` (in-process, own Context): the stamps of ``contact/loads`` are
contiguous on the dt grid; every vehicle's points (force, chainage, elevation, lateral position)
equal its single-vehicle Stepper run; vehicles enter and leave at their steps; the latched
``traffic/vehicles`` lists the vehicles of the cloud at its stamp and reaches a late subscriber;
the diagnostics count the vehicles. Also: the road from ``road/profile``, real time, the
optional per-vehicle topics, a backward clock jump, start-up errors, the cloud encoding.
"""
import numpy as np
import pytest

from ros_helpers import import_rclpy, LOADED_S, spin_until

rclpy = import_rclpy()

from geometry_msgs.msg import WrenchStamped  # noqa: E402,I100
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from vload_ros.core.road import RoadProfile  # noqa: E402
from vload_ros.core.roadspec import parse_road_spec  # noqa: E402
from vload_ros.core.traffic import lane_tracks, load_traffic, VehicleFactory  # noqa: E402
from vload_ros.core.traffic.fleet import tyre_y  # noqa: E402
from vload_ros.ros.fast_publish import decode_mismatches  # noqa: E402
from vload_ros.ros.traffic_messages import (cloud_arrays, cloud_cases, LoadCloud,  # noqa: E402
                                            POINT_STEP, PointBuffer)

from _lockstep import MS, stamp_ns  # noqa: E402,I100
from _road_source import RoadSource  # noqa: E402
from _traffic_node import (LATCHED, ROAD, start_traffic, TRAFFIC,  # noqa: E402
                           write_traffic)
from test_traffic import _stepper_run  # noqa: E402

DT = 1e-3
DT_NS = MS


@pytest.fixture
def traffic_file(tmp_path):
    return write_traffic(tmp_path / 'traffic.yaml')


def _vehicles(path, road, steps):
    """Return the vehicles of the description that enter within ``steps``."""
    desc = load_traffic(path)
    out = []
    for v in VehicleFactory(desc, lane_tracks(desc, road), DT):
        if v.entry_step >= steps:
            return out
        out.append(v)


def _reference(v, samples, road):
    """Force, chainage, elevation per tyre of ``v``'s own Stepper run, and its lift-offs."""
    ref = _stepper_run(v, samples)
    return ref['force'], ref['x'], road.elevation(ref['x']), int(ref['lift_offs'].sum())


def _series(table, vid):
    """(step indices, points (steps, w)) of vehicle ``vid`` in the table of all points."""
    mine = table[table['vehicle'] == vid]
    steps = np.unique(mine['step'])
    return steps, mine['points'].reshape(steps.size, -1)


def _table(clouds):
    """Every point of ``clouds`` with its step index (structured: step, points)."""
    sizes = [p.size for p in clouds]
    out = np.zeros(sum(sizes), dtype=[('step', np.int64), ('vehicle', np.int64),
                                      ('points', clouds[0].dtype)])
    out['step'] = np.repeat(np.arange(len(clouds)), sizes)
    out['points'] = np.concatenate(clouds)
    out['vehicle'] = out['points']['vehicle']
    return out


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def test_lockstep_publishes_every_step_of_every_tyre_as_each_vehicles_own_run(
        make_node, ros_executor, traffic_file):
    drive = start_traffic(make_node, ros_executor, traffic_file, 'traffic_helper',
                          use_sim_time=True, road_source='spec')
    t0 = drive.start()
    drive.advance(5000, step_ms=50, timeout_s=LOADED_S)
    stamps = np.array(drive.stamps, dtype=np.int64)
    steps = stamps.size
    assert np.array_equal(stamps, t0 + DT_NS * np.arange(steps)), 'stamps not contiguous'
    assert steps == 5001
    road = parse_road_spec(ROAD)
    vehicles = _vehicles(traffic_file, road, steps)
    seen = set(np.unique(np.concatenate([p['vehicle'] for p in drive.clouds])).tolist())
    assert seen == {v.vid for v in vehicles}
    left = [v for v in vehicles if v.exit_step < steps - 1]
    assert len(left) >= 3 and len(vehicles) >= 8, 'vehicles must enter and leave'
    assert {v.direction for v in vehicles} == {1, -1}
    lifted, table = 0, _table(drive.clouds)
    for v in vehicles:
        k, pts = _series(table, v.vid)
        samples = min(v.last_step + 1, steps - v.entry_step)
        assert np.array_equal(k, v.entry_step + np.arange(samples)), f'vehicle {v.vid} steps'
        w = v.model.n_wheels
        assert pts.shape == (samples, w)
        assert np.array_equal(pts['wheel'], np.broadcast_to(np.arange(w), pts.shape))
        force, x, z, lifts = _reference(v, samples, road)
        lifted += lifts
        assert _rel(pts['force'], force) <= 1e-12, f'vehicle {v.vid} force'
        assert np.array_equal(pts['x'], x) and np.array_equal(pts['z'], z)
        assert np.array_equal(pts['y'], np.broadcast_to(tyre_y(v), pts.shape))
    assert lifted > 0, 'the class E road should lift some tyre off'
    _check_vehicle_lists(drive, vehicles, t0)
    diag = drive.wait_diag(lambda d: int(d['steps']) == steps - 1)
    assert int(diag['vehicles_entered']) == len(vehicles)
    assert int(diag['vehicles_left']) == len(left)
    assert int(diag['lift_off_events']) == lifted
    assert diag['_message'] == 'running' and drive.warnings() == []


def _check_vehicle_lists(drive, vehicles, t0):
    """Each vehicle list names the vehicles of the cloud at its stamp, entries and exits."""
    by_id = {v.vid: v for v in vehicles}
    assert drive.vehicles, 'no traffic/vehicles message'
    announced = set()
    for msg in drive.vehicles:
        k = (msg['stamp_ns'] - t0) // DT_NS
        ids = [r['id'] for r in msg['vehicles']]
        assert ids == sorted(set(drive.clouds[k]['vehicle'].tolist()))
        assert msg['list'] == 'on_road'
        for vid in msg['entered']:
            assert by_id[vid].entry_step == k
        for vid in msg['left']:
            assert by_id[vid].exit_step == k - 1
        for record in msg['vehicles']:
            v = by_id[record['id']]
            assert record['class'] == v.vclass and record['lane'] == v.lane
            assert [w['name'] for w in record['wheels']] == list(v.model.wheel_names)
            assert record['params'] == v.params.as_dict()
        announced |= set(msg['entered'])
    assert announced == set(by_id)


def test_vehicle_list_is_latched_for_a_late_subscriber(make_node, ros_executor, traffic_file):
    drive = start_traffic(make_node, ros_executor, traffic_file, 'traffic_latch_helper',
                          use_sim_time=True, road_source='spec')
    drive.start()
    drive.advance(2000, step_ms=50, timeout_s=LOADED_S)
    assert len(drive.vehicles) >= 2
    late, got = make_node('traffic_late_reader'), []
    late.create_subscription(String, 'traffic/vehicles', got.append, LATCHED)
    assert spin_until(ros_executor, lambda: bool(got), LOADED_S)
    drive.mark_log()     # what the node sent before this has come
    import json
    assert [json.loads(m.data) for m in got] == [drive.vehicles[-1]]


def test_road_from_road_profile_and_a_backward_clock_jump_restarts(
        make_node, ros_executor, traffic_file):
    drive = start_traffic(make_node, ros_executor, traffic_file, 'traffic_road_helper',
                          use_sim_time=True)
    drive.publish(drive.t_ns + MS)
    diag = drive.wait_diag(lambda d: d['_message'] == 'waiting for road/profile')
    assert diag['_message'] == 'waiting for road/profile' and not drive.stamps
    road = parse_road_spec(ROAD)
    RoadSource(drive.helper).publish(RoadProfile.from_samples(road.x, road.z), 1)
    t0 = drive.start()
    drive.advance(1000, step_ms=50, timeout_s=LOADED_S)
    first = [p.copy() for p in drive.clouds]
    # The co-simulation restarts its time: the traffic starts again from its description.
    drive.clouds.clear()
    drive.stamps.clear()
    drive.publish(t0 - 500 * MS)
    assert spin_until(ros_executor, lambda: bool(drive.stamps), LOADED_S)
    assert drive.stamps[0] == t0 - 500 * MS
    drive.t_ns = drive.stamps[0]
    drive.advance(1000, step_ms=50, timeout_s=LOADED_S)
    assert len(drive.clouds) == len(first)
    assert all(np.array_equal(a, b) for a, b in zip(drive.clouds, first))
    assert drive.warnings('clock jumped backwards')
    assert drive.wait_diag(lambda d: d['traffic_restarts'] == '1')['traffic_restarts'] == '1'


def test_real_time_publishes_on_the_step_grid(make_node, ros_executor, traffic_file):
    drive = start_traffic(make_node, ros_executor, traffic_file, 'traffic_rt_helper',
                          road_source='spec')
    assert spin_until(ros_executor, lambda: len(drive.stamps) >= 500, LOADED_S)
    steps = np.diff(np.array(drive.stamps, dtype=np.int64))
    assert np.all(steps > 0) and np.all(steps % DT_NS == 0)
    diag = drive.wait_diag(lambda d: float(d['real_time_factor']) > 0.0)
    assert int(diag['vehicles_entered']) >= 1 and 'tick_wake_latency_us_p50' in diag


def test_per_vehicle_topics_carry_the_clouds_loads(make_node, ros_executor, traffic_file):
    drive = start_traffic(make_node, ros_executor, traffic_file, 'traffic_pv_helper',
                          use_sim_time=True, road_source='spec', per_vehicle_topics=True)
    got = []
    drive.helper.create_subscription(
        WrenchStamped, 'vehicles/v0/contact/tractor_axle2/wrench', got.append,
        QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
    t0 = drive.start()
    assert spin_until(ros_executor, lambda: drive.helper.count_publishers(
        '/vehicles/v0/contact/tractor_axle2/wrench') == 1, LOADED_S)
    drive.advance(500, step_ms=50, timeout_s=LOADED_S)
    assert spin_until(ros_executor, lambda: got and stamp_ns(got[-1]) == drive.t_ns, LOADED_S)
    by_stamp = {stamp_ns(m): -m.wrench.force.z for m in got}
    for k, pts in enumerate(drive.clouds):
        if t0 + k * DT_NS in by_stamp:
            mine = pts[(pts['vehicle'] == 0) & (pts['wheel'] == 1)]
            assert by_stamp[t0 + k * DT_NS] == mine['force'][0]
    assert len(by_stamp) >= 400


@pytest.mark.parametrize('params, says', [
    ({'traffic_file': 'no_such_traffic.yaml'}, "traffic_file 'no_such_traffic.yaml' not found"),
    ({'road_source': 'spec', 'road': 'harmonic:amplitude=0.01,wavelength=5'},
     'give entry_x and exit_x'),
    ({'road_source': 'spec', 'road': 'iso8608:class=Q'}, 'road'),
])
def test_start_up_errors_are_one_line_naming_the_field(make_node, traffic_file, params, says):
    from rclpy.parameter import Parameter
    from vload_ros.traffic_node import TrafficNode
    values = {'traffic_file': str(traffic_file), **params}
    with pytest.raises(ValueError) as err:
        make_node(TrafficNode, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
    text = str(err.value)
    assert says in text and '\n' not in text


def test_spec_road_needs_a_road(make_node, tmp_path):
    from rclpy.parameter import Parameter
    from vload_ros.traffic_node import TrafficNode
    no_road = {k: v for k, v in TRAFFIC.items() if k != 'road'}
    path = write_traffic(tmp_path / 'noroad.yaml', no_road)
    with pytest.raises(ValueError, match='no road: set road'):
        make_node(TrafficNode, parameter_overrides=[
            Parameter('traffic_file', value=str(path)), Parameter('road_source', value='spec')])


def test_cloud_bytes_decode_to_rclpys_message_and_a_defect_is_caught():
    assert decode_mismatches(cloud_cases('road')) == []
    cases = cloud_cases('road')
    label, kind, data, msg = cases[-1]
    bad = bytearray(data)
    bad[-1] ^= 1                        # is_dense
    assert decode_mismatches([(label, kind, bytes(bad), msg)]) == [label]
    pts = cloud_arrays(msg, msg.point_step)
    assert msg.point_step == POINT_STEP and pts.size == 5
    assert pts['vehicle'].tolist() == [7, 7, 8, 8, 9] and pts['wheel'].tolist() == [0, 1, 0, 1, 0]
    with pytest.raises(ValueError, match='not points of 40 bytes'):
        cloud_arrays(bytes(39))
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2
    empty = deserialize_message(LoadCloud('road', True).pack(3, 4, b''), PointCloud2)
    assert (empty.width, empty.row_step, len(empty.data)) == (0, 0, 0)
    assert (empty.header.stamp.sec, empty.header.stamp.nanosec) == (3, 4)
    assert [f.name for f in empty.fields] == ['x', 'y', 'z', 'force', 'vehicle', 'wheel']


def test_cloud_of_a_kept_layout_takes_each_steps_values_and_a_new_layout_whole():
    from vload_ros.core.traffic import StepLoads
    cloud, points = LoadCloud('road', True), PointBuffer()
    vehicle, wheel, y = np.array([3, 3, 4]), np.array([0, 1, 0]), np.array([1.0, -1.0, 2.0])

    def loads(x, vehicle=vehicle, wheel=wheel, y=y):
        n = len(x)
        x = np.asarray(x, float)
        return StepLoads(0.0, vehicle, wheel, x, y, 0.1 * x, 100.0 * x, np.ones(n, bool))

    def decoded(step_loads):
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import PointCloud2
        data = points.fill(step_loads).tobytes()
        return cloud_arrays(deserialize_message(cloud.pack(0, 0, data), PointCloud2))

    # The same layout arrays, new values each step (as TrafficSim.loads hands them out).
    for x in ([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]):
        pts = decoded(loads(x))
        assert pts['x'].tolist() == x and pts['force'].tolist() == [100.0 * v for v in x]
        assert pts['vehicle'].tolist() == [3, 3, 4] and pts['y'].tolist() == [1.0, -1.0, 2.0]
    # A vehicle left: new, shorter layout arrays.
    pts = decoded(loads([7.0, 8.0], vehicle[:2].copy(), wheel[:2].copy(), y[:2] + 5.0))
    assert pts['x'].tolist() == [7.0, 8.0] and pts['y'].tolist() == [6.0, 4.0]
    assert pts['vehicle'].tolist() == [3, 3] and pts['wheel'].tolist() == [0, 1]
