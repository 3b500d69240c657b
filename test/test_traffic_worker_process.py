"""
traffic_node's worker process, with the installed node as a process (as ``ros2 run``).

In lockstep the node starts its worker (``python -m vload_ros.ros.traffic_worker``) at once. A
SIGINT to the node's process group (a terminal's Ctrl-C) ends the node with exit code 0 and
its worker with it. A worker killed under a running node ends the node with one FATAL line
naming the signal, exit code 1, and no traceback. No fixed sleeps: every wait is on a process
state, a log line or a stamp.
"""
import os
import signal

from _procs import executable, python_errors, START_TIMEOUT_S, STOP_TIMEOUT_S, wait_for
import pytest
from ros_helpers import import_rclpy, NodeProcess, ros_child_env

from _traffic_node import write_traffic  # noqa: I100

pytestmark = pytest.mark.process


def _worker_of(pid):
    """Return the pid of ``pid``'s traffic worker, or None."""
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as f:
                ppid = int(f.read().rsplit(')', 1)[1].split()[1])
            with open(f'/proc/{entry}/cmdline', 'rb') as f:
                argv = f.read().split(b'\0')
        except (OSError, ValueError):
            continue
        if ppid == pid and b'vload_ros.ros.traffic_worker' in argv:
            return int(entry)
    return None


def _alive(pid):
    try:
        with open(f'/proc/{pid}/stat') as f:
            return not f.read().rsplit(')', 1)[1].split()[0] == 'Z'
    except FileNotFoundError:
        return False


def _start(tmp_path, namespace):
    argv = [executable('traffic_node'), '--ros-args', '-r', f'__ns:={namespace}',
            '-p', f'traffic_file:={write_traffic(tmp_path / "traffic.yaml")}',
            '-p', 'road_source:=spec', '-p', 'use_sim_time:=true']
    node = NodeProcess(argv, ros_child_env(), tmp_path / 'traffic_node.log')
    worker = []
    assert wait_for(lambda: worker.append(_worker_of(node.proc.pid)) or worker[-1],
                    START_TIMEOUT_S), node.log_text()
    return node, worker[-1]


def test_ctrl_c_ends_the_node_and_its_worker(tmp_path):
    node, worker = _start(tmp_path, '/tw_stop')
    try:
        assert wait_for(lambda: 'steps in a worker process' in node.log_text(),
                        START_TIMEOUT_S), node.log_text()
        os.killpg(node.proc.pid, signal.SIGINT)
        assert node.proc.wait(timeout=STOP_TIMEOUT_S) == 0, node.log_text()
        assert wait_for(lambda: not _alive(worker), STOP_TIMEOUT_S)
    finally:
        node.stop()
    text = node.log_path.read_text()
    assert not python_errors(text), python_errors(text)


def test_a_killed_worker_is_one_fatal_line_and_exit_1(tmp_path):
    rclpy = import_rclpy()
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2
    from vload_ros.ros.bag import header_stamp_ns

    node, worker = _start(tmp_path, '/tw_kill')
    context = rclpy.context.Context()
    rclpy.init(args=[], context=context)
    try:
        here = rclpy.create_node('tw_clock', context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(here)
        stamps = []
        here.create_subscription(PointCloud2, '/tw_kill/contact/loads',
                                 lambda m: stamps.append(header_stamp_ns(m)), 1000, raw=True)
        clock = here.create_publisher(Clock, '/clock', 10)
        t = [10 ** 9]

        def tick():
            t[0] += 10 ** 7
            clock.publish(Clock(clock=Time(sec=t[0] // 10 ** 9, nanosec=t[0] % 10 ** 9)))
            executor.spin_once(timeout_sec=0.05)
            return stamps

        # The traffic runs (its worker answers), then the worker dies under it.
        assert wait_for(tick, START_TIMEOUT_S, period_s=0.0), node.log_text()
        os.kill(worker, signal.SIGKILL)
        assert wait_for(lambda: tick() and node.proc.poll() is not None, STOP_TIMEOUT_S,
                        period_s=0.0), node.log_text()
    finally:
        rclpy.try_shutdown(context=context)
        code = node.stop()
    text = node.log_path.read_text()
    assert code == 1, text
    fatal = [line for line in text.splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and fatal[0].endswith('traffic worker killed by signal 9'), text
    assert not python_errors(text), python_errors(text)
