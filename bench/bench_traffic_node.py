"""
traffic_node performance: 100 vehicles on the road, real time at 1 kHz and lockstep.

The fleet: 80 passenger cars (40 ``paper_hcm4`` and 40 ``car_full``, speeds 22 +- 2 m/s, mass
and springs scattered), 20 trucks (10 ``truck_2axle``, 10 ``truck_5axle``, 20 m/s): 310 tyres,
in two lanes of an ISO 8608 road (``--road``, default class C, 4 km: no vehicle leaves during
the runs), all scheduled within the first 5 s. One run of this script measures:

0. in this process, without DDS: the CPU time per step of the traffic's path (TrafficSim step,
   loads, the cloud's bytes) and of the same vehicles each on its own Stepper with its message
   bytes (what one vehicle_node per vehicle computes), from the same states;
1. real time: traffic_node from the install tree (as ``ros2 run``), dt 1 ms, 1 kHz, a reliable
   reader of ``contact/loads`` here (raw, taken in bursts), once with the node's defaults and
   once with its opt-in tuning (tick_priority 10: SCHED_FIFO, cpu_dma_latency 0 us; a machine
   that refuses them warns in the log); over ``--seconds`` once all 100 vehicles are on the
   road: the node's own diagnostics (real-time factor, vehicles and tyres
   on the road, late ticks, costs per step, lift-offs), its CPU from /proc (total and by
   thread), the clouds received here;
2. the same fleet as one vehicle_node per vehicle, in the same run: one vehicle_node of each
   preset (4 processes, one roughness_node for their road, no reader) for ``--compare-seconds``:
   CPU per process; the fleet's CPU is the preset mix times those;
3. lockstep: a traffic_node with ``use_sim_time``; ``/clock`` is published in steps of 10 ms as
   fast as the node answers (up to 8 clock messages ahead of the clouds received),
   for ``--lockstep-seconds`` of simulated time: simulated seconds per wall second, with its
   worker process and without (``worker_process``), alternated ``--lockstep-repeats`` times
   each, with the CPU of the node, its worker and this reader; and one vehicle_node (hcm4) in
   lockstep the same way (the handshake on its front wrench).

Run: ``source env.sh && python bench/bench_traffic_node.py`` (needs ``make build``).
"""
import argparse
import os
from pathlib import Path
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'test'))
sys.path.insert(0, os.path.join(HERE, '..'))
sys.path.insert(0, HERE)

import bench_node  # noqa: E402
from bench_node import (cpu_seconds, lock_free_domain, machine_line, start, stop,  # noqa: E402
                        thread_cpu_seconds)

#: (class, preset, vehicles, tyres each)
FLEET = (('car', 'paper_hcm4', 40, 2), ('full', 'car_full', 40, 4),
         ('truck2', 'truck_2axle', 10, 2), ('truck5', 'truck_5axle', 10, 5))
MODELS = {'paper_hcm4': 'hcm4', 'car_full': 'full_car', 'truck_2axle': 'hcm4',
          'truck_5axle': 'articulated'}


def traffic(road: str) -> dict:
    """Return the bench's traffic description (100 vehicles within 5 s, two lanes)."""
    car_speed = {'distribution': 'normal', 'mean': 22.0, 'sd': 2.0, 'min': 15.0, 'max': 30.0}
    classes = [
        {'name': 'car', 'preset': 'paper_hcm4', 'speed': car_speed,
         'scatter': {'m_s': 0.1, 'J': 0.1, 'k_f': 0.05, 'k_r': 0.05}},
        {'name': 'full', 'preset': 'car_full', 'speed': car_speed, 'scatter': {'m_s': 0.1}},
        {'name': 'truck2', 'preset': 'truck_2axle', 'speed': 20.0},
        {'name': 'truck5', 'preset': 'truck_5axle', 'speed': 20.0}]
    names = [name for name, _, n, _ in FLEET for _ in range(n)]
    schedule = [{'t': round(0.05 * i, 3), 'lane': ('east', 'west')[i % 2], 'class': c}
                for i, c in enumerate(names)]
    return {'seed': 1, 'road': road,
            'lanes': [{'name': 'east', 'y': -1.75, 'direction': 1},
                      {'name': 'west', 'y': 1.75, 'direction': -1}],
            'classes': classes, 'arrivals': {'schedule': schedule}}


