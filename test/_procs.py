"""
Helpers of the process tests: installed executables, sockets, signal readiness, waiting.

Waiting is always on a condition (a log line, a message, a process state), polled every
``period`` seconds up to a deadline sized for a loaded two-core machine.
"""
import ipaddress
import os
import re
import shutil
import socket
import subprocess
import time

import pytest
from ros_helpers import DDS_PROFILE, ros_unavailable  # noqa: F401 (tests import it from here)

#: A node's first message takes about 1 s on a quiet machine and far longer at load 10.
START_TIMEOUT_S = 180.0
#: A node stops within ~1 s on a quiet machine; more at load 10.
STOP_TIMEOUT_S = 60.0
PACKAGE = 'vload_ros'
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Wheels of the real Jazzy ros2cli/launch/launch_ros; `make test` installs them into the venv.
SHARED_CLI = os.path.normpath(os.path.join(REPO_ROOT, '..', 'shared', 'ros2-jazzy-cli'))
#: Discovery time (s) the ros2 CLI waits for without a daemon; it is retried if too short.
CLI_SPIN_S = '2'


def ros2_command():
    """Return the ``ros2`` executable; skip when there is none and none to install."""
    path = shutil.which('ros2')
    if path:
        return path
    if os.path.isdir(SHARED_CLI):
        pytest.fail(f'{SHARED_CLI} is there but no `ros2` is on PATH: run the tests via '
                    '`make test` (it installs the CLI into the venv)', pytrace=False)
    pytest.skip(f'no ros2 CLI: neither {SHARED_CLI} nor a `ros2` command on PATH')


def ros2(*args, env, timeout_s=120.0, retry_for_s=START_TIMEOUT_S):
    """Run ``ros2 ARGS``; retry while it does not find the node yet. Return the result."""
    deadline = time.monotonic() + retry_for_s
    while True:
        result = subprocess.run([ros2_command(), *args], env=env, capture_output=True,
                                text=True, timeout=timeout_s, stdin=subprocess.DEVNULL)
        if 'Node not found' not in result.stdout + result.stderr \
                or time.monotonic() >= deadline:
            return result


def executable(name):
    """Path of an installed executable of the package (as ``ros2 run`` finds it)."""
    try:
        from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    except ImportError as exc:
        ros_unavailable(f'ament_index_python is not importable ({exc})')
    try:
        prefix = get_package_prefix(PACKAGE)
    except PackageNotFoundError:
        ros_unavailable('vload_ros is not in the ament index: run the tests via `make test`')
    path = os.path.join(prefix, 'lib', PACKAGE, name)
    assert os.access(path, os.X_OK), path
    return path


def share_dir():
    """``share/vload_ros`` of the installed package."""
    return os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        executable('vehicle_node')))), 'share', PACKAGE)


def wait_for(predicate, timeout_s=START_TIMEOUT_S, period_s=0.1):
    """Poll ``predicate()`` until true or ``timeout_s`` (s) elapsed; return its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(period_s)


def _socket_inodes(pid):
    inodes = set()
    fd_dir = f'/proc/{pid}/fd'
    for fd in os.listdir(fd_dir):
        try:
            link = os.readlink(os.path.join(fd_dir, fd))
        except OSError:
            continue
        if link.startswith('socket:['):
            inodes.add(link[len('socket:['):-1])
    return inodes


def _address(hex_address, ipv6):
    host, port = hex_address.split(':')
    raw = bytes.fromhex(host)
    if ipv6:
        raw = b''.join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
        return socket.inet_ntop(socket.AF_INET6, raw), int(port, 16)
    return socket.inet_ntop(socket.AF_INET, raw[::-1]), int(port, 16)


def inet_sockets(pid):
    """
    ``[(table, local address, port)]`` of the IP sockets process ``pid`` holds.

    The tables of ``/proc/<pid>/net`` (its network namespace) matched with the socket inodes
    of ``/proc/<pid>/fd``: udp, udp6, tcp, tcp6, raw, raw6.
    """
    inodes = _socket_inodes(pid)
    found = []
    for table in ('udp', 'udp6', 'tcp', 'tcp6', 'raw', 'raw6'):
        try:
            with open(f'/proc/{pid}/net/{table}') as f:
                rows = f.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[9] in inodes:
                found.append((table, *_address(fields[1], table.endswith('6'))))
    return found


def off_loopback(sockets):
    """Return the sockets not bound to an address in 127.0.0.0/8."""
    loopback = ipaddress.ip_network('127.0.0.0/8')
    return [s for s in sockets if ipaddress.ip_address(s[1]) not in loopback]


def catches(pid, signum):
    """Whether process ``pid`` has a handler for ``signum`` (``SigCgt`` of /proc/<pid>/status)."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('SigCgt:'):
                    return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    except OSError:
        pass
    return False


def log_of(node):
    """Return what a ``ros_helpers.NodeProcess`` wrote, also after ``stop()`` closed its log."""
    with open(node.log_path, 'rb') as f:
        return f.read().decode('utf-8', 'replace')


#: A row of load_monitor's table with samples: ``  front   641   8410.42 ...`` (under launch
#: prefixed by ``[load_monitor-3]``).
_MONITOR_ROW = re.compile(r'^(?:\[load_monitor-\d+\])?\s+\w+\s+[1-9]\d*\s+-?\d+\.\d+\s', re.M)


def monitor_saw_loads(text):
    """Tell whether load_monitor's output holds a table row with at least one sample."""
    return bool(_MONITOR_ROW.search(text))


def python_errors(text):
    """Return an assertion message if ``text`` holds a Python traceback, else ''."""
    for marker in ('Traceback', 'Exception ignored', 'KeyboardInterrupt', 'RuntimeError',
                   'Unable to convert'):
        if marker in text:
            return f'{marker!r} in the output:\n{text[-3000:]}'
    return ''
