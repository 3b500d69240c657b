"""
Soak test of vehicle_node: an hour of simulated time at dt = 1 ms, in lockstep with /clock.

Not a unit test (neither ``make test`` nor ``make bench`` runs it): ``make soak`` or
``source env.sh && python bench/soak/soak_vehicle_node.py [--sim-seconds 3600]``.

It starts ``roughness_node`` (an ISO 8608 class C road, periodic, ``--road-length`` m) and
``vehicle_node`` (hcm4, ``use_sim_time:=true``, ``end_of_road:=wrap``) as processes from the
install tree, exactly as ``ros2 run`` resolves them
(``get_package_prefix('vload_ros')/lib/vload_ros/<exe>``), in a DDS domain of their own (the
locked id of ``bench/bench_node.py``), and drives the vehicle by publishing ``/clock`` in
``--clock-step-ms`` steps with up to ``--in-flight`` clock messages ahead of the node.  The
handshake is the node's ``body/joint_states``, published once per tick and stamped with the last
step integrated.  A clock message that gets no answer for a second is published again (the
node's /clock subscription may drop one; republishing a time is harmless, it runs no step).

Checks (exit status 1 if any fails; every figure is printed):

- exact step count: the last joint_states stamp is the start + N dt, and the node's own
  ``steps`` diagnostic is N, with ``skipped_steps`` and ``clock_resets`` 0;
- nothing wrong in the logs of both nodes (no Traceback, exception, ERROR or FATAL line);
- no growing latency: the clock -> joint_states round trip, per simulated minute (p50, p99,
  max), the last minute's median within 1.5x the first minute's (+0.2 ms);
- resident memory of vehicle_node (VmRSS, /proc/<pid>/status) grows by less than 5 MB from the
  end of simulated minute 1 to the end (from half-way for runs shorter than 2 minutes).
"""
import argparse
import os
import re
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, 'bench'))
sys.path.insert(0, os.path.join(ROOT, 'test'))

from bench_node import cpu_seconds, lock_free_domain, start, stop  # noqa: E402

NS = 1_000_000_000
MS = 1_000_000
BAD_LOG = re.compile(r'Traceback|Exception|exception|\bERROR\b|\bFATAL\b|\[ERROR\]|\[FATAL\]')


