"""
Test session set-up: DDS confinement, ament index, source-tree imports, shared fixtures.

Runs before any test module imports rclpy, because rcl reads the discovery variables when a
context is initialised and child processes inherit ``os.environ``:

- every socket on loopback, as ``env.sh`` sets it: the Fast DDS profile
  ``config/fastdds_localhost.xml`` (``FASTRTPS_DEFAULT_PROFILES_FILE``,
  ``SKIP_DEFAULT_XML_FILE=1``) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` (a wider
  range and ``VLOAD_DDS_NETWORK`` are overridden), ``ROS_STATIC_PEERS`` and
  ``ROS_DISCOVERY_SERVER`` removed;
- ``ROS_DOMAIN_ID`` non-zero: kept if set (``make test`` sets a random one in 1..101), else
  derived from the pid.  The id is locked (``flock`` on a file in the temp dir) for the session so
  that two concurrent test sessions on this machine never share a domain: if another session holds
  it, the next free id is taken;
- ``AMENT_PREFIX_PATH`` gets the venv prefix (``sys.prefix``) when the PyPI ROS wheels live there:
  the wheels never set it and the ament index would miss the message packages;
- the repository root goes first on ``sys.path`` so ``vload_ros`` is the source tree under test.
"""
import os
import sys

TEST_DIR = os.path.dirname(os.path.abspath(__file__))
REPO_ROOT = os.path.dirname(TEST_DIR)
if sys.path[:1] != [REPO_ROOT]:
    sys.path.insert(0, REPO_ROOT)
if TEST_DIR not in sys.path:
    sys.path.insert(1, TEST_DIR)

from _procs import DDS_PROFILE  # noqa: E402
from ros_helpers import confine_dds, DOMAIN_MAX, DOMAIN_MIN, lock_domain  # noqa: E402


def _confine_dds():
    confine_dds()
    try:
        wanted = int(os.environ.get('ROS_DOMAIN_ID', ''))
    except ValueError:
        wanted = 0
    if not DOMAIN_MIN <= wanted <= DOMAIN_MAX:
        wanted = DOMAIN_MIN + os.getpid() % (DOMAIN_MAX - DOMAIN_MIN + 1)
    # All ids held: share rather than fail (still local-only).
    os.environ['ROS_DOMAIN_ID'] = str(lock_domain(wanted) or wanted)


def _fix_ament_prefix_path():
    if not os.path.isdir(os.path.join(sys.prefix, 'share', 'ament_index')):
        return  # system ROS: /opt/ros/jazzy/setup.bash set AMENT_PREFIX_PATH already
    parts = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in parts:
        os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(parts + [sys.prefix])


_confine_dds()
_fix_ament_prefix_path()
assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == DDS_PROFILE
assert int(os.environ['ROS_DOMAIN_ID']) != 0

# Shared fixtures (pytest registers fixtures imported into a conftest).
from ros_helpers import make_node, ros_context, ros_executor  # noqa: E402,F401


def pytest_configure(config):
    """Register the markers: process tests, and the lint gates as ROS 2 packages mark them."""
    config.addinivalue_line(
        'markers', 'process: runs the installed nodes or the ros2 CLI as processes (slow); '
        "deselect with -m 'not process'")
    config.addinivalue_line('markers', 'linter: a lint gate (select with -m linter)')
    for tool in ('flake8', 'pep257', 'xmllint'):
        config.addinivalue_line('markers', f'{tool}: the {tool} lint gate')


def pytest_report_header(config):
    """Show the DDS confinement of this session in pytest's header."""
    return ('DDS: ROS_DOMAIN_ID={} ROS_AUTOMATIC_DISCOVERY_RANGE={} profile {} '
            'VLOAD_REQUIRE_ROS={}').format(
        os.environ['ROS_DOMAIN_ID'], os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'],
        os.path.relpath(DDS_PROFILE, REPO_ROOT), os.environ.get('VLOAD_REQUIRE_ROS', '0'))
