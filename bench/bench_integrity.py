"""
Recording integrity under load: vload-record and every sample of vehicle_node.

Per run: roughness_node and vehicle_node (real time, hcm4, dt 1 ms, publish_rate 1 kHz,
reliable) from the colcon install tree, ``--burners`` CPU-bound processes beside them (two by
default, on this 2-core machine), and ``vload-record BAG --duration S``. The bag is then read
back (``vload_ros.ros.bag.read_loads``) and, per load topic, printed: messages, missing stamps
on the 1 ms grid, and half-filled rows (steps some topic lacks, inside the span every topic
covers; the first and last steps, where the subscriptions begin and end apart, are counted
apart as ``edge``). Steps the node itself skipped (its own "skipped" warnings) are printed too:
those are not the recorder's. Also printed: the recorder's CPU time per message (rusage), and
the bag writer's own cost per message without ROS (rosbags, same storage), so the two costs of
recording, receiving and writing, can be told apart (the recorder's CPU is sampled from /proc
while it records, all its threads, DDS included).

Run: ``make integrity`` (3 runs of 60 s) or ``source env.sh && python bench/bench_integrity.py
[--seconds 60] [--runs 3] [--burners 2] [--model NAME] [--max-lag S] [--storage sqlite3|mcap]
[--depth N]``.
``--record-cmd "..."`` runs another recorder command (e.g. an older tree's, with
``--record-pythonpath DIR``) in place of the installed vload-record.
"""
import argparse
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'test'))
sys.path.insert(0, os.path.join(HERE, '..'))
sys.path.insert(0, HERE)

from _children import stop  # noqa: E402
from _machine import core_counts, cpu_model  # noqa: E402

_children = []


def start(argv, env, log, **kwargs):
    proc = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True, **kwargs)
    _children.append(proc)
    return proc


