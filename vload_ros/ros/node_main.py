"""
The one ``main`` of every vload_ros node: checked start-up, spin, quiet stop.

Start-up problems end the node with ONE ``FATAL`` line and exit code 1, without a traceback: a bad
ROS argument or params file (checked before and by ``rclpy.init``), an invalid parameter value
(``ValueError`` or rclpy's ``ParameterException`` from the node's constructor) and an override
that names no parameter of this node (:func:`vload_ros.ros.startup.check_overrides`; overrides
under a wildcard key only warn).

A node that cannot go on raises :class:`NodeFailure` from a callback: ONE ``FATAL`` line, exit
code 1.

Stopping: SIGINT or SIGTERM at any moment ends the node with exit code 0 and no traceback. A
teardown that outlasts ``TEARDOWN_LIMIT_S`` (seen once: a roughness_node spinning in rclpy's
``Node.destroy_node`` for 20 minutes) ends the process with exit code 1 and every thread's stack
on stderr (``faulthandler``: its watchdog thread needs no GIL). The
console-script entry points (:mod:`vload_ros._entry`) handle a signal before ROS starts; from
``rclpy.init`` on, rclpy's handler shuts the context down and the spin returns. Once a stop is
requested, errors of objects torn down half-made ("Exception ignored in ...") are not printed.
"""
from __future__ import annotations

import faulthandler
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy_impl

from .startup import check_overrides, check_params_files, describe_init_error, StartupError
from .. import _entry

RCLError = _rclpy_impl.RCLError
_INIT_ERRORS = (RCLError, getattr(_rclpy_impl, 'UnknownROSArgsError', RCLError))
#: Exceptions of a node's constructor that mean "these parameters cannot start it".
_PARAMETER_ERRORS = (ValueError, ParameterException)
#: Longest wait of the spin loop (s) before it looks for a stop request again.
SPIN_WAIT_S = 0.5
#: Longest teardown (executor, node, context) after the spin ends, s.
TEARDOWN_LIMIT_S = 30.0


class NodeFailure(RuntimeError):
    """A running node cannot go on (its message says why): one FATAL line, exit code 1."""


def run_node(node_class, name: str, args=None) -> int:
    """Create ``node_class()`` and spin it until a signal or shutdown; return the exit code."""
    _entry.ros_starting()
    argv = list(sys.argv if args is None else args)
    logger = rclpy.logging.get_logger(name)
    node = executor = None
    code = 0
    unraisable = sys.unraisablehook
    sys.unraisablehook = lambda info: None if _stopping() else unraisable(info)
    try:
        _init(argv)
        # Before the node: a signal during its construction must not meet a half-made executor.
        executor = SingleThreadedExecutor()
        node = node_class()
        _check_overrides(node, argv, logger)
        executor.add_node(node)
        _spin(executor)
    except StartupError as exc:
        code = _fatal(logger, exc)
    except _PARAMETER_ERRORS as exc:
        code = 0 if _stopping() else _fatal(logger, exc)
    except NodeFailure as exc:
        logger.fatal(str(exc))
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A signal shut the context down under the constructor or a callback: a clean stop.
        if not _stopping():
            raise
    finally:
        _stop(node, executor)
        sys.unraisablehook = unraisable
    return code


def _spin(executor) -> None:
    # As Executor.spin, but a wait never outlasts SPIN_WAIT_S: a signal that shuts the context
    # down while the executor rebuilds its wait set would otherwise leave it waiting forever
    # (seen under load: a SIGTERM'd vehicle_node idle in rcl_wait).
    while not _stopping():
        executor.spin_once(timeout_sec=SPIN_WAIT_S)


def _init(argv) -> None:
    """``rclpy.init`` with the params files checked first and rcl's errors as one line."""
    check_params_files(argv)
    level = rclpy.logging.get_logger_effective_level('rcl')
    # rcl logs "Failed to parse global arguments" before raising: the FATAL line says more.
    rclpy.logging.set_logger_level('rcl', rclpy.logging.LoggingSeverity.FATAL)
    try:
        rclpy.init(args=argv)
    except _INIT_ERRORS as exc:
        raise StartupError(describe_init_error(exc)) from None
    finally:
        rclpy.logging.set_logger_level('rcl', level)
    if _entry.stop_requested():
        raise ExternalShutdownException()


def _check_overrides(node, argv, logger) -> None:
    errors, warnings = check_overrides(node, argv)
    for text in warnings:
        logger.warning(text)
    if errors:
        raise StartupError('; '.join(errors))


def _stopping() -> bool:
    return _entry.stop_requested() or not rclpy.ok()


def _fatal(logger, exc) -> int:
    logger.fatal(f'cannot start: {exc}')
    return 1


def _stop(node, executor) -> None:
    faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S, exit=True)
    try:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
    except Exception:
        if not _stopping():
            raise
    finally:
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
