"""
vehicle_node performance: real time at 1 kHz, and lockstep with /clock as fast as it goes.

Starts roughness_node and vehicle_node (hcm4, dt = 1 ms, publish_rate 1 kHz, footprint on) as
processes from the colcon install tree (as `ros2 run` would), then

1. real time, for ``--seconds`` (default 60) each, once with the node's defaults and once with
   its real-time tuning (tick_priority 10, cpu_dma_latency 0 us; a setting the machine refuses is
   a warning in /tmp/vload_bench_node.log), or once with the tuning flags given: the node's own
   diagnostics over the window (real-time factor, late ticks, wake-up latency, cost per step of
   integration / message building / publishing), the CPU time of its process from /proc (total
   and per thread) and the wrench rate received here (``--subscribe-all``: every load and body
   topic is matched here too, as a recorder would match them; each matched reliable writer costs
   the node more per publish); then, for ``--floor-seconds`` (default:
   as long), the machine's floor: ``_floor_ticker.py``, the tick thread's wake-up schedule and
   tuning with no ROS, spinning the node's measured cost per tick, and its late ticks;
2. lockstep: a fresh vehicle_node with use_sim_time; this script publishes /clock as fast as the
   node consumes it (the next clock value once the loads of the previous one arrived, or with a few
   clock messages in flight), with clock steps of 1 ms and 10 ms, and prints simulated seconds per
   wall second and the exact step count. A strict 1-ms ping-pong is bound by the DDS round trip
   between two Python processes (the lockstep rates: BENCHMARKS.md);
3. the publish path, in this process (``--publish-path-only``: only this): the cost of one
   publish of a WrenchStamped's CDR bytes through ``handle.publish_raw`` bare, inside
   ``with handle:`` (what the node does with ``fast_publish`` true), through
   ``Publisher.publish(bytes)`` and as a plain message (``fast_publish`` false), interleaved in
   rounds (best round of each), with the guard's cost per hcm4 tick (8 publishes).

``--model`` / ``--vehicle`` run another vehicle (e.g. ``--model articulated --vehicle
truck_5axle``: five axles, ten per-step topics), ``--track-width`` a road of two tracks,
``--cpu-goal`` the CPU share the goals line checks (25 % of one core for hcm4, the issue's 40 %
for the five-axle truck).

Run: `make bench` or `source env.sh && python bench/bench_node.py [--seconds 60]`.
Requires `make build` (install/). DDS stays local (env.sh: LOCALHOST, non-zero domain id).
"""
import argparse
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'test'))
sys.path.insert(0, HERE)

from _children import stop  # noqa: E402
from _machine import core_counts, cpu_model  # noqa: E402


def machine_line():
    total, usable = core_counts()
    return f'machine: {cpu_model()}, {total} cores ({usable} usable), load {os.getloadavg()}'


def lock_free_domain():
    """Return a DDS domain id no test session, bench or env.sh shell uses (locked till exit)."""
    from ros_helpers import lock_domain
    domain = lock_domain(1 + os.getpid() % 101, skip={1 + os.getuid() % 100})
    if domain is None:
        sys.exit('no free ROS_DOMAIN_ID in 1..101')
    return domain