def rss_kb(pid):
    """Return the resident memory (VmRSS) of ``pid`` in kB (0 if gone)."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def percentile(values, q):
    """Return the q-quantile (0..1) of ``values`` (nearest rank)."""
    s = sorted(values)
    return s[min(len(s) - 1, max(0, int(round(q * (len(s) - 1)))))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--sim-seconds', type=float, default=3600.0,
                    help='simulated time to run, s (default 3600)')
    ap.add_argument('--dt', type=float, default=0.001, help='integration step, s (1 ms)')
    ap.add_argument('--clock-step-ms', type=int, default=10, help='/clock step, ms (10)')
    ap.add_argument('--in-flight', type=int, default=4,
                    help='clock messages ahead of the last answer (4)')
    ap.add_argument('--road-length', type=float, default=10000.0, help='road length, m')
    ap.add_argument('--speed', type=float, default=20.0, help='vehicle speed, m/s')
    ap.add_argument('--report-every', type=float, default=60.0,
                    help='report period, simulated s (60)')
    ap.add_argument('--log', default='/tmp/vload_soak', help='node log file prefix')
    args = ap.parse_args()
    step_ns = args.clock_step_ms * MS
    dt_ns = round(args.dt * NS)
    if step_ns % dt_ns:
        sys.exit('--clock-step-ms must be a whole number of --dt')
    n_clock = int(round(args.sim_seconds * NS / step_ns))
    n_steps = n_clock * step_ns // dt_ns

    # Our own DDS graph: loopback only, a domain id no test session or benchmark holds.
    from ros_helpers import confine_dds
    confine_dds()
    os.environ['ROS_DOMAIN_ID'] = str(lock_free_domain())

    import rclpy
    from ament_index_python.packages import get_package_prefix
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from ros_helpers import ros_child_env

    exe = os.path.join(get_package_prefix('vload_ros'), 'lib', 'vload_ros')
    env = ros_child_env()
    print(f'soak: vehicle_node from {exe}, ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, '
          f'{args.sim_seconds:g} s simulated at dt {args.dt * 1e3:g} ms = {n_steps} steps, '
          f'/clock steps of {args.clock_step_ms} ms, {args.in_flight} in flight, hcm4 at '
          f'{args.speed:g} m/s on a {args.road_length:g} m periodic ISO 8608 C road (wrap)')
    logs = {name: f'{args.log}_{name}.log' for name in ('roughness_node', 'vehicle_node')}
    files = {name: open(path, 'wb') for name, path in logs.items()}
    road = start(os.path.join(exe, 'roughness_node'),
                 ['-p', f'length:={args.road_length!r}', '-p', 'road_class:=C', '-p', 'seed:=1'],
                 env, files['roughness_node'])
    veh = start(os.path.join(exe, 'vehicle_node'),
                ['-p', 'use_sim_time:=true', '-p', 'model:=hcm4', '-p', f'dt:={args.dt!r}',
                 '-p', f'speed:={args.speed!r}', '-p', 'end_of_road:=wrap',
                 '-p', 'start_x:=5.0'], env, files['vehicle_node'])

    rclpy.init(args=[])
    node = rclpy.create_node('soak_driver')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    state = {'last': 0}
    pending = []            # [clock value ns, wall time sent] awaiting an answer, in order
    latencies = []          # round trips (s) of the current report period
    diags = []

    def on_joints(msg):
        t = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        state['last'] = max(state['last'], t)
        now = time.perf_counter()
        while pending and pending[0][0] <= t:
            latencies.append(now - pending.pop(0)[1])

    def on_diag(msg):
        for s in msg.status:
            if s.name.endswith('vehicle_node: vehicle'):
                diags.append({kv.key: kv.value for kv in s.values})

    node.create_subscription(JointState, 'body/joint_states', on_joints, qos)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos)
    clock_pub = node.create_publisher(Clock, '/clock', 10)
    clock = [NS]

    def publish(t_ns, track=True):
        clock_pub.publish(Clock(clock=Time(sec=t_ns // NS, nanosec=t_ns % NS)))
        if track:
            pending.append([t_ns, time.perf_counter()])

    failures = []
    try:
        # Start: 1 ms clock steps until the node (with its road) answers; that stamp is t0.
        deadline = time.monotonic() + 60
        while state['last'] == 0 and time.monotonic() < deadline:
            clock[0] += dt_ns
            publish(clock[0], track=False)
            executor.spin_once(timeout_sec=0.02)
        if state['last'] == 0:
            sys.exit(f'no answer from vehicle_node within 60 s; see {logs["vehicle_node"]}')
        t0 = state['last']
        clock[0] = t0
        pending.clear()
        latencies.clear()
        print(f'started at clock {t0 / NS:.3f} s; VmRSS {rss_kb(veh.pid) / 1024:.1f} MB')
        print('  period (sim) |  wall s | x real time | round trip p50 / p99 / max (ms) | '
              'VmRSS MB | CPU % of a core')
        report_ns = round(args.report_every * NS)
        next_report = t0 + report_ns
        rows = []
        sent = 0
        w_start = w_last = time.monotonic()
        c_last = cpu_seconds(veh.pid)
        last_progress = time.monotonic()
        seen = state['last']
        while sent < n_clock or state['last'] < clock[0]:
            while sent < n_clock and clock[0] - state['last'] < args.in_flight * step_ns:
                clock[0] += step_ns
                publish(clock[0])
                sent += 1
            executor.spin_once(timeout_sec=0.2)
            now = time.monotonic()
            if state['last'] != seen:
                seen, last_progress = state['last'], now
            elif now - last_progress > 1.0:
                publish(clock[0], track=False)     # a lost /clock message: say it again
                last_progress = now
                if veh.poll() is not None:
                    failures.append(f'vehicle_node exited with {veh.returncode}')
                    break
            while state['last'] >= next_report:
                c = cpu_seconds(veh.pid)
                rss = rss_kb(veh.pid)
                wall = now - w_last
                lat = latencies[:] or [float('nan')]
                latencies.clear()
                row = {'end_s': (next_report - t0) / NS, 'wall': wall, 'rss_kb': rss,
                       'p50': percentile(lat, 0.5), 'p99': percentile(lat, 0.99), 'max': max(lat),
                       'cpu': 100.0 * (c - c_last) / wall if wall > 0 else 0.0}
                rows.append(row)
                print(f'  {row["end_s"] - args.report_every:6.0f}-{row["end_s"]:<6.0f} | '
                      f'{wall:7.2f} | {args.report_every / wall:11.2f} | '
                      f'{1e3 * row["p50"]:8.3f} / {1e3 * row["p99"]:6.3f} / '
                      f'{1e3 * row["max"]:7.3f}       | {rss / 1024:8.1f} | {row["cpu"]:5.1f}',
                      flush=True)
                w_last, c_last = now, c
                next_report += report_ns
        wall_total = time.monotonic() - w_start
        final = state['last']
        # The node's own count: diagnostics come at 1 Hz of wall time.
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and not (diags and int(diags[-1]['steps']) >= n_steps):
            executor.spin_once(timeout_sec=0.2)
        diag = diags[-1] if diags else {}
        rss_end = rss_kb(veh.pid)

        print(f'done: {args.sim_seconds:g} s simulated in {wall_total:.1f} s of wall time '
              f'({args.sim_seconds / wall_total:.2f} x real time)')
        ok_stamp = final == t0 + n_steps * dt_ns
        print(f'steps: last joint_states stamp {final / NS:.3f} s = start + '
              f'{(final - t0) // dt_ns} steps (expected {n_steps}): '
              f'{"ok" if ok_stamp else "FAIL"}')
        if not ok_stamp:
            failures.append('stamp count')
        for key, want in (('steps', str(n_steps)), ('skipped_steps', '0'), ('clock_resets', '0'),
                          ('rejected_road_messages', '0')):
            got = diag.get(key)
            print(f'diagnostics {key}: {got} (expected {want}): '
                  f'{"ok" if got == want else "FAIL"}')
            if got != want:
                failures.append(f'diagnostics {key} = {got}')
        for key in ('road_laps', 'late_ticks', 'lift_off_events', 'cost_integration_us_per_step',
                    'cost_messages_us_per_step', 'cost_publishing_us_per_step'):
            if key in diag:
                print(f'diagnostics {key}: {diag[key]}')

        if rows:
            first = rows[1] if len(rows) > 2 else rows[0]
            last = rows[-1]
            limit = 1.5 * first['p50'] + 0.2e-3
            ok_lat = last['p50'] <= limit
            print(f'latency: round-trip median {1e3 * first["p50"]:.3f} ms in period '
                  f'{rows.index(first) + 1}, {1e3 * last["p50"]:.3f} ms in the last (limit '
                  f'{1e3 * limit:.3f} ms): {"ok" if ok_lat else "FAIL"}')
            if not ok_lat:
                failures.append('latency grew')
            base_i = 0 if args.sim_seconds >= 2 * args.report_every else len(rows) // 2
            base = rows[min(base_i, len(rows) - 1)]
            growth_mb = (rss_end - base['rss_kb']) / 1024
            ok_mem = growth_mb < 5.0
            print(f'memory: VmRSS {base["rss_kb"] / 1024:.2f} MB at {base["end_s"]:.0f} s '
                  f'simulated, {rss_end / 1024:.2f} MB at the end: growth {growth_mb:+.2f} MB '
                  f'(limit 5 MB): {"ok" if ok_mem else "FAIL"}')
            if not ok_mem:
                failures.append('memory grew')
        else:
            failures.append('no report period completed (--sim-seconds < --report-every?)')
    finally:
        stop(veh)
        stop(road)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        for f in files.values():
            f.close()
    print(f'exit codes: vehicle_node {veh.returncode}, roughness_node {road.returncode}')
    for name, proc in (('vehicle_node', veh), ('roughness_node', road)):
        if proc.returncode != 0:
            failures.append(f'{name} exit code {proc.returncode}')
    for name, path in logs.items():
        with open(path, 'rb') as f:
            text = f.read().decode('utf-8', 'replace')
        bad = [line for line in text.splitlines() if BAD_LOG.search(line)]
        print(f'log {path}: {len(text.splitlines())} lines, {len(bad)} with an error: '
              f'{"ok" if not bad else "FAIL"}')
        for line in bad[:10]:
            print(f'    {line}')
        if bad:
            failures.append(f'{name} log')
    print('SOAK ' + ('PASSED' if not failures else 'FAILED: ' + '; '.join(failures)))
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
