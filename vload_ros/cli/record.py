"""vload-record: record a vehicle's load topics to a rosbag2 without the ros2 CLI.

Usage::

    vload-record BAG_DIR [--namespace /car] [--storage sqlite3|mcap] [--wait S]

Waits up to ``--wait`` seconds for ``<namespace>/contact/<wheel>/wrench`` topics, then records
every ``contact/<wheel>/wrench`` and ``contact/<wheel>/point`` (depth 1000; reliable, or best
effort where a publisher offers only that: ``qos_reliability:=best_effort``) until Ctrl-C.
With a sourced ROS 2, ``ros2 bag record`` does the same (see the README).
"""
from __future__ import annotations

import argparse
import sys
import time

from .sim import _CliError, _OneLineParser


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser."""
    p = _OneLineParser(prog='vload-record', description=__doc__.splitlines()[0])
    p.add_argument('bag', help='rosbag2 directory to create (must not exist)')
    p.add_argument('--namespace', default='', help='vehicle namespace (default: none)')
    p.add_argument('--storage', default='sqlite3', choices=('sqlite3', 'mcap'))
    p.add_argument('--wait', type=float, default=30.0, help='seconds to wait for the topics')
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the recorder; return the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except _CliError as exc:
        print(f'vload-record: error: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from geometry_msgs.msg import PointStamped, WrenchStamped
    from rclpy.executors import ExternalShutdownException

    from ..ros.bag import BagRecorder, recording_qos

    rclpy.init(args=[])
    node = rclpy.create_node('vload_record')
    recorder = None
    try:
        prefix = '/' + args.namespace.strip('/') if args.namespace.strip('/') else ''
        deadline = time.monotonic() + args.wait
        topics = []
        while not topics and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.2)
            topics = sorted(n for n, _ in node.get_topic_names_and_types()
                            if n.startswith(prefix + '/contact/') and n.endswith('/wrench'))
        if not topics:
            node.get_logger().error(f'no {prefix}/contact/<wheel>/wrench topics within '
                                    f'{args.wait:g} s')
            return 1
        wanted = {}
        for t in topics:
            wanted[t] = WrenchStamped
            wanted[t[:-len('wrench')] + 'point'] = PointStamped
        # Their publishers' QoS decides ours: wait (within --wait) until each topic has one.
        while (time.monotonic() < deadline
               and not all(node.get_publishers_info_by_topic(t) for t in wanted)):
            rclpy.spin_once(node, timeout_sec=0.1)
        qos = {t: recording_qos(node, t) for t in wanted}
        recorder = BagRecorder(node, args.bag, wanted, qos, storage=args.storage)
        node.get_logger().info(f'recording {", ".join(wanted)} to {args.bag}; Ctrl-C stops')
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as exc:
        node.get_logger().error(str(exc))
        return 1
    finally:
        if recorder is not None:
            recorder.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
