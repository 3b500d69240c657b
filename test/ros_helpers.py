"""
Launch-free rclpy test helpers: own Context, executor, bounded spinning, node processes.

Modelled on rclpy's own test/test_node.py: every test gets a fresh ``rclpy.context.Context``
initialised with ``args=[]`` (so pytest's ``sys.argv`` is never parsed as ROS arguments) and shut
down with ``rclpy.try_shutdown(context=...)``; nodes are created with ``context=`` and spun by a
``SingleThreadedExecutor(context=...)``.  Waiting is always ``spin_until`` (spin_once with a small
timeout until a predicate holds), never ``time.sleep``.

Jazzy's rclpy (7.1.x) has no ``with rclpy.init():`` context manager, hence the explicit fixtures.
The fixtures are re-exported by ``conftest.py``; test modules that need rclpy at import time call
``import_rclpy()`` first.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

#: Set by ``make test`` / ``.ci/run``: ROS must be there, so its absence fails instead of skipping.
REQUIRE_ROS = os.environ.get('VLOAD_REQUIRE_ROS') == '1'


#: Deadline (s) of a wait for something that must come: only a failure reaches it, so it may be
#: generous enough for a machine at load 10 on two cores.
LOADED_S = 60.0

#: The loopback-only Fast DDS profile of the source tree (the one env.sh selects).
DDS_PROFILE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                           'config', 'fastdds_localhost.xml')

#: DDS domain ids whose RTPS ports never collide with the ephemeral port range.
DOMAIN_MIN, DOMAIN_MAX = 1, 101
_domain_locks = []  # open files holding the flocks for the life of this process


def confine_dds(environ=os.environ, profile=None):
    """
    Keep DDS on this machine as env.sh does: the loopback profile, range SYSTEM_DEFAULT.

    A wider range, ``VLOAD_DDS_NETWORK``, static peers and a discovery server are removed. The
    LOCALHOST range is not used: with it, rmw_fastrtps adds a UDP transport on every interface.
    ``profile``: another Fast DDS profile instead of ``DDS_PROFILE`` (a bench's A/B run).
    """
    profile = os.path.abspath(profile) if profile else DDS_PROFILE
    assert os.path.isfile(profile), profile
    environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile
    environ['SKIP_DEFAULT_XML_FILE'] = '1'
    environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    for name in ('VLOAD_DDS_NETWORK', 'ROS_STATIC_PEERS', 'ROS_DISCOVERY_SERVER'):
        environ.pop(name, None)


def lock_domain(preferred, skip=()):
    """
    Lock and return the first free domain id in 1..101 from ``preferred`` (None if none).

    The lock (``flock`` on ``$TMPDIR/vload_ros-dds-domain-<id>.lock``, held until the process
    exits) is shared by test sessions, benchmarks and the soak, so concurrent runs never share a
    DDS graph. ``skip``: ids not to take (e.g. env.sh's per-user default, used unlocked).
    """
    import fcntl
    import tempfile
    span = DOMAIN_MAX - DOMAIN_MIN + 1
    for k in range(span):
        domain = DOMAIN_MIN + (preferred - DOMAIN_MIN + k) % span
        if domain in skip:
            continue
        f = open(os.path.join(tempfile.gettempdir(), f'vload_ros-dds-domain-{domain}.lock'), 'a')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _domain_locks.append(f)
        return domain
    return None


def ros_unavailable(reason):
    """Skip (or, under ``VLOAD_REQUIRE_ROS=1``, fail) because a ROS piece is genuinely missing."""
    if REQUIRE_ROS:
        pytest.fail('VLOAD_REQUIRE_ROS=1 but ' + reason, pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def import_rclpy():
    """Return the ``rclpy`` module, or skip the calling test/module if it cannot be imported."""
    try:
        import rclpy
        import rclpy.context  # noqa: F401
        import rclpy.executors  # noqa: F401
    except ImportError as exc:  # only a genuinely missing rclpy skips; other errors propagate
        ros_unavailable('rclpy is not importable ({}): run the tests via `make test`'.format(exc))
    return rclpy


@pytest.fixture
def ros_context():
    """Yield a fresh initialised ``rclpy.context.Context``; shut down after the test."""
    rclpy = import_rclpy()
    context = rclpy.context.Context()
    rclpy.init(args=[], context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_executor(ros_context):
    """Yield a ``SingleThreadedExecutor`` bound to ``ros_context``."""
    rclpy = import_rclpy()
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    try:
        yield executor
    finally:
        executor.shutdown(timeout_sec=1.0)


@pytest.fixture
def make_node(ros_context, ros_executor):
    """
    Return a factory creating nodes in ``ros_context`` (call it with a class or a name).

    ``cls_or_name`` is a ``Node`` subclass (constructed with ``context=ros_context`` and the
    keyword arguments) or a plain node name (an ``rclpy.node.Node``).  Each node is added to
    ``ros_executor`` and destroyed after the test.
    """
    import_rclpy()
    from rclpy.node import Node

    nodes = []

    def factory(cls_or_name, **kwargs):
        kwargs.setdefault('context', ros_context)
        if isinstance(cls_or_name, str):
            node = Node(cls_or_name, **kwargs)
        else:
            node = cls_or_name(**kwargs)
        nodes.append(node)
        ros_executor.add_node(node)
        return node

    yield factory
    for node in reversed(nodes):
        ros_executor.remove_node(node)
        node.destroy_node()


def spin_until(executor, predicate, timeout_s=5.0, spin_period_s=0.05):
    """
    Spin ``executor`` until ``predicate()`` is true or ``timeout_s`` (s) elapsed.

    Each ``spin_once`` waits at most ``spin_period_s`` (s) for work, so an idle graph costs no
    busy loop and the predicate is re-checked at least that often.  Returns the final value of
    ``predicate()`` (``bool``), so tests write ``assert spin_until(...)``.
    """
    deadline = time.monotonic() + timeout_s
    while not predicate():
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return bool(predicate())
        executor.spin_once(timeout_sec=min(spin_period_s, remaining))
    return True


def ros_child_env(extra_prefixes=(), extra_pythonpath=()):
    """
    Return an environment for child ROS processes (``ros2 run``-like, no ``launch``).

    Children get this session's DDS confinement (conftest.py: loopback profile, same domain), an
    ``AMENT_PREFIX_PATH`` with ``extra_prefixes`` first and the venv prefix (``sys.prefix``) last,
    ``PYTHONPATH`` with ``extra_pythonpath`` first, and ``LD_LIBRARY_PATH`` with the wheels'
    libraries (the ``.pth`` hook only helps Python children).
    """
    env = dict(os.environ)
    prefixes = [str(p) for p in extra_prefixes]
    prefixes += [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(dict.fromkeys(prefixes))
    paths = [str(p) for p in extra_pythonpath]
    paths += [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p]
    env['PYTHONPATH'] = os.pathsep.join(dict.fromkeys(paths))
    env['LD_LIBRARY_PATH'] = os.pathsep.join(dict.fromkeys(
        [p for p in env.get('LD_LIBRARY_PATH', '').split(os.pathsep) if p] + wheel_library_dirs()))
    env.pop('ROS_STATIC_PEERS', None)
    env.pop('ROS_DISCOVERY_SERVER', None)
    assert int(env['ROS_DOMAIN_ID']) != 0, 'conftest.py sets a non-zero ROS_DOMAIN_ID'
    # Unbuffered so a failing child's log is complete when the test reports it.
    env['PYTHONUNBUFFERED'] = '1'
    return env


def wheel_library_dirs():
    """Return the shared-library directories of the PyPI ROS wheels in this venv (may be [])."""
    site = os.path.join(sys.prefix, 'lib', 'python{}.{}'.format(*sys.version_info[:2]),
                        'site-packages')
    dirs = [os.path.join(sys.prefix, 'lib')]
    if os.path.isdir(site):
        dirs += sorted(os.path.join(site, d) for d in os.listdir(site)
                       if d.startswith('ros_') and d.endswith('.libs'))
    return [d for d in dirs if os.path.isdir(d)]


class NodeProcess:
    """
    A node executable run as a child process in its own process group (like ``ros2 run``).

    Output goes to a log file (``.log_text()`` for assertion messages).  ``stop()`` sends SIGINT
    to the group (rclpy's clean shutdown path), then SIGTERM/SIGKILL after ``grace_s`` (s).
    """

    def __init__(self, argv, env, log_path):
        """Start ``argv`` with ``env``; stdout and stderr go to ``log_path``."""
        self.argv = [str(a) for a in argv]
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        self.proc = subprocess.Popen(self.argv, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True)

    def log_text(self):
        """Return what the process wrote so far."""
        self._log.flush()
        with open(self.log_path, 'rb') as f:
            return f.read().decode('utf-8', 'replace')

    def stop(self, grace_s=5.0):
        """Stop the process group; return the exit code."""
        steps = ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0))
        for sig, wait_s in steps:
            if self.proc.poll() is not None:
                break
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
        self._log.close()
        return self.proc.wait()
