"""
Benchmark of vload-sweep: Dask throughput per worker against the same cases run in one process.

Runs the same cases (hcm4 and the two-axle truck on ISO 8608 roads, 200 s each at 1 ms: about
150 ms of work each, so that Dask's cost per task, about 10 ms, does not set the figure) three
times in this run: one by one in this process (``run_case``), on an embedded LocalCluster with
one worker, and with two workers. Prints cases per second, the throughput per worker against
the sequential one (goal: within 10 %), the speed-up of two workers over one, and the load
average (this machine has two cores; other work on it lowers the two-worker figure).
Run: ``python3 bench/bench_sweep.py`` (``--cases N``, ``--duration S``).
"""
import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import print_machine  # noqa: E402
from vload_ros.cli.sweep import close_local, local_client, run_sweep  # noqa: E402
from vload_ros.core.sweep import cases, parse_sweep, run_case  # noqa: E402


def _cases(n: int, duration: float) -> list[dict]:
    spec = parse_sweep({'mode': 'random', 'samples': n, 'seed': 7, 'duration': duration,
                        'axes': {'road_class': ['B', 'C', 'D'],
                                 'road_seed': {'min': 0, 'max': 99},
                                 'vehicle': ['paper_hcm4', 'truck_2axle'],
                                 'speed': {'min': 8.0, 'max': 30.0}}})
    return cases(spec)


def _dask(todo: list[dict], workers: int) -> float:
    client = local_client(workers)
    try:
        client.run(run_case, todo[0])                       # every worker warm (imports)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_sweep(todo, Path(tmp) / 'sweep.parquet', client)
            return time.perf_counter() - t0
    finally:
        close_local(client)


def main() -> int:
    """Print the three throughputs and their ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--cases', type=int, default=40)
    ap.add_argument('--duration', type=float, default=200.0, help='s per case')
    args = ap.parse_args()
    print(f'# bench_sweep: {time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}')
    print(f'# command: python bench/bench_sweep.py {" ".join(sys.argv[1:])}'.rstrip())
    print_machine()
    todo = _cases(args.cases, args.duration)
    run_case(todo[0])                                        # this process warm too
    t0 = time.perf_counter()
    for case in todo:
        run_case(case)
    seq = time.perf_counter() - t0
    one = _dask(todo, 1)
    two = _dask(todo, 2)
    n = len(todo)
    print(f'{n} cases of {args.duration:g} s at 1 ms; load average after: '
          f'{" ".join(f"{x:.2f}" for x in os.getloadavg())}')
    print(f'  sequential in-process: {n / seq:.2f} cases/s ({seq:.1f} s)')
    print(f'  LocalCluster 1 worker: {n / one:.2f} cases/s ({one:.1f} s); per worker / '
          f'sequential = {seq / one:.3f} (goal >= 0.90)')
    print(f'  LocalCluster 2 workers: {n / two:.2f} cases/s ({two:.1f} s); per worker / '
          f'sequential = {seq / two / 2:.3f}; speed-up over 1 worker {one / two:.2f}x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