def cpu_seconds(pid):
    """Return utime + stime of a process (s), from /proc."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


_children = []


def start(exe, args, env, log):
    proc = subprocess.Popen([exe, '--ros-args', *args], env=env, stdout=log, stderr=log,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    _children.append(proc)   # stopped in main's finally, whatever happens (no orphans)
    return proc


def thread_cpu_seconds(pid):
    """{thread name: utime + stime (s)} of every thread of a process (same names summed)."""
    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{tid}/comm') as f:
                name = f.read().strip()
            with open(f'/proc/{pid}/task/{tid}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        # FastDDS names its threads by role and port (dds.udp.7412): group them by role.
        name = '.'.join(p for p in name.split('.') if not p.isdigit())
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / os.sysconf(
            'SC_CLK_TCK')
    return out


def publish_path(node, calls=20000, rounds=7):
    """Print the wall time of one publish (us) per way of publishing, best of ``rounds``."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    from vload_ros.ros.fast_publish import publish_function

    pub = node.create_publisher(WrenchStamped, '/bench_publish_path/wrench', 10)
    msg = WrenchStamped()
    msg.header.frame_id = 'road'
    data = serialize_message(msg)
    raw = pub.handle.publish_raw
    guarded = publish_function(pub, True)
    ways = {'publish_raw, no guard': lambda: raw(data),
            'with handle: publish_raw (fast_publish)': lambda: guarded(data),
            'Publisher.publish(bytes)': lambda: pub.publish(data),
            'Publisher.publish(message) (plain)': lambda: pub.publish(msg)}
    best = dict.fromkeys(ways, float('inf'))
    for _ in range(rounds):
        for name, way in ways.items():
            t0 = time.perf_counter()
            for _ in range(calls):
                way()
            best[name] = min(best[name], (time.perf_counter() - t0) / calls * 1e6)
    node.destroy_publisher(pub)
    base = best['publish_raw, no guard']
    print(f'publish path: WrenchStamped, no subscriber, best of {rounds} rounds of {calls} '
          'calls (interleaved):')
    for name, us in best.items():
        print(f'  {name:42s} {us:6.2f} us per publish  ({us / base:4.2f} x no guard)')
    guard = best['with handle: publish_raw (fast_publish)'] - base
    print(f'  the guard: {guard:+.2f} us per publish, {8 * guard:+.1f} us per hcm4 tick '
          '(8 publishes: 4 loads, 3 body topics, footprint)')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--lockstep-steps', type=int, default=20000)
    ap.add_argument('--dds-profile', default=None,
                    help='another Fast DDS profile (default: config/fastdds_localhost.xml)')
    ap.add_argument('--qos-reliability', default=None, choices=('reliable', 'best_effort'),
                    help="vehicle_node's qos_reliability (this script's readers follow it)")
    ap.add_argument('--subscribe-all', action='store_true',
                    help='subscribe here to every load and body topic (as a recorder would), '
                         'not only to the front wrench')
    ap.add_argument('--floor-seconds', type=float, default=None,
                    help='length of the bare tick loop run after each real-time window, s '
                         '(default: --seconds; 0: none)')
    ap.add_argument('--tick-cpu', type=int, default=None,
                    help="vehicle_node's tick_cpu for the real-time run (-1: not pinned)")
    ap.add_argument('--tick-priority', type=int, default=None,
                    help="vehicle_node's tick_priority (SCHED_FIFO; 0: normal scheduling)")
    ap.add_argument('--cpu-dma-latency', type=int, default=None,
                    help="vehicle_node's cpu_dma_latency, us (-1: system default)")
    ap.add_argument('--publish-path-only', action='store_true',
                    help='measure only the cost of one publish, per way of publishing')
    ap.add_argument('--model', default='hcm4', help="vehicle_node's model (default hcm4)")
    ap.add_argument('--vehicle', default='', help="vehicle_node's preset (default: "
                    "the model's)")
    ap.add_argument('--track-width', type=float, default=0.0,
                    help="roughness_node's track_width, m (0: one track)")
    ap.add_argument('--cpu-goal', type=float, default=25.0,
                    help='CPU share of one core the goals line checks, %% (default 25)')
    args = ap.parse_args()
    from vload_ros.core.models import build_model
    from vload_ros.core.vehicles import vehicle_params
    wheels = build_model(args.model, vehicle_params(args.model, args.vehicle or None)).wheel_names
    floor_seconds = args.seconds if args.floor_seconds is None else args.floor_seconds
    custom = {k: v for k, v in (('tick_cpu', args.tick_cpu), ('tick_priority', args.tick_priority),
                                ('cpu_dma_latency', args.cpu_dma_latency)) if v is not None}
    # Not a tuning flag: with it the default and tuned runs still both run.
    qos_settings = ({'qos_reliability': args.qos_reliability} if args.qos_reliability else {})
    # Without tuning flags: the node's defaults, then its real-time tuning (docs/vehicle_node.md).
    configs = ([('custom', custom)] if custom else
               [('default', {}), ('tuned', {'tick_priority': 10, 'cpu_dma_latency': 0})])
    configs = [(label, dict(settings, **qos_settings)) for label, settings in configs]
    # Our own DDS graph: loopback only, and a domain id no other run on this machine uses now
    # (env.sh's per-user default would be shared with the user's other shells).
    from ros_helpers import confine_dds
    confine_dds(profile=args.dds_profile)
    print(f'DDS profile: {os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"]}')
    os.environ['ROS_DOMAIN_ID'] = str(lock_free_domain())

    import rclpy
    from ament_index_python.packages import get_package_prefix
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped, PointStamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState, PointCloud2

    from ros_helpers import ros_child_env

    print(machine_line())
    exe = os.path.join(get_package_prefix('vload_ros'), 'lib', 'vload_ros')
    env = ros_child_env()
    log = open('/tmp/vload_bench_node.log', 'wb')
    start(os.path.join(exe, 'roughness_node'),   # stopped in the finally below, like every child
          ['-p', 'length:=5000.0', '-p', 'road_class:=C',
           '-p', f'track_width:={args.track_width!r}'], env, log)
    common = ['-p', f'model:={args.model}', '-p', 'dt:=0.001', '-p', 'publish_rate:=1000.0',
              '-p', 'footprint.enabled:=true', '-p', 'end_of_road:=wrap',
              *(['-p', f'preset:={args.vehicle}'] if args.vehicle else [])]
    label = f'{args.model}' + (f' ({args.vehicle})' if args.vehicle else '')
    if args.track_width:
        label += f', two tracks {args.track_width:g} m apart'
    rclpy.init(args=[])
    node = rclpy.create_node('bench_node')
    # A best-effort writer matches only best-effort readers; a reliable one gets reliable readers
    # (as a recorder's, which take the offered QoS).
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT
                     if args.qos_reliability == 'best_effort' else ReliabilityPolicy.RELIABLE)
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    diags = []
    node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, reliable)

    vehicle = label

    def real_time_run(label, settings):
        ns = f'/rt_{label}'
        counts = {'front': 0}
        sub = node.create_subscription(
            WrenchStamped, f'{ns}/contact/{wheels[0]}/wrench',
            lambda m: counts.__setitem__('front', counts['front'] + 1), qos)
        extra_subs = []
        if args.subscribe_all:
            # Every other per-step and per-tick topic, matched like a rosbag2 recorder would be
            # (raw: this process does not pay for deserializing them).
            per_wheel = [(PointStamped, f'contact/{wheels[0]}/point')] + [
                (t, f'contact/{w}/{kind}') for w in wheels[1:]
                for t, kind in ((WrenchStamped, 'wrench'), (PointStamped, 'point'))]
            for msg_type, topic in (*per_wheel, (PointCloud2, 'contact/footprint'),
                                    (JointState, 'body/joint_states'),
                                    (AccelStamped, 'body/accel'), (Odometry, 'odom')):
                extra_subs.append(node.create_subscription(
                    msg_type, f'{ns}/{topic}', lambda _m: None, qos, raw=True))
        veh = start(os.path.join(exe, 'vehicle_node'),
                    ['-r', f'__ns:={ns}', '-r', 'road/profile:=/road/profile',
                     '-r', 'road/info:=/road/info',
                     *[a for k, v in settings.items() for a in ('-p', f'{k}:={v}')], *common],
                    env, log)
        t_end = time.monotonic() + 30
        while counts['front'] == 0 and time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.1)
        if counts['front'] == 0:
            sys.exit('no wrench from vehicle_node within 30 s; see /tmp/vload_bench_node.log')
        warm = time.monotonic() + 3.0
        while time.monotonic() < warm:
            rclpy.spin_once(node, timeout_sec=0.05)
        diags.clear()
        c0, w0, n0 = cpu_seconds(veh.pid), time.monotonic(), counts['front']
        threads0 = thread_cpu_seconds(veh.pid)
        t_end = w0 + args.seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
        c1, w1, n1 = cpu_seconds(veh.pid), time.monotonic(), counts['front']
        threads1 = thread_cpu_seconds(veh.pid)
        # Each status with its array's stamp: the system time at which the node counted them.
        mine = [dict([(kv.key, kv.value) for kv in s.values]
                     + [('stamp_ns', d.header.stamp.sec * 10**9 + d.header.stamp.nanosec)])
                for d in diags for s in d.status if s.name.startswith(f'{ns}/')]
        stop(veh, timeout_s=10.0)
        node.destroy_subscription(sub)
        for extra in extra_subs:
            node.destroy_subscription(extra)
        if len(mine) < 2:
            sys.exit('too few diagnostics received')
        first, last = mine[0], mine[-1]
        steps = int(last['steps']) - int(first['steps'])
        wall_diag = (last['stamp_ns'] - first['stamp_ns']) * 1e-9
        late = int(last['late_ticks']) - int(first['late_ticks'])
        rtf_values = [float(d['real_time_factor']) for d in mine[1:]]
        rtf = steps * 1e-3 / wall_diag
        cpu = 100.0 * (c1 - c0) / (w1 - w0)
        late_pct = 100.0 * late / max(steps, 1)
        shown = ', '.join(f'{k} {v}' for k, v in settings.items()) or 'node defaults'
        if args.subscribe_all:
            shown += '; every topic subscribed here'
        print(f'real time [{label}: {shown}], {vehicle}, dt 1 ms, 1 kHz, every topic (footprint '
              f'on), {w1 - w0:.1f} s:')
        print(f'  real-time factor (steps x dt / wall between the first and last diagnostics): '
              f'{rtf:.5f}  (per-second min {min(rtf_values):.4f})')
        print(f'  late ticks (started after their period): {late} of {steps} = {late_pct:.3f} %')
        reported = sum(float(d['cpu_percent_of_one_core']) for d in mine[1:]) / (len(mine) - 1)
        print(f'  CPU of vehicle_node (own process time, /proc): {cpu:.1f} % of one core; '
              f'node-reported mean {reported:.1f} %')
        per_thread = sorted(((threads1.get(k, 0.0) - threads0.get(k, 0.0), k) for k in threads1),
                            reverse=True)
        print('  CPU by thread (% of one core): ' + ', '.join(
            f'{name} {100.0 * sec / (w1 - w0):.1f}' for sec, name in per_thread if sec > 0))
        for q in ('p50', 'p99', 'max'):
            vals = sorted(float(d[f'tick_wake_latency_us_{q}']) for d in mine[1:])
            print(f'  tick wake-up latency {q} per second, us: median {vals[len(vals) // 2]:.1f}, '
                  f'worst {vals[-1]:.1f}')
        print(f'  wrenches received here: {(n1 - n0) / (w1 - w0):.1f} /s per tyre')
        tick_us = 0.0
        for key in ('integration', 'messages', 'publishing'):
            vals = [float(d[f'cost_{key}_us_per_step']) for d in mine[1:]]
            tick_us += sum(vals) / len(vals)
            print(f'  cost {key:>11}: {sum(vals) / len(vals):7.2f} us per step (wall time in '
                  f'the tick)')
        print(f'  goals: RTF >= 0.999 {"yes" if rtf >= 0.999 else "NO"}, late <= 0.1 % '
              f'{"yes" if late_pct <= 0.1 else "NO"}, CPU <= {args.cpu_goal:g} % '
              f'{"yes" if cpu <= args.cpu_goal else "NO"}')
        if floor_seconds > 0:
            floor_run(settings, tick_us)

    def floor_run(settings, tick_us):
        # The same wake-up schedule and tuning with no node: what the machine itself misses.
        out = subprocess.run(
            [sys.executable, os.path.join(HERE, '_floor_ticker.py'), str(floor_seconds),
             f'{tick_us:.1f}', str(settings.get('tick_priority', 0)),
             str(settings.get('cpu_dma_latency', -1))],
            capture_output=True, text=True, check=True).stdout.split()
        ticks, late, cpu = int(out[1]), int(out[3]), float(out[5])
        print("  floor: a bare tick loop (no ROS, same grid and tuning, spinning the node's "
              f'{tick_us:.0f} us per tick), {floor_seconds:.0f} s: late {late} of {ticks} = '
              f'{100.0 * late / ticks:.3f} %, CPU {cpu:.1f} %')

    try:
        publish_path(node)
        if args.publish_path_only:
            return
        # ---- real time
        for label, settings in configs:
            real_time_run(label, settings)

        # ---- lockstep
        got = {'n': 0, 'last': 0}

        def on_body(m):
            # body/joint_states comes once per tick, stamped with the last step integrated: the
            # handshake that the node consumed a clock value (the loads of every step are
            # published on contact/*; counting them here would measure this script instead).
            got['last'] = m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
        node.create_subscription(JointState, '/ls/body/joint_states', on_body, reliable)
        clock = node.create_publisher(Clock, '/clock', 10)
        veh = start(os.path.join(exe, 'vehicle_node'),
                    ['-r', '__ns:=/ls', '-r', 'road/profile:=/road/profile',
                     '-r', 'road/info:=/road/info', '-p', 'use_sim_time:=true', *common], env,
                    log)
        t_clock = [10 ** 9]

        def advance(step_ns):
            t_clock[0] += step_ns
            t = t_clock[0]
            clock.publish(Clock(clock=Time(sec=t // 10 ** 9, nanosec=t % 10 ** 9)))

        t_end = time.monotonic() + 30
        while got['last'] == 0 and time.monotonic() < t_end:
            advance(10 ** 6)
            rclpy.spin_once(node, timeout_sec=0.01)
        if got['last'] == 0:
            sys.exit('no lockstep joint_states within 30 s')
        got['t0'] = got['last']
        t_clock[0] = got['last']
        print('lockstep with /clock (use_sim_time), driven as fast as the node consumes it:')
        for clock_ms, window in ((1, 1), (1, 16), (10, 1), (10, 4)):
            # `window` clock messages may be ahead of the loads received (1 = strict ping-pong).
            step_ns = clock_ms * 10 ** 6
            n_msgs = max(args.lockstep_steps // clock_ms, 1)
            n0 = (got['last'] - got['t0']) // 10 ** 6
            w0, c0 = time.monotonic(), cpu_seconds(veh.pid)
            sent = 0
            while sent < n_msgs or got['last'] < t_clock[0]:
                while sent < n_msgs and (t_clock[0] - got['last']) < window * step_ns:
                    advance(step_ns)
                    sent += 1
                rclpy.spin_once(node, timeout_sec=1.0)
            w1, c1 = time.monotonic(), cpu_seconds(veh.pid)
            steps = (got['last'] - got['t0']) // 10 ** 6 - n0
            expected = n_msgs * clock_ms
            print(f'  clock step {clock_ms:2d} ms, {window:2d} in flight: {steps} steps '
                  f'(expected {expected}), {steps * 1e-3 / (w1 - w0):5.1f} x real time, '
                  f'vehicle_node CPU {100.0 * (c1 - c0) / (w1 - w0):.0f} % of one core')
        stop(veh, timeout_s=10.0)
    finally:
        for proc in _children:
            stop(proc, timeout_s=10.0)
        node.destroy_node()
        rclpy.try_shutdown()
        log.close()


if __name__ == '__main__':
    main()
