"""The one ``main`` of every vload_ros node: init, spin, clean stop, one-line start-up errors."""
from __future__ import annotations

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy_impl

RCLError = _rclpy_impl.RCLError


def run_node(node_class, name: str, args=None) -> int:
    """Create ``node_class()`` and spin it until Ctrl-C or shutdown; return the exit code.

    Invalid start-up parameters (``ValueError`` or rclpy's ``ParameterException``) end the node
    with one FATAL line naming the problem and exit code 1, without a traceback.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_class()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # SIGINT shuts the context down; if its KeyboardInterrupt landed in a __del__ (swallowed
        # there), the executor fails on the dead context instead: that is still a clean stop.
        if rclpy.ok():
            raise
    except (ValueError, ParameterException) as exc:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
