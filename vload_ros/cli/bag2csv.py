"""vload-bag2csv: export the contact loads of a rosbag2 to CSV for FE codes.

Usage::

    vload-bag2csv BAG_DIR --out loads.csv [--namespace /car]

Columns: ``t`` (s, header stamp), then per wheel ``x_<wheel>`` (chainage, m) and ``F_<wheel>``
(contact force, N, compression positive; the wrench's force.z is -F).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .sim import _CliError, _one_line, _OneLineParser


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
    args = None
    try:
        args = build_parser().parse_args(argv)
        out = Path(args.out)
        # Checked first: the export writes OUT's temporary file next to it and renames it, so a
        # directory as OUT would leave that temporary file behind.
        if out.is_dir():
            raise ValueError(f'--out {args.out!r} is a directory')
        if not out.parent.is_dir():
            raise ValueError(f'--out {args.out!r}: directory {out.parent} does not exist')
        from ..ros.bag import export_csv
        rows = export_csv(args.bag, args.out, args.namespace)
    except _CliError as exc:
        print(f'vload-bag2csv: error: {exc}', file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f'vload-bag2csv: error: {_one_line(exc)}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('vload-bag2csv: interrupted', file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - rosbags' own errors (a corrupt message: SerdeError)
        where = f'{args.bag}: ' if args is not None else ''
        print(f'vload-bag2csv: error: {where}{type(exc).__name__}: {_one_line(exc)}',
              file=sys.stderr)
        return 1
    print(f'{rows} rows written to {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
