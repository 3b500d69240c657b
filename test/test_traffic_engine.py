"""
traffic_node's engines: the worker process gives the records of the node's own TrafficSim.

The records of ``WorkerTraffic`` (points, vehicles entered and left, counts) equal those of
``LocalTraffic`` step by step, from a start and after a restart with another road (the records
the worker computed ahead for the old run are dropped). The worker ends when the node closes it
(also while blocked on a full pipe), when the node's process dies, and a worker that dies is
one error naming its exit code.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers import LOADED_S

import vload_ros
from vload_ros.core.roadspec import parse_road_spec
from vload_ros.core.traffic import load_traffic
from vload_ros.ros.traffic_engine import LocalTraffic, WorkerError, WorkerTraffic
from vload_ros.ros.traffic_messages import cloud_arrays

from _traffic_node import ROAD, write_traffic  # noqa: I100

DT = 1e-3


@pytest.fixture
def setup(tmp_path):
    return load_traffic(write_traffic(tmp_path / 'traffic.yaml')), parse_road_spec(ROAD)


@pytest.fixture
def worker():
    engine = WorkerTraffic()
    yield engine
    engine.close()


def _gone(pid: int, timeout: float) -> bool:
    """Wait until process ``pid`` no longer exists (or is a zombie)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with open(f'/proc/{pid}/stat') as f:
                if f.read().split(') ')[-1].startswith('Z'):
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


def test_worker_records_equal_the_nodes_own_sim_and_a_restart_drops_the_old_run(setup, worker):
    desc, road = setup
    local = LocalTraffic()
    start = worker.start(desc, road, DT, True)
    assert start == local.start(desc, road, DT, True)
    seen = {'entered': len(start.entered), 'left': 0, 'points': 0}
    for mine, theirs in zip(worker.run(6000), local.run(6000)):
        assert mine == theirs
        seen['entered'] += len(mine.entered)
        seen['left'] += len(mine.left)
        seen['points'] += cloud_arrays(mine.points).size
    # The run saw vehicles come and go and the counts follow them.
    assert seen['entered'] > 2 and seen['left'] > 0 and seen['points'] > 6000
    assert mine.counts.entered == seen['entered'] and mine.counts.left == seen['left']
    assert mine.counts.tyres == cloud_arrays(mine.points).size
    # A restart on another road: step 0 of the new run, whatever the worker had computed ahead.
    other = parse_road_spec(ROAD.replace('seed=', 'seed=1'))
    first, again = worker.start(desc, other, DT, False), local.start(desc, other, DT, False)
    assert first.step == 0 and first == again
    for mine, theirs in zip(worker.run(300), local.run(300)):
        assert mine == theirs
    assert mine.step == 300


def test_close_ends_a_worker_blocked_on_a_full_pipe(setup, worker):
    worker.start(*setup, DT, True)
    pid = worker._proc.pid
    # The worker computes ahead until the pipe is full, then waits for the reader.
    worker.close(timeout=LOADED_S)
    assert worker._proc.returncode == 0 and _gone(pid, LOADED_S)


def test_a_worker_that_dies_is_one_error_with_its_exit_code(setup, worker):
    worker.start(*setup, DT, True)
    os.kill(worker._proc.pid, signal.SIGKILL)
    with pytest.raises(WorkerError, match=r'^traffic worker killed by signal 9$'):
        for _ in worker.run(10 ** 6):
            pass


def test_the_worker_ends_with_the_nodes_process(tmp_path, setup):
    # A parent that starts a worker, prints its pid and is killed while the worker runs ahead.
    script = tmp_path / 'parent.py'
    script.write_text(
        'import sys, time\n'
        'from vload_ros.core.roadspec import parse_road_spec\n'
        'from vload_ros.core.traffic import load_traffic\n'
        'from vload_ros.ros.traffic_engine import WorkerTraffic\n'
        'w = WorkerTraffic()\n'
        f'w.start(load_traffic({str(tmp_path / "traffic.yaml")!r}), parse_road_spec({ROAD!r}), '
        f'{DT}, True)\n'
        'print(w._proc.pid, flush=True)\n'
        'time.sleep(600)\n')
    write_traffic(tmp_path / 'traffic.yaml')
    # The parent imports this tree's vload_ros, as the test does.
    root = os.path.dirname(os.path.dirname(vload_ros.__file__))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, os.environ.get('PYTHONPATH', '')]))
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                              env=env)
    try:
        pid = int(parent.stdout.readline())
    finally:
        parent.kill()
        parent.wait()
    assert _gone(pid, LOADED_S)
