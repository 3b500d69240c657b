"""
Start-up problems end a node with one FATAL line and exit code 1; unknown overrides are named.

As processes (the installed vehicle_node): bad ROS arguments, params files that are missing, a
directory, garbage or binary, invalid values, unknown and renamed parameters. Then the pieces of
``vload_ros.ros.startup`` on their own (no ROS): argument scanning, rcl's messages made readable,
params-file sections, errors versus warnings.
"""
import subprocess

from _procs import executable, log_of, python_errors, START_TIMEOUT_S, STOP_TIMEOUT_S, wait_for
import pytest
from ros_helpers import import_rclpy, NodeProcess, ros_child_env
from vload_ros.ros import startup

GARBAGE = 'garbage: [unclosed\n  x: "a line of the file"\n'
KEYED = '/**/load_monitor:\n  ros__parameters:\n    perod: 5.0\n'
SHARED = ('/**:\n  ros__parameters:\n    spec: flat\n'
          'load_monitr:\n  ros__parameters:\n    period: 5.0\n')


def _file(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return str(path)


# node_main is the same for every node: load_monitor (0.5 s of CPU to start) stands for all,
# vehicle_node (2.6 s) for what is its own.
CASES = {
    'missing file': ('load_monitor', lambda d: ['--params-file', f'{d}/none.yaml'],
                     "params file '{d}/none.yaml' not found"),
    'directory': ('load_monitor', lambda d: ['--params-file', str(d)],
                  'is a directory, not a YAML file'),
    'garbage': ('load_monitor', lambda d: ['--params-file', _file(d, 'g.yaml', GARBAGE)],
                'is not valid ROS parameter YAML: Sequences can only be values'),
    'binary': ('load_monitor', lambda d: ['--params-file', _file(d, 'b', bytes(range(256)))],
               'is not a text (UTF-8 YAML) file'),
    '-p without value': ('load_monitor', lambda d: ['-p', 'period'],
                         "bad ROS argument '-p period': expected -p NAME:=VALUE"),
    'unknown flag': ('load_monitor', lambda d: ['--bogus'], 'unknown ROS argument(s): --bogus'),
    'wrong type': ('load_monitor', lambda d: ['-p', 'period:=abc'],
                   "Trying to set parameter 'period' to 'abc'"),
    'out of range': ('load_monitor', lambda d: ['-p', 'period:=0.01'],
                     'Parameter period out of range'),
    'misspelt': ('load_monitor', lambda d: ['-p', 'perod:=5.0'],
                 '`perod` is not a parameter of load_monitor; did you mean `period`?'),
    'node-keyed file': ('load_monitor', lambda d: ['--params-file', _file(d, 'n.yaml', KEYED)],
                        '`perod` is not a parameter of load_monitor; did you mean `period`?'),
    'misspelt vehicle.*': ('vehicle_node', lambda d: ['-p', 'vehicle.ms:=-5.0'],
                           '`vehicle.ms` is not a parameter of vehicle_node; did you mean '
                           '`vehicle.m_s`?'),
    'renamed': ('vehicle_node', lambda d: ['-p', 'vehicle:=truck_2axle'],
                '`vehicle` is not a parameter of vehicle_node; it was renamed to `preset`'),
}


@pytest.mark.process
@pytest.mark.parametrize('case', list(CASES))
def test_start_up_error_is_one_fatal_line_and_exit_1(case, tmp_path):
    import_rclpy()
    name, ros_args, expected = CASES[case]
    result = subprocess.run([executable(name), '--ros-args', *ros_args(tmp_path)],
                            env=ros_child_env(), capture_output=True, text=True,
                            timeout=START_TIMEOUT_S, stdin=subprocess.DEVNULL)
    out = result.stdout + result.stderr
    fatal = [line for line in out.splitlines() if 'FATAL' in line]
    assert result.returncode == 1, out
    assert len(fatal) == 1 and expected.format(d=tmp_path) in fatal[0], out
    assert '[ERROR]' not in out and not python_errors(out), out
    assert 'a line of the file' not in out


@pytest.mark.process
def test_overrides_under_a_wildcard_and_a_near_miss_section_only_warn(tmp_path):
    import_rclpy()
    path = _file(tmp_path, 'shared.yaml', SHARED)
    node = NodeProcess([executable('load_monitor'), '--ros-args', '--params-file', path],
                       ros_child_env(), tmp_path / 'load_monitor.log')
    try:
        assert wait_for(lambda: node.proc.poll() is not None or 'waiting for' in log_of(node)), \
            log_of(node)
        assert node.proc.poll() is None, log_of(node)
    finally:
        code = node.stop(grace_s=STOP_TIMEOUT_S)
    text = log_of(node)
    assert code == 0, text
    assert '`spec` is not a parameter of load_monitor; did you mean `speed`?' not in text
    assert '`spec` is not a parameter of load_monitor (`ros2 param list /load_monitor` lists ' \
           'them) (set under a wildcard key, ignored)' in text
    assert f"params file '{path}': section `load_monitr` matches no node here; did you mean " \
           '`load_monitor`?' in text
    assert text.count('[WARN]') == 2, text


# ------------------------------------------------------------------- the pieces, without ROS

class FakeNode:
    """The few Node methods check_overrides uses."""

    def __init__(self, declared, overrides, name='vehicle_node'):
        self.declared = declared
        self._parameter_overrides = dict.fromkeys(overrides)
        self.name = name

    def get_name(self):
        return self.name

    def get_fully_qualified_name(self):
        return '/' + self.name

    def has_parameter(self, name):
        return name in self.declared

    def get_parameters_by_prefix(self, prefix):
        return {n: None for n in self.declared if n.startswith(prefix)}


def test_ros_arguments_reads_only_the_ros_args_sections():
    argv = ['prog', '-p', 'x', '--ros-args', '-p', 'a:=1', '--params-file', 'f.yaml', '--',
            '-p', 'not:=ros', '--ros-args', '-r', '__ns:=/n', '--param', 'b:=2']
    assert startup.ros_arguments(argv) == [('-p', 'a:=1'), ('--params-file', 'f.yaml'),
                                           ('-r', '__ns:=/n'), ('--param', 'b:=2')]


@pytest.mark.parametrize('message, line', [
    ("failed to initialize rcl: Couldn't parse params file: '--params-file /x.yaml'. Error: "
     'Cannot have a value before ros__parameters at line 2, at /project/src/parse.c:818, at '
     '/project/src/rcl/arguments.c:415',
     "params file '/x.yaml' is not valid ROS parameter YAML: Cannot have a value before "
     'ros__parameters at line 2'),
    ("failed to initialize rcl: Couldn't parse remap rule: '-r foo'. Error: Expected lexeme "
     'type (19) not found, search ended at index 3, at /project/src/rcl/lexer_lookahead.c:239',
     "bad ROS argument '-r foo': expected -r FROM:=TO"),
    ("failed to initialize rcl: Couldn't parse log level: '--log-level loud'. Error: Argument "
     'does not use a valid severity level, at /project/src/rcl/arguments.c:1858',
     "bad ROS argument '--log-level loud': expected --log-level [LOGGER:=]LEVEL, LEVEL one of "
     'debug, info, warn, error, fatal'),
])
def test_rcl_errors_become_one_readable_line(message, line):
    assert startup.describe_init_error(RuntimeError(message)) == line


def test_sections_of_nested_and_wildcard_keys(tmp_path):
    path = _file(tmp_path, 'p.yaml', (
        'car:\n  vehicle_node:\n    ros__parameters:\n      speed: 1.0\n'
        '      vehicle: {m_s: 1.0}\n'
        '/**:\n  ros__parameters: {use_sim_time: true}\n'))
    assert startup.params_file_sections(path) == {
        'car/vehicle_node': {'speed', 'vehicle.m_s'}, '/**': {'use_sim_time'}}


def test_unknown_overrides_are_errors_when_addressed_to_the_node(tmp_path):
    keyed = _file(tmp_path, 'k.yaml', '/a/vehicle_node:\n  ros__parameters: {fotprint.mode: x}\n')
    wild = _file(tmp_path, 'w.yaml', '/**:\n  ros__parameters: {spec: flat}\n')
    node = FakeNode(['speed', 'footprint.mode'], ['sped', 'fotprint.mode', 'spec', 'speed',
                                                  'zzz'])
    argv = ['p', '--ros-args', '-p', 'sped:=1.0', '-p', 'roughness_node:zzz:=1', '-p',
            'vehicle_node:zzz:=2', '--params-file', keyed, '--params-file', wild]
    errors, warnings = startup.check_overrides(node, argv)
    assert errors == [
        '`fotprint.mode` is not a parameter of vehicle_node; did you mean `footprint.mode`?',
        '`sped` is not a parameter of vehicle_node; did you mean `speed`?',
        '`zzz` is not a parameter of vehicle_node (`ros2 param list /vehicle_node` lists them)']
    assert warnings == ['`spec` is not a parameter of vehicle_node; did you mean `speed`? '
                        '(set under a wildcard key, ignored)']


def test_a_section_for_another_node_is_no_near_miss(tmp_path):
    path = _file(tmp_path, 'two.yaml', ('roughness_node:\n  ros__parameters: {spec: flat}\n'
                                        'vehicle_nodes:\n  ros__parameters: {speed: 1.0}\n'))
    names, warnings = startup.explicit_names(['p', '--ros-args', '--params-file', path],
                                             'vehicle_node')
    assert names == set()
    assert len(warnings) == 1 and '`vehicle_nodes`' in warnings[0], warnings


STUCK = """
import sys, time
import rclpy
from rclpy.node import Node
from vload_ros.ros import node_main
node_main.TEARDOWN_LIMIT_S = 0.5


class Stuck(Node):
    def __init__(self):
        super().__init__('stuck_teardown')
        rclpy.shutdown()            # the spin ends at once

    def destroy_node(self):
        time.sleep(120)             # a teardown that does not end


sys.exit(node_main.run_node(Stuck, 'stuck_teardown', ['stuck']))
"""


def test_a_teardown_that_hangs_ends_with_exit_1_and_the_stacks(tmp_path):
    import os
    import sys
    import time
    import vload_ros
    script = tmp_path / 'stuck.py'
    script.write_text(STUCK)
    root = os.path.dirname(os.path.dirname(vload_ros.__file__))
    env = dict(ros_child_env(), PYTHONPATH=os.pathsep.join(
        [root, os.environ.get('PYTHONPATH', '')]))
    t0 = time.monotonic()
    result = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                            text=True, timeout=START_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert result.returncode == 1, result.stdout + result.stderr
    assert time.monotonic() - t0 < 100.0, 'the watchdog did not end the teardown'
    assert 'Timeout (0:00:00.500000)!' in result.stderr, result.stderr
    assert 'in destroy_node' in result.stderr, result.stderr
