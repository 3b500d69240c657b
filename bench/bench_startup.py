"""
Start-up times against ``python3 -c "import numpy"``, measured in one run.

Wall time, from process start (median of ``--repeat`` runs, interleaved with the baseline so
that a change in the machine's load hits both alike):

- ``vload-sim --help`` (target: within 2x the baseline);
- a 60 s hcm4 run on an ISO 8608 class C road (15 m/s, 900 m of the 1000 m road), with no
  output (the summary), with ``--out loads.npz`` and with ``--out loads.csv`` (target: within
  3x);
- roughness_node: process start to its first ``road/profile`` received here;
- vehicle_node: process start to its first ``contact/front/wrench`` received here, with a
  roughness_node already running (target of issue 13: within 2 s);
- traffic_node (its default traffic): process start to its first ``contact/loads`` received
  here, with a roughness_node already running (target: within 2 s);
- vehicle_node alone: process start to its "waiting for road/profile" line (imports and node
  construction, no DDS discovery in it).

The executables come from the colcon install tree (as ``ros2 run`` starts them). Run: ``make
build && source env.sh && python bench/bench_startup.py [--repeat 5]``.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'test'))
sys.path.insert(0, HERE)

from _children import stop  # noqa: E402
from _machine import core_counts, cpu_model  # noqa: E402

SIM_60 = ['--model', 'hcm4', '--road', 'iso8608:class=C,seed=1', '--speed', '15',
          '--duration', '60', '--start-x', '5', '--quiet']


def wall(argv, env):
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def first_message(node, executor, msg_type, topic, qos, argv, env, timeout_s=120.0):
    """Start ``argv``; return seconds from its start to the first ``topic`` message here."""
    got = []
    sub = node.create_subscription(msg_type, topic, lambda m: got.append(time.perf_counter()),
                                   qos)
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        while not got and time.perf_counter() - t0 < timeout_s:
            executor.spin_once(timeout_sec=0.01)
    finally:
        node.destroy_subscription(sub)
    return (got[0] - t0 if got else float('nan')), proc


def first_line(argv, env, text, timeout_s=120.0):
    """Start ``argv``; return seconds from its start to a line of its output holding ``text``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, text=True)
    try:
        for line in proc.stdout:
            if text in line:
                return time.perf_counter() - t0
            if time.perf_counter() - t0 > timeout_s:
                break
        return float('nan')
    finally:
        stop(proc)
        proc.stdout.close()


def cli_times(args, env, exe, tmp):
    sim = os.path.join(exe, 'vload-sim')
    cases = {
        'baseline: python3 -c "import numpy"': [sys.executable, '-c', 'import numpy'],
        'vload-sim --help': [sim, '--help'],
        'vload-sim 60 s hcm4, summary': [sim, *SIM_60],
        'vload-sim 60 s hcm4, --out NPZ': [sim, *SIM_60, '--out', os.path.join(tmp, 'l.npz')],
        'vload-sim 60 s hcm4, --out CSV': [sim, *SIM_60, '--out', os.path.join(tmp, 'l.csv')],
    }
    times = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, argv in cases.items():
            times[name].append(wall(argv, env))
    return {name: statistics.median(v) for name, v in times.items()}


def node_times(args, env, exe):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import PointCloud2
    latched = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init(args=[])
    node = rclpy.create_node('bench_startup')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    times = {'road': [], 'vehicle': [], 'traffic': []}
    followers = (('vehicle', WrenchStamped, '/contact/front/wrench', 'vehicle_node'),
                 ('traffic', PointCloud2, '/contact/loads', 'traffic_node'))
    try:
        for _ in range(args.node_repeat):
            t, road = first_message(node, executor, PointCloud2, '/road/profile', latched,
                                    [os.path.join(exe, 'roughness_node')], env)
            times['road'].append(t)
            try:
                for key, msg_type, topic, name in followers:
                    t, proc = first_message(node, executor, msg_type, topic, reliable,
                                            [os.path.join(exe, name)], env)
                    times[key].append(t)
                    stop(proc)
            finally:
                stop(road)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return {key: (statistics.median(v), max(v)) for key, v in times.items()}


def main():
    from ros_helpers import confine_dds, lock_domain, ros_child_env
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--repeat', type=int, default=5, help='runs of each CLI case')
    ap.add_argument('--node-repeat', type=int, default=3, help='starts of each node')
    ap.add_argument('--dds-profile', default=None,
                    help='another Fast DDS profile for this run (default: config/'
                         'fastdds_localhost.xml, as env.sh sets it)')
    args = ap.parse_args()
    confine_dds(profile=args.dds_profile)    # loopback only, as env.sh sets it
    domain = lock_domain(1 + os.getpid() % 101, skip={1 + os.getuid() % 100})
    if domain is None:
        sys.exit('no free ROS_DOMAIN_ID in 1..101')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    from ament_index_python.packages import get_package_prefix
    exe = os.path.join(get_package_prefix('vload_ros'), 'lib', 'vload_ros')
    env = ros_child_env()
    total, usable = core_counts()
    print(f'machine: {cpu_model()}, {total} cores ({usable} usable), load average '
          f'{os.getloadavg()[0]:.1f} at the start; medians of {args.repeat} (CLIs) and '
          f'{args.node_repeat} (nodes) runs; DDS profile '
          f'{os.path.basename(os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"])}')
    with tempfile.TemporaryDirectory() as tmp:
        cli = cli_times(args, env, exe, tmp)
    base = cli['baseline: python3 -c "import numpy"']
    for name, t in cli.items():
        print(f'  {name:48} {t:6.2f} s  {t / base:5.1f} x baseline')
    alone = statistics.median(first_line([os.path.join(exe, 'vehicle_node')], env,
                                         'waiting for road/profile')
                              for _ in range(args.node_repeat))
    print(f'  {"vehicle_node: constructed (no road)":48} {alone:6.2f} s  {alone / base:5.1f} x '
          'baseline')
    nodes = node_times(args, env, exe)
    for key, label in (('road', 'roughness_node: first road/profile'),
                       ('vehicle', 'vehicle_node: first wrench (road running)'),
                       ('traffic', 'traffic_node: first contact/loads (road running)')):
        t, worst = nodes[key]
        print(f'  {label:48} {t:6.2f} s  {t / base:5.1f} x baseline   max {worst:.2f} s, '
              f'goal 2 s: {"yes" if t <= 2.0 else "NO"}')
    print(f'load average {os.getloadavg()[0]:.1f} at the end')
    return 0


if __name__ == '__main__':
    sys.exit(main())