def cpu_seconds(pid):
    """Return utime + stime of a process, all threads (s), from /proc; None once it is gone."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def recording_cpu(proc, log_path, seconds):
    """CPU seconds per second of the recorder while it records (from its log's start line)."""
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and proc.poll() is None:
        with open(log_path, 'rb') as f:
            if b'recording' in f.read():
                break
        time.sleep(0.1)
    c0, t0 = cpu_seconds(proc.pid), time.monotonic()
    time.sleep(max(1.0, seconds - 2.0))
    c1, t1 = cpu_seconds(proc.pid), time.monotonic()
    return None if c0 is None or c1 is None else (c1 - c0) / (t1 - t0)


def writer_cost_us(storage, n=40000):
    """Microseconds per message of the rosbags writer alone (no ROS), for 4 load topics."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    with tempfile.TemporaryDirectory() as tmp:
        writer = Writer(os.path.join(tmp, 'bag'), version=9, storage_plugin=(
            StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3))
        writer.open()
        conns = [writer.add_connection(f'/contact/{w}/{k}', t, typestore=store)
                 for w in ('front', 'rear') for k, t in (
                     ('wrench', 'geometry_msgs/msg/WrenchStamped'),
                     ('point', 'geometry_msgs/msg/PointStamped'))]
        data = bytes(76)
        commit = getattr(getattr(writer.storage, 'conn', None), 'commit', None)
        t0 = time.process_time()
        for i in range(n):
            writer.write(conns[i % 4], i, data)
            if commit is not None and i % 800 == 799:
                commit()
        writer.close()
        return (time.process_time() - t0) / n * 1e6


def node_skipped(log_path):
    with open(log_path, 'rb') as f:
        text = f.read().decode('utf-8', 'replace')
    return sum(int(m) for m in re.findall(r'\]:? (\d+) steps \([0-9.]+ s\) skipped', text))


def analyse(bag, dt_ns=1_000_000):
    from vload_ros.core.gaps import gap_report
    from vload_ros.ros.bag import export_columns, read_loads
    table = read_loads(bag)
    _, incomplete, edge = export_columns(table, 'nan')
    rows = []
    for key, (stamps, _) in table.series.items():
        rows.append((table.topics[key], stamps.size, gap_report(stamps, dt=dt_ns)))
    return rows, incomplete - edge, edge


def one_run(args, env, exe, share, k):
    tmp = tempfile.mkdtemp(prefix='vload_integrity_')
    bag = os.path.join(tmp, 'bag')
    node_log = os.path.join(tmp, 'nodes.log')
    log = open(node_log, 'wb')
    road = start([os.path.join(exe, 'roughness_node'), '--ros-args', '--params-file',
                  os.path.join(share, 'roughness_node.yaml'), '-p', 'length:=5000.0'], env, log)
    vehicle = start([os.path.join(exe, 'vehicle_node'), '--ros-args', '--params-file',
                     os.path.join(share, 'vehicle_node.yaml'), '-p', f'model:={args.model}',
                     '-p', 'dt:=0.001', '-p', 'publish_rate:=1000.0',
                     '-p', 'qos_reliability:=reliable', '-p', 'end_of_road:=wrap',
                     *(['-p', f'max_lag:={args.max_lag}'] if args.max_lag else [])], env, log)
    burners = [start([sys.executable, '-c', 'while True: pass'], env, subprocess.DEVNULL)
               for _ in range(args.burners)]
    record_cmd = (shlex.split(args.record_cmd) if args.record_cmd
                  else [os.path.join(exe, 'vload-record')])
    rec_env = dict(env)
    if args.record_pythonpath:
        rec_env['PYTHONPATH'] = os.pathsep.join([args.record_pythonpath,
                                                 env.get('PYTHONPATH', '')])
    extra = [] if args.record_cmd else ['--duration', str(args.seconds), '--storage',
                                        args.storage, '--depth', str(args.depth)]
    rec_log = open(os.path.join(tmp, 'record.log'), 'wb')
    # (cwd: ``python -m`` puts the working directory first on sys.path)
    recorder = start([*record_cmd, bag, '--wait', '120', *extra], rec_env, rec_log,
                     cwd=args.record_pythonpath or tmp)
    cpu = recording_cpu(recorder, rec_log.name, args.seconds)
    if args.record_cmd:           # an older recorder without --duration: stop it by SIGINT
        time.sleep(3.0)
        os.killpg(recorder.pid, signal.SIGINT)
    try:
        code = recorder.wait(timeout=args.seconds + 300)
    except subprocess.TimeoutExpired:
        code = None
    load = os.getloadavg()
    for p in burners + [vehicle, road]:
        stop(p)
    log.close()
    rec_log.close()
    if code != 0 or not os.path.isdir(bag):
        print(f'run {k}: vload-record exit {code}; see {tmp}/record.log')
        return None
    rows, half, edge = analyse(bag)
    # Messages received per second of recording (an older recorder records 3 s longer).
    rate = sum(n for _, n, _ in rows) / (args.seconds + (3.0 if args.record_cmd else 0.0))
    cost = f'{cpu / rate * 1e6:.1f} us per message' if cpu is not None else 'unknown'
    skipped = node_skipped(node_log)
    print(f'run {k}: load average {load[0]:.1f} at the end, recorder CPU while recording '
          f'{100 * (cpu or 0):.0f} % of a core, {cost}; node skipped {skipped} steps')
    print(f'  {"topic":28} {"messages":>9} {"missing":>8} {"holes":>6} {"largest":>8}')
    for topic, n, rep in rows:
        print(f'  {topic:28} {n:9d} {rep.missing:8d} {rep.holes:6d} {rep.largest:8d}')
    print(f'  half-filled rows: {half} (edge steps: {edge})')
    # A step the node skipped is missing from every topic; what else is missing, the recorder lost.
    lost = sum(max(0, r.missing - skipped) for _, _, r in rows)
    return sum(r.missing for _, _, r in rows), half, skipped, lost


def main():
    from ros_helpers import lock_domain, ros_child_env
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--burners', type=int, default=2, help='CPU-bound processes beside')
    ap.add_argument('--model', default='hcm4')
    ap.add_argument('--storage', default='sqlite3', choices=('sqlite3', 'mcap'))
    ap.add_argument('--depth', type=int, default=10000)
    ap.add_argument('--max-lag', type=float, default=None,
                    help="vehicle_node's max_lag, s (default: the node's)")
    ap.add_argument('--record-cmd', default=None)
    ap.add_argument('--record-pythonpath', default=None)
    args = ap.parse_args()
    from ros_helpers import confine_dds
    confine_dds()                            # loopback only, as env.sh sets it
    domain = lock_domain(1 + os.getpid() % 101, skip={1 + os.getuid() % 100})
    if domain is None:
        sys.exit('no free ROS_DOMAIN_ID in 1..101')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    total, usable = core_counts()
    print(f'machine: {cpu_model()}, {total} cores ({usable} usable); {args.burners} CPU-bound '
          f'processes beside; {args.model}, 1 kHz, reliable; {args.seconds:g} s per run; '
          f'storage {args.storage}, reader depth {args.depth}')
    print(f'bag writer alone ({args.storage}): {writer_cost_us(args.storage):.1f} us per message')
    exe = os.path.join(get_package_prefix('vload_ros'), 'lib', 'vload_ros')
    share = os.path.join(get_package_share_directory('vload_ros'), 'config')
    env = ros_child_env()
    results = []
    try:
        for k in range(1, args.runs + 1):
            results.append(one_run(args, env, exe, share, k))
    finally:
        for p in _children:
            stop(p)
    ok = [r for r in results if r is not None]
    print(f'summary: {len(ok)} of {args.runs} runs recorded; missing stamps '
          f'{[r[0] for r in ok]} (steps the node skipped {[r[2] for r in ok]}, lost by the '
          f'recorder {[r[3] for r in ok]}), half-filled rows {[r[1] for r in ok]}')
    return 0 if len(ok) == args.runs and all(r[0] == r[1] == 0 for r in ok) else 1


if __name__ == '__main__':
    sys.exit(main())
