"""
vload-sweep: the cases of a sweep file on Dask, results in one Parquet table (resumable).

Usage::

    vload-sweep SWEEP.yaml [--out RESULTS.parquet] [--scheduler tcp://HOST:PORT]
                [--workers N] [--history] [--quiet]

Without ``--scheduler`` an embedded ``LocalCluster`` runs the cases (N processes with one
thread each, bound to 127.0.0.1). Cases whose key is already in ``--out`` are skipped; the
table is rewritten (through a temporary name) as results arrive, so an interrupted sweep
resumes where it stopped. docs/traffic.md has the table's columns. Exit codes as every vload
CLI (``cli.common``): 0 done, 1 runtime error, 2 usage error, 74 an output could not be written,
128 + N stopped by signal N (the table then holds the cases finished so far).
"""
from __future__ import annotations

from pathlib import Path
import sys
import time

from . import common

#: Rewrite the table after this many new results or seconds, whichever comes first.
FLUSH_RESULTS, FLUSH_SECONDS = 50, 30.0
#: Worker environment: one BLAS thread per worker process.
WORKER_ENV = dict(common.ONE_BLAS_THREAD)


def build_parser():
    """Return the argument parser."""
    import os
    p = common.OneLineParser(prog='vload-sweep', description=(
        'Run the cases of a sweep file (single-vehicle runs) on Dask and collect per-wheel '
        'load statistics in one Parquet table.'))
    p.add_argument('sweep', help='sweep description FILE.yaml')
    p.add_argument('--out', default=None,
                   help='results table FILE.parquet (default: the sweep file with .parquet)')
    p.add_argument('--scheduler', default=None,
                   help='address of a running Dask scheduler (tcp://HOST:PORT); default: an '
                        'embedded LocalCluster on 127.0.0.1')
    p.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                   help='worker processes of the LocalCluster (default: the CPU count)')
    p.add_argument('--history', action='store_true',
                   help="also write each case's F(t) to OUT.histories/KEY.npz")
    common.add_quiet_argument(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return the exit code (``cli.common``'s codes)."""
    return common.run_cli('vload-sweep', _main, argv,
                          stopped_note='the table holds the cases finished so far')


def read_table(path: Path) -> list[dict]:
    """Rows of an existing results table ([] if there is none)."""
    if not path.exists():
        return []
    import pyarrow.parquet as pq
    return pq.read_table(path).to_pylist()


def write_table(path: Path, rows: list[dict], meta: dict) -> None:
    """Write ``rows`` to ``path`` through a temporary name (schema metadata ``vload-meta``)."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    table = table.replace_schema_metadata({'vload-meta': json.dumps(meta)})
    with common.SafeOutput(path, '--out', binary=True) as out:
        with out.guard():
            pq.write_table(table, out.file)
        out.commit()


def local_client(workers: int):
    """Return a client of an embedded LocalCluster: processes, one thread each, 127.0.0.1."""
    from distributed import Client, LocalCluster

    import dask
    from .dask_quiet import QuietClose

    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers: glibc then returns the
    # batch engine's large temporaries to the system at each free, and a case ran 1.55x slower.
    with dask.config.set({'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': None}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address=None, env=dict(WORKER_ENV))
    client = Client(cluster)
    client.register_plugin(QuietClose())
    return client


def close_local(client) -> None:
    """Close the client of ``local_client`` and its cluster (the workers go first)."""
    cluster = client.cluster
    client.close()
    cluster.close()


def run_sweep(cases: list[dict], out: Path, client, history: bool = False,
              meta: dict | None = None, progress=None) -> int:
    """Run the cases not yet in ``out`` on ``client``; return how many were run."""
    from distributed import as_completed

    from ..core.sweep import run_case

    rows = read_table(out)
    done = {row['key'] for row in rows}
    todo = [c for c in cases if c['key'] not in done]
    if not todo:
        return 0
    futures = client.map(run_case, todo, key=[f'vload-case-{c["key"]}' for c in todo],
                         history=history, pure=False)
    fresh, last = 0, time.monotonic()
    for count, future in enumerate(as_completed(futures), 1):
        result = future.result()
        rows.extend(result['rows'])
        if history and result['history'] is not None:
            _write_history(out, result['rows'][0]['key'], result['history'])
        fresh += 1
        if progress is not None:
            progress(count, len(todo))
        if fresh >= FLUSH_RESULTS or time.monotonic() - last > FLUSH_SECONDS:
            write_table(out, rows, meta or {})
            fresh, last = 0, time.monotonic()
    write_table(out, rows, meta or {})
    return len(todo)


def _write_history(out: Path, key: str, hist: dict) -> None:
    import numpy as np

    folder = out.with_name(out.stem + '.histories')
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise common.WriteError(f'cannot write --history {str(folder)!r}: '
                                f'{exc.strerror or exc}') from None
    with common.SafeOutput(folder / f'{key}.npz', '--history', binary=True) as npz:
        with npz.guard():
            np.savez(npz.file, **hist)
        npz.commit()


def _main(argv) -> int:
    args = build_parser().parse_args(argv)
    if args.workers < 1:
        raise common.UsageError(f'--workers must be >= 1, got {args.workers}')
    from ..core.sweep import cases, load_sweep

    out = Path(args.out) if args.out else Path(args.sweep).with_suffix('.parquet')
    common.check_output_path(str(out), '--out', ('.parquet',))
    spec = load_sweep(args.sweep)
    todo = cases(spec)
    meta = {'kind': 'sweep', 'sweep': str(args.sweep), 'mode': spec.mode, 'cases': len(todo),
            'units': {'mean': 'N', 'std': 'N', 'min': 'N', 'max': 'N', 'psd_*': 'N^2/Hz',
                      'speed': 'm/s', 'duration': 's', 'dt': 's'},
            'force_sign': 'compression positive'}
    done = {row['key'] for row in read_table(out)}
    if all(c['key'] in done for c in todo):
        print(f'vload-sweep: 0 cases run, {len(todo)} already in {out}')
        return common.EXIT_OK
    if args.scheduler:
        from distributed import Client
        client = Client(args.scheduler)
    else:
        client = local_client(args.workers)
    bar = None if args.quiet or not sys.stderr.isatty() else _bar
    try:
        ran = run_sweep(todo, out, client, args.history or spec.history, meta, bar)
    finally:
        if args.scheduler:
            client.close()
        else:
            close_local(client)
    if bar is not None:
        sys.stderr.write('\n')
    print(f'vload-sweep: {ran} cases run, {len(todo) - ran} already in {out}')
    return common.EXIT_OK


def _bar(done: int, total: int) -> None:
    frac = done / max(total, 1)
    sys.stderr.write(f'\r[{"#" * int(30 * frac):<30}] {done}/{total} cases')
    sys.stderr.flush()


if __name__ == '__main__':
    sys.exit(main())
