"""
The real ``ros2`` CLI drives the nodes as processes.

``ros2 run`` starts roughness_node and vehicle_node (wrenches arrive); ``ros2 param dump`` of the
running vehicle, edited and given back with ``--params-file`` to a second vehicle, dumps the
same values; ``ros2 param set`` takes a valid value and refuses an invalid one; Ctrl-C on the
``ros2 run`` process group ends everything with exit code 0.

Where neither ``../shared/ros2-jazzy-cli`` nor a ``ros2`` command exists, the module skips with
that reason. ``ros2 run`` does not forward signals: the tests signal its process group, as a
terminal's Ctrl-C does. The CLI runs with ``--no-daemon`` (no daemon is left behind) and is
retried while it does not find a node yet.
"""
import os
import signal
import subprocess

from _procs import (CLI_SPIN_S, log_of, python_errors, ros2, ros2_command, START_TIMEOUT_S,
                    STOP_TIMEOUT_S)
import pytest
from ros_helpers import import_rclpy, NodeProcess, ros_child_env, spin_until
import yaml

pytestmark = pytest.mark.process

NS = f'/cli{os.getpid()}'
EDITS = {'speed': 12.5, 'end_of_road': 'wrap', 'footprint': {'enabled': True},
         'vehicle': {'m_s': 1300.0}}


@pytest.fixture(scope='module')
def env():
    ros2_command()
    import_rclpy()
    return ros_child_env()


@pytest.fixture(scope='module')
def running(env, tmp_path_factory):
    """Start roughness_node and vehicle_node with ``ros2 run`` in namespace NS."""
    logs = tmp_path_factory.mktemp('ros2_run')
    nodes = {name: NodeProcess([ros2_command(), 'run', 'vload_ros', name, '--ros-args',
                                '-r', f'__ns:={NS}'], env, logs / f'{name}.log')
             for name in ('roughness_node', 'vehicle_node')}
    yield nodes
    for node in nodes.values():
        node.stop(grace_s=STOP_TIMEOUT_S)


def _param(*args, env):
    return ros2('param', *args, '--no-daemon', '--spin-time', CLI_SPIN_S, env=env)


def _dump(fqn, env):
    result = _param('dump', fqn, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    return yaml.safe_load(result.stdout)[fqn]['ros__parameters']


def _merge(base, edits):
    merged = dict(base)
    for key, value in edits.items():
        merged[key] = _merge(base[key], value) if isinstance(value, dict) else value
    return merged


def test_ros2_run_nodes_publish_wrenches(running, ros_context, ros_executor):
    rclpy = import_rclpy()
    from geometry_msgs.msg import WrenchStamped
    probe = rclpy.create_node('cli_probe', context=ros_context)
    got = {'front': [], 'rear': []}
    for wheel, msgs in got.items():
        probe.create_subscription(WrenchStamped, f'{NS}/contact/{wheel}/wrench', msgs.append,
                                  10)
    ros_executor.add_node(probe)
    assert spin_until(ros_executor, lambda: all(got.values()), timeout_s=START_TIMEOUT_S), \
        '\n'.join(log_of(n)[-2000:] for n in running.values())
    assert -got['front'][-1].wrench.force.z > 0.0


def test_param_dump_edit_and_reload_give_the_same_values(running, env, tmp_path):
    dumped = _dump(f'{NS}/vehicle_node', env)
    assert dumped['preset'] == '' and 'm_s' in dumped['vehicle'], dumped
    edited = _merge(dumped, EDITS)
    path = tmp_path / 'vehicle_node.yaml'
    path.write_text(yaml.safe_dump({f'{NS}_reload/vehicle_node': {'ros__parameters': edited}}))
    reload = NodeProcess([ros2_command(), 'run', 'vload_ros', 'vehicle_node', '--ros-args',
                          '-r', f'__ns:={NS}_reload', '--params-file', str(path)],
                         env, tmp_path / 'reload.log')
    try:
        reloaded = _dump(f'{NS}_reload/vehicle_node', env)
    finally:
        code = reload.stop(grace_s=STOP_TIMEOUT_S)
    assert reloaded == edited
    assert code == 0, log_of(reload)[-3000:]


def test_param_set_takes_a_valid_value_and_refuses_an_invalid_one(running, env):
    fqn = f'{NS}/vehicle_node'
    ok = _param('set', fqn, 'speed', '25.0', env=env)
    assert 'Set parameter successful' in ok.stdout, ok.stdout + ok.stderr
    refused = _param('set', fqn, 'speed', '900.0', env=env)
    said = refused.stdout + refused.stderr
    assert 'Setting parameter failed' in said and 'out of range' in said, said
    got = _param('get', fqn, 'speed', env=env)
    assert got.stdout.strip() == 'Double value is: 25.0', got.stdout + got.stderr
    assert running['vehicle_node'].proc.poll() is None, log_of(running['vehicle_node'])


def _group_state(pgid):
    """Return 'pid state wchan argv0' of the processes of group ``pgid`` (for a failure)."""
    out = []
    for entry in filter(str.isdigit, os.listdir('/proc')):
        try:
            with open(f'/proc/{entry}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
            if int(fields[2]) != pgid:
                continue
            with open(f'/proc/{entry}/wchan') as f:
                wchan = f.read()
            with open(f'/proc/{entry}/cmdline', 'rb') as f:
                argv = f.read().split(b'\0')
        except (OSError, ValueError):
            continue
        out.append(f'{entry} {fields[0]} {wchan} {b" ".join(argv[:4]).decode(errors="replace")}')
    return '; '.join(out) or 'none'


def test_ctrl_c_on_ros2_run_exits_0_without_traceback(running):
    for node in running.values():
        assert node.proc.poll() is None, log_of(node)[-3000:]
        os.killpg(node.proc.pid, signal.SIGINT)
    for node in running.values():
        try:
            code = node.proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f'{node.argv[3]} still runs {STOP_TIMEOUT_S:g} s after SIGINT; its '
                        f'group: {_group_state(node.proc.pid)}\n{log_of(node)[-3000:]}')
        text = log_of(node)
        assert code == 0, f'{node.argv[3]} exit code {code}:\n{text[-3000:]}'
        assert not python_errors(text), python_errors(text)