class StampReader:
    """A raw reader of a stamped topic (``contact/loads``): its stamps, taken in bursts."""

    def __init__(self, node, topic, qos, msg_type=None):
        from sensor_msgs.msg import PointCloud2
        from vload_ros.ros.bag import header_stamp_ns
        self._stamp = header_stamp_ns
        self.count, self.last = 0, 0
        self.sub = node.create_subscription(msg_type or PointCloud2, topic, self._on_first, qos,
                                            raw=True)

    def _on_first(self, data):
        self._take(data)
        self.drain()

    def _take(self, data):
        self.count += 1
        self.last = max(self.last, self._stamp(data) or 0)

    def drain(self):
        """Take every message waiting (no executor pass per message); return how many."""
        sub, count = self.sub, 0
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, True)
            if taken is None:
                return count
            self._take(taken[0])
            count += 1


def _diagnostics(diags, prefix):
    return [dict([(kv.key, kv.value) for kv in s.values]
                 + [('stamp_ns', d.header.stamp.sec * 10**9 + d.header.stamp.nanosec)])
            for d in diags for s in d.status if s.name.startswith(prefix)]


def _spin(rclpy, node, seconds, readers=()):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        for r in readers:
            r.drain()


def core_costs(args, steps: int = 2000) -> None:
    """Part 0: CPU per step in this process: the traffic's path against 100 vehicle paths."""
    from vload_ros.core.roadspec import parse_road_spec
    from vload_ros.core.stepper import Stepper
    from vload_ros.core.traffic import load_traffic, TrafficSim
    from vload_ros.ros.traffic_messages import LoadCloud, PointBuffer
    from vload_ros.ros.vehicle_messages import VehicleMessages

    desc, road = load_traffic(args.traffic_file), parse_road_spec(args.road)
    sim = TrafficSim(desc, road, 1e-3)
    for _ in range(6000):                    # every vehicle on the road, quasi-static start over
        sim.step()
    cloud, points, events = LoadCloud('road', True), PointBuffer(), sim.group.events
    c0 = time.process_time()
    for _ in range(steps):
        sim.step()
        cloud.pack(1, 2, points.fill(sim.loads()).tobytes())
    traffic_us = (time.process_time() - c0) / steps * 1e6
    events = (sim.group.events - events) / steps
    parts = _part_costs(sim, lambda loads: cloud.pack(1, 2, points.fill(loads).tobytes()), steps)
    # The same vehicles, each as a vehicle_node integrates and packs it (loads only).
    singles = []
    for v in sim.vehicles():
        st = Stepper(v.model, v.road, v.speed, 1e-3, start_x=v.start, initial_state='quasi_static')
        st.set_state(sim.group.state[len(singles), :2 * v.model.n_dof],
                     step=int(sim.group.local_step[len(singles)]))
        singles.append((st, VehicleMessages(v.model, 'road', 'base_link', 0.0, True)))
    c0 = time.process_time()
    for _ in range(steps // 4):
        for st, messages in singles:
            st.step()
            messages.pack_loads(st.output_values(), 1, 2)
    single_us = (time.process_time() - c0) / (steps // 4) * 1e6
    print(f'0. CPU per step in this process (no DDS), {sim.size} vehicles, {sim.tyres} tyres, '
          f'{args.road}:')
    print(f"  traffic (TrafficSim.step + loads + the cloud's bytes): {traffic_us:.0f} us per "
          f'step; {events:.2f} vehicles per step on their own Stepper (a tyre lifting off or '
          'landing in the step)')
    print('  its parts (a run with each part timed, so a little above):',
          ', '.join(f'{name} {us:.0f}' for name, us in parts.items()), 'us per step')
    print(f"  one Stepper + message bytes per vehicle (vehicle_node's path, loads only): "
          f'{single_us:.0f} us per step; ratio {single_us / traffic_us:.1f}')


def _part_costs(sim, pack, steps: int) -> dict:
    """CPU per step (us) of the parts of the traffic's step, each call timed, over ``steps``."""
    group = sim.group
    cpu = dict.fromkeys(('step', 'chainages', 'advance', 'event steps', 'loads + bytes'), 0.0)

    def timed(name, fn):
        def call(*args):
            c0 = time.process_time()
            out = fn(*args)
            cpu[name] += time.process_time() - c0
            return out
        return call

    for name, attr in (('chainages', 'chainages'), ('advance', 'advance'),
                       ('event steps', '_event_step')):
        setattr(group, attr, timed(name, getattr(group, attr)))
    step, loads = timed('step', sim.step), timed('loads + bytes', lambda: pack(sim.loads()))
    for _ in range(steps):
        step()
        loads()
    for attr in ('chainages', 'advance', '_event_step'):
        delattr(group, attr)
    us = {k: v / steps * 1e6 for k, v in cpu.items()}
    return {'road lookup and the rest of TrafficSim.step':
            us['step'] - us['chainages'] - us['advance'], 'chainages': us['chainages'],
            'group advance': us['advance'] - us['event steps'],
            'event steps (own Steppers)': us['event steps'], 'loads + cloud bytes':
            us['loads + bytes']}


def real_time(ctx, args, label, settings):
    """Part 1: the fleet in one traffic_node, real time, with ``settings`` (parameters)."""
    rclpy, node, exe, env, log, diags, qos = ctx
    ns = f'/rt_{label}'
    reader = StampReader(node, f'{ns}/contact/loads', qos)
    proc = start(os.path.join(exe, 'traffic_node'),
                 ['-r', f'__ns:={ns}', '-p', f'traffic_file:={args.traffic_file}',
                  '-p', 'road_source:=spec',
                  *[a for k, v in settings.items() for a in ('-p', f'{k}:={v}')]], env, log)
    end = time.monotonic() + 60
    while reader.count == 0 and time.monotonic() < end:
        _spin(rclpy, node, 0.1, [reader])
    if reader.count == 0:
        sys.exit('no contact/loads from traffic_node within 60 s; see /tmp/vload_bench_tn.log')
    _spin(rclpy, node, 8.0, [reader])               # every vehicle on the road after 5 s
    diags.clear()
    c0, w0, n0, th0 = cpu_seconds(proc.pid), time.monotonic(), reader.count, \
        thread_cpu_seconds(proc.pid)
    _spin(rclpy, node, args.seconds, [reader])
    c1, w1, n1, th1 = cpu_seconds(proc.pid), time.monotonic(), reader.count, \
        thread_cpu_seconds(proc.pid)
    mine = _diagnostics(diags, f'{ns}/')
    stop(proc)
    node.destroy_subscription(reader.sub)
    first, last = mine[0], mine[-1]
    steps = int(last['steps']) - int(first['steps'])
    rtf = steps * 1e-3 / ((last['stamp_ns'] - first['stamp_ns']) * 1e-9)
    cpu = 100.0 * (c1 - c0) / (w1 - w0)
    late = int(last['late_ticks']) - int(first['late_ticks'])
    shown = ', '.join(f'{k} {v}' for k, v in settings.items()) or 'node defaults'
    print(f'1. real time [{label}: {shown}], one traffic_node, dt 1 ms, 1 kHz, {w1 - w0:.1f} s, '
          f'{args.road}:')
    print(f'  vehicles on the road {first["vehicles_on_road"]}..{last["vehicles_on_road"]}, '
          f'tyres {last["tyres_on_road"]}, lift-offs in the window '
          f'{int(last["lift_off_events"]) - int(first["lift_off_events"])}')
    print(f'  real-time factor (steps x dt / wall between the first and last diagnostics): '
          f'{rtf:.5f} (per-second min '
          f'{min(float(d["real_time_factor"]) for d in mine[1:]):.4f}); skipped steps '
          f'{int(last["skipped_steps"]) - int(first["skipped_steps"])}')
    print(f'  CPU of traffic_node (/proc): {cpu:.1f} % of one core; late ticks {late} of {steps}'
          f' = {100.0 * late / max(steps, 1):.3f} %')
    print(f'  CPU by thread (% of one core): {_thread_shares(th0, th1, w1 - w0)}')
    for key in ('integration', 'messages', 'publishing'):
        print(f'  cost {key:>11}: {_mean_cost(mine[1:], key):7.2f} us per step')
    print(f'  clouds received here: {(n1 - n0) / (w1 - w0):.1f} /s')
    print(f'  goals: RTF >= 0.999 {"yes" if rtf >= 0.999 else "NO"}, at most one core '
          f'{"yes" if cpu <= 100.0 else "NO"}')
    return cpu


def vehicle_nodes(ctx, args):
    """Part 2: one vehicle_node per preset of the fleet, real time; the fleet's CPU."""
    rclpy, node, exe, env, log, diags, qos = ctx
    road = start(os.path.join(exe, 'roughness_node'),
                 ['-r', '__ns:=/vn', '-p', f'spec:={args.road}', '-p', 'length:=4000.0'], env,
                 log)
    procs = {}
    for _, preset, _, _ in FLEET:
        if preset in procs:
            continue
        procs[preset] = start(os.path.join(exe, 'vehicle_node'), [
            '-r', f'__ns:=/vn/{preset}', '-r', 'road/profile:=/vn/road/profile',
            '-r', 'road/info:=/vn/road/info', '-p', f'model:={MODELS[preset]}',
            '-p', f'preset:={preset}', '-p', 'speed:=22.0'], env, log)
    end = time.monotonic() + 60
    running = set()
    while len(running) < len(procs) and time.monotonic() < end:
        _spin(rclpy, node, 0.2)
        running = {p for p in procs if any(d.get('steps', '0') != '0' for d in _diagnostics(
            diags, f'/vn/{p}/'))}
    if len(running) < len(procs):
        sys.exit('vehicle_nodes did not start within 60 s; see /tmp/vload_bench_tn.log')
    _spin(rclpy, node, 3.0)
    diags.clear()
    c0 = {p: cpu_seconds(proc.pid) for p, proc in procs.items()}
    w0 = time.monotonic()
    _spin(rclpy, node, args.compare_seconds)
    w1 = time.monotonic()
    cpu = {p: 100.0 * (cpu_seconds(proc.pid) - c0[p]) / (w1 - w0) for p, proc in procs.items()}
    rtf = {p: [float(d['real_time_factor']) for d in _diagnostics(diags, f'/vn/{p}/')][1:]
           for p in procs}
    for proc in [*procs.values(), road]:
        stop(proc)
    print(f'2. one vehicle_node per preset, real time, dt 1 ms, 1 kHz, no reader, '
          f'{w1 - w0:.1f} s (4 processes at once):')
    for p in procs:
        print(f'  vehicle_node {p:12s} CPU {cpu[p]:5.1f} % of one core, real-time factor min '
              f'{min(rtf[p]):.4f}')
    fleet = sum(n * cpu[preset] for _, preset, n, _ in FLEET)
    print(f'  the fleet as 100 vehicle_nodes: {fleet:.0f} % of one core = '
          f'{fleet / 100.0:.1f} cores (this machine has {os.cpu_count()})')
    return fleet


def _thread_shares(th0, th1, wall):
    """'name percent, ...' of each thread's CPU between two ``thread_cpu_seconds`` readings."""
    per_thread = sorted(((th1.get(k, 0.0) - th0.get(k, 0.0), k) for k in th1), reverse=True)
    return ', '.join(f'{name} {100.0 * sec / wall:.1f}' for sec, name in per_thread
                     if sec > 0.005)


def _mean_cost(diags, key):
    """Mean of one of the node's costs per step (us) over its diagnostics."""
    return sum(float(d[f'cost_{key}_us_per_step']) for d in diags) / max(len(diags), 1)


def _lockstep(rclpy, node, clock, reader, t0, sim_s, step_ms=10, window=8):
    """
    Run the clock ``sim_s`` simulated seconds ahead of ``t0``; return simulated s per wall s.

    The reader takes what has arrived, then naps 0.5 ms if nothing had (an executor pass per
    cloud would cost this process more than the node spends publishing it); the executor runs
    every 50 ms for the diagnostics. A stall of 10 s ends the run.
    """
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    t = t0
    target = t0 + int(sim_s * 1e9)
    w0 = spin_at = time.monotonic()
    last, seen_at = reader.last, w0
    while reader.last < target:
        while t < target and t - reader.last < window * step_ms * 10**6:
            t += step_ms * 10**6
            clock.publish(Clock(clock=Time(sec=t // 10**9, nanosec=t % 10**9)))
        now = time.monotonic()
        if reader.drain():
            last, seen_at = reader.last, now
        elif now - seen_at > 10.0:
            sys.exit(f'lockstep stalled at {last} ns')
        else:
            time.sleep(0.0005)
        if now >= spin_at:
            rclpy.spin_once(node, timeout_sec=0.0)
            reader.drain()
            spin_at = now + 0.05
    return sim_s / (time.monotonic() - w0)


def _start_lockstep(rclpy, node, clock, reader, proc_name):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    t = 10**9
    end = time.monotonic() + 60
    while reader.last == 0 and time.monotonic() < end:
        t += 10**6
        clock.publish(Clock(clock=Time(sec=t // 10**9, nanosec=t % 10**9)))
        rclpy.spin_once(node, timeout_sec=0.01)
        reader.drain()
    if reader.last == 0:
        sys.exit(f'no lockstep answer from {proc_name} within 60 s')
    return reader.last


def _child_pids(pid):
    """Pids of the processes whose parent is ``pid`` (the traffic_node's worker)."""
    out = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                with open(f'/proc/{entry}/stat') as f:
                    if int(f.read().rsplit(')', 1)[1].split()[1]) == pid:
                        out.append(int(entry))
            except (OSError, ValueError):
                continue
    return out


def _traffic_lockstep(ctx, args, clock, worker: bool, run: int):
    """One lockstep run of a traffic_node (``worker_process`` as given); print its figures."""
    rclpy, node, exe, env, log, diags, qos = ctx
    ns = f'/ls{run}'
    reader = StampReader(node, f'{ns}/contact/loads', qos)
    proc = start(os.path.join(exe, 'traffic_node'),
                 ['-r', f'__ns:={ns}', '-p', f'traffic_file:={args.traffic_file}',
                  '-p', 'road_source:=spec', '-p', 'use_sim_time:=true',
                  '-p', f'worker_process:={str(worker).lower()}'], env, log)
    t0 = _start_lockstep(rclpy, node, clock, reader, 'traffic_node')
    _lockstep(rclpy, node, clock, reader, t0, 6.0)           # every vehicle on the road
    diags.clear()
    kids = _child_pids(proc.pid)
    pids = [proc.pid] + kids
    c0, th0 = [cpu_seconds(p) for p in pids], thread_cpu_seconds(proc.pid)
    here0, w0 = time.process_time(), time.monotonic()
    speed = _lockstep(rclpy, node, clock, reader, reader.last, args.lockstep_seconds)
    wall = time.monotonic() - w0
    cpu = [100.0 * (cpu_seconds(p) - c) / wall for p, c in zip(pids, c0)]
    here = 100.0 * (time.process_time() - here0) / wall
    th1 = thread_cpu_seconds(proc.pid)
    mine = _diagnostics(diags, f'{ns}/')
    stop(proc)
    node.destroy_subscription(reader.sub)
    print(f'  worker_process {str(worker).lower()}: {speed:.2f} x real time; goal >= 5x '
          f'{"yes" if speed >= 5.0 else "NO"} '
          f'({"/".join(d["vehicles_on_road"] for d in mine[-1:])} vehicles on the road)')
    print(f'    CPU (% of one core): traffic_node {cpu[0]:.0f}, its worker '
          f'{sum(cpu[1:]):.0f}, this reader {here:.0f}')
    print(f'    traffic_node by thread: {_thread_shares(th0, th1, wall)}')
    costs = ', '.join(
        f'{key} {_mean_cost(mine[1:], key):.1f}' for key in ('integration', 'messages',
                                                             'publishing'))
    print(f'    wall per step: {1e3 / speed:.1f} us; the node per step: {costs} us')
    return speed


def lockstep(ctx, args):
    """Part 3: lockstep speed of the traffic_node (worker process or not) and of a vehicle_node."""
    rclpy, node, exe, env, log, diags, qos = ctx
    from geometry_msgs.msg import WrenchStamped
    from rosgraph_msgs.msg import Clock
    clock = node.create_publisher(Clock, '/clock', 10)
    print(f'3. lockstep, clock steps of 10 ms, 8 in flight, {args.lockstep_seconds:g} s '
          f'simulated each; traffic_node with and without its worker process, alternated:')
    speeds = {True: [], False: []}
    for run in range(2 * args.lockstep_repeats):
        worker = run % 2 == 0
        speeds[worker].append(_traffic_lockstep(ctx, args, clock, worker, run))
    for worker, values in speeds.items():
        print(f'  worker_process {str(worker).lower()}: ' + ', '.join(f'{v:.2f}' for v in values)
              + ' x real time')
    speed = statistics.median(speeds[True])
    # One vehicle_node the same way, answered by its front wrench.
    road = start(os.path.join(exe, 'roughness_node'),
                 ['-r', '__ns:=/lsv', '-p', f'spec:={args.road}', '-p', 'length:=4000.0'], env,
                 log)
    wrench = StampReader(node, '/lsv/contact/front/wrench', qos, WrenchStamped)
    veh = start(os.path.join(exe, 'vehicle_node'),
                ['-r', '__ns:=/lsv', '-p', 'use_sim_time:=true', '-p', 'model:=hcm4'], env, log)
    t0 = _start_lockstep(rclpy, node, clock, wrench, 'vehicle_node')
    one = _lockstep(rclpy, node, clock, wrench, t0, args.lockstep_seconds)
    for p in (veh, road):
        stop(p)
    print(f'  one vehicle_node (hcm4): {one:.2f} x real time; 100 of them, one after another: '
          f'{one / 100.0:.3f} x; the traffic_node does {100.0 * speed / one:.0f} times that')


def parse_args():
    """Return the command-line arguments."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--seconds', type=float, default=60.0, help='real-time window, s')
    ap.add_argument('--compare-seconds', type=float, default=30.0,
                    help='window of the vehicle_nodes, s')
    ap.add_argument('--lockstep-seconds', type=float, default=20.0,
                    help='simulated time of each lockstep run, s')
    ap.add_argument('--lockstep-repeats', type=int, default=2,
                    help='lockstep runs of the traffic_node with and without its worker, each')
    ap.add_argument('--road', default='iso8608:class=C,seed=1,length=4000', help='road spec')
    ap.add_argument('--parts', default='core,rt,compare,lockstep',
                    help='comma-separated parts to run: core, rt, compare, lockstep')
    ap.add_argument('--tuned-only', action='store_true',
                    help='real time only with tick_priority 10, cpu_dma_latency 0')
    return ap.parse_args()


def main():
    args = parse_args()
    from ros_helpers import confine_dds
    confine_dds()                            # loopback only, as env.sh sets it
    os.environ['ROS_DOMAIN_ID'] = str(lock_free_domain())

    import rclpy
    from ament_index_python.packages import get_package_prefix
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    import yaml

    from ros_helpers import ros_child_env
    print(f'# bench_traffic_node: {time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}')
    print(f'# command: python bench/bench_traffic_node.py {" ".join(sys.argv[1:])}'.rstrip())
    print(machine_line())
    exe = os.path.join(get_package_prefix('vload_ros'), 'lib', 'vload_ros')
    env = ros_child_env()
    log = open('/tmp/vload_bench_tn.log', 'wb')
    rclpy.init(args=[])
    node = rclpy.create_node('bench_traffic_node')
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    diags = []
    node.create_subscription(DiagnosticArray, '/diagnostics', diags.append, qos)
    tmp = tempfile.TemporaryDirectory()
    args.traffic_file = str(Path(tmp.name) / 'bench_traffic.yaml')
    Path(args.traffic_file).write_text(yaml.safe_dump(traffic(args.road)))
    print(f'fleet: {", ".join(f"{n} {p}" for _, p, n, _ in FLEET)}: '
          f'{sum(n for *_, n, _ in FLEET)} vehicles, {sum(n * w for *_, n, w in FLEET)} tyres')
    ctx = (rclpy, node, exe, env, log, diags, qos)
    parts = args.parts.split(',')
    if 'core' in parts:
        core_costs(args)
    configs = [('tuned', {'tick_priority': 10, 'cpu_dma_latency': 0})]
    if not args.tuned_only:
        configs.insert(0, ('default', {}))
    try:
        cpu = None
        if 'rt' in parts:
            cpu = [real_time(ctx, args, label, settings) for label, settings in configs][0]
        if 'compare' in parts:
            fleet = vehicle_nodes(ctx, args)
            if cpu:
                print(f'  CPU, 100 vehicle_nodes / one traffic_node ({configs[0][0]}): '
                      f'{fleet / cpu:.1f}')
        if 'lockstep' in parts:
            lockstep(ctx, args)
        print(f'load average after: {os.getloadavg()}')
    finally:
        for proc in bench_node._children:
            stop(proc)
        node.destroy_node()
        rclpy.try_shutdown()
        log.close()
        tmp.cleanup()


if __name__ == '__main__':
    main()
