"""vload-bag2csv: export the contact loads of a rosbag2 to CSV for FE codes.

Usage::

    vload-bag2csv BAG_DIR --out loads.csv [--namespace /car]

Columns: ``t`` (s, header stamp), then per wheel ``x_<wheel>`` (chainage, m) and ``F_<wheel>``
(contact force, N, compression positive; the wrench's force.z is -F).
"""
from __future__ import annotations

import argparse
import sys

from .sim import _CliError, _OneLineParser


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser."""
    p = _OneLineParser(prog='vload-bag2csv', description=__doc__.splitlines()[0])
    p.add_argument('bag', help='rosbag2 directory (sqlite3 or MCAP storage)')
    p.add_argument('--out', required=True, help='CSV file to write')
    p.add_argument('--namespace', default=None,
                   help='vehicle namespace when the bag holds several vehicles')
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return the exit code."""
    try:
        args = build_parser().parse_args(argv)
        from ..ros.bag import export_csv
        rows = export_csv(args.bag, args.out, args.namespace)
    except _CliError as exc:
        print(f'vload-bag2csv: error: {exc}', file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f'vload-bag2csv: error: {exc}', file=sys.stderr)
        return 1
    print(f'{rows} rows written to {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
