"""
When vehicle_node ticks: a real-time thread on the step grid, or lockstep with ``/clock``.

Both tickers call the node's ``tick`` and, once a second, its ``each_second()`` (the
diagnostics). ``start()`` begins, ``stop(timeout_s)`` ends; ``stop``
returns False if a tick may still be running, so the node knows not to destroy what it uses.

Real time (:class:`RealTimeTicker`): a dedicated thread sleeps to the next tick and ticks. An
rclpy timer at 1 kHz costs more executor overhead per tick than the simulation and the
publishing together (the node's costs per step: BENCHMARKS.md, "vehicle_node"). The thread also
publishes the diagnostics, right after a tick: from the executor's thread their Python would
hold the node's lock and the GIL just when a tick wakes, once a second. Opt-in tuning: CPU
pinning, SCHED_FIFO, and a PM QoS request on ``/dev/cpu_dma_latency``.

Lockstep (:class:`LockstepTicker`): a tick the moment ``/clock`` moves (a clock jump callback)
and on a timer on the ROS clock. A tick runs at most ``max_steps_per_tick`` steps; if steps up
to the clock are still due, a guard condition asks the executor for another tick at once. The
executor serves other callbacks in between, and no further ``/clock`` message is needed. A
``/clock`` message that is not a valid time (negative seconds, nanoseconds of a second or more)
is rejected before rclpy's TimeSource sees it: the clock keeps its time and the node lives.
"""
from __future__ import annotations

import ctypes
import os
import sys
import threading
import time
from typing import Callable, Optional

from rclpy.clock import Clock, ClockType, JumpThreshold
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg

#: A real-time tick is aimed this long after the step boundary it serves (sleep never returns
#: early, but the clock read after it may lag the one the delay was computed from by a little).
TICK_MARGIN_NS = 20_000
#: Sleeps longer than this wait on the stop flag first, so that stop() is seen quickly.
_COARSE_SLEEP_NS = 20_000_000


def next_tick_ns(origin_ns: int, sim_ns: int, period_ns: int) -> int:
    """
    Return the clock time (ns) of the next tick.

    That is TICK_MARGIN_NS after the first multiple of the tick period from ``origin_ns`` that
    lies beyond the model's time ``sim_ns``. A late tick that ran extra steps does not shift the
    later ticks off that grid.
    """
    return origin_ns + ((sim_ns - origin_ns) // period_ns + 1) * period_ns + TICK_MARGIN_NS


def name_os_thread(name: str) -> None:
    """Give the calling thread an OS-level name (Linux prctl PR_SET_NAME; elsewhere nothing)."""
    try:
        ctypes.CDLL(None).prctl(15, name.encode()[:15], 0, 0, 0)
    except (OSError, AttributeError):
        pass


def hold_cpu_dma_latency(latency_us: int, logger) -> Optional[int]:
    """
    Open /dev/cpu_dma_latency and request ``latency_us``; the fd holds it (None on failure).

    The kernel's PM QoS keeps every core out of idle states slower to leave than this while the
    file is open: wake-ups come faster and find warmer caches, at the price of more power.
    """
    try:
        fd = os.open('/dev/cpu_dma_latency', os.O_WRONLY)
    except OSError as exc:
        logger.warning(f'cpu_dma_latency {latency_us} us not applied: {exc}')
        return None
    try:
        os.write(fd, int(latency_us).to_bytes(4, sys.byteorder, signed=True))
    except OSError as exc:
        os.close(fd)
        logger.warning(f'cpu_dma_latency {latency_us} us not applied: {exc}')
        return None
    return fd


def tune_this_thread(cpu: int, priority: int, logger) -> None:
    """Pin the calling thread to ``cpu`` (>= 0) and give it SCHED_FIFO ``priority`` (> 0)."""
    if cpu >= 0:
        try:
            os.sched_setaffinity(0, {cpu})     # 0: this thread (Linux)
        except (OSError, AttributeError) as exc:
            logger.warning(f'tick_cpu {cpu} not applied: {exc}')
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, AttributeError) as exc:
            logger.warning(f'tick_priority {priority} (SCHED_FIFO) not applied: {exc}')


class RealTimeTicker:
    """
    The real-time tick thread: wakes on the step grid, ticks, and once a second reports.

    :param period_ns: tick period (a whole number of steps)
    :param position: ``position() -> (origin_ns, sim_ns)`` of the running model, or None while
        nothing runs (then the thread looks again a period later)
    :param tick: ``tick(target_ns=...)``, the tick aimed at ``target_ns``: the node reads the
        time once it holds its lock (a callback may hold it a while); an exception is logged
        (throttled) and the next tick comes a period later
    :param each_second: called after a tick, once a second
    :param logger: rclpy logger
    :param ok: ``ok() -> bool``; False ends the thread (the context was shut down)
    :param cpu, priority, cpu_dma_latency: opt-in tuning (-1, 0, -1: none)
    """

    def __init__(self, period_ns: int, position: Callable, tick: Callable,
                 each_second: Callable, logger, ok: Callable[[], bool], cpu: int = -1,
                 priority: int = 0, cpu_dma_latency: int = -1) -> None:
        self.period_ns = int(period_ns)
        self._position, self._tick, self._each_second = position, tick, each_second
        self._logger, self._ok = logger, ok
        self._tuning = (cpu, priority)
        self._cpu_dma_latency = cpu_dma_latency
        self._pm_qos: Optional[int] = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='vehicle_node_ticks', daemon=True)

    @property
    def pm_qos_held(self) -> bool:
        """Tell whether a cpu_dma_latency request is held."""
        return self._pm_qos is not None

    def start(self) -> None:
        """Take the PM QoS request (if asked) and start the thread."""
        if self._cpu_dma_latency >= 0:
            self._pm_qos = hold_cpu_dma_latency(self._cpu_dma_latency, self._logger)
        self._thread.start()

    def stop(self, timeout_s: float) -> bool:
        """Stop the thread and release the PM QoS request; False if it did not end in time."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=timeout_s)
        if self._pm_qos is not None:
            os.close(self._pm_qos)
            self._pm_qos = None
        return not self._thread.is_alive()

    def next_target(self, now_ns: int) -> int:
        """Return the system time (ns) to tick at next: just after its last step is due."""
        position = self._position()
        if position is None:
            return now_ns + self.period_ns
        return next_tick_ns(position[0], position[1], self.period_ns)

    def _sleep_until(self, target_ns: int) -> None:
        # time.sleep (clock_nanosleep) wakes more punctually than Event.wait's timed lock, so
        # only the part of a long sleep beyond the last 20 ms waits on the stop flag.
        delay = target_ns - time.time_ns()
        if delay > _COARSE_SLEEP_NS:
            if self._stop.wait((delay - _COARSE_SLEEP_NS) * 1e-9):
                return
            delay = target_ns - time.time_ns()
        if delay > 0:
            time.sleep(delay * 1e-9)

    def _run(self) -> None:
        name_os_thread('vload_ticks')     # so that top -H and /proc tell it from DDS threads
        tune_this_thread(*self._tuning, self._logger)
        # Real time means ROS time without /clock, i.e. the system clock (CLOCK_REALTIME, as
        # rcl reads it). Each tick is aimed at the step grid itself rather than at a separate
        # cadence, so ticks and step boundaries never drift apart.
        next_second = time.monotonic() + 1.0
        while not self._stop.is_set():
            target = self.next_target(time.time_ns())
            self._sleep_until(target)
            if self._stop.is_set() or not self._ok():
                break
            try:
                self._tick(target_ns=target)
                if time.monotonic() >= next_second:
                    # Steady 1 Hz (a second missed in a stall is not made up).
                    next_second = max(next_second + 1.0, time.monotonic() + 0.5)
                    self._each_second()
            except Exception as exc:  # noqa: BLE001 - the ticker must survive and say why
                if self._ok():
                    self._logger.error(f'tick failed: {exc!r}', throttle_duration_sec=5.0)
                # A tick that fails before its steps leaves its target in the past: wait a
                # period rather than retrying at once, over and over.
                self._stop.wait(self.period_ns * 1e-9)


def clock_problem(msg: ClockMsg) -> Optional[str]:
    """Return why a ``/clock`` message is not a valid time, or None if it is one."""
    sec, nanosec = msg.clock.sec, msg.clock.nanosec
    if sec < 0:
        return f'/clock message ignored: clock.sec {sec} s is before time zero'
    if nanosec >= 1_000_000_000:
        return f'/clock message ignored: clock.nanosec {nanosec} ns is not below 1e9 ns'
    return None


def check_clock_messages(node, on_rejected: Callable[[str], None]) -> bool:
    """
    Pass only valid ``/clock`` messages to the node's TimeSource; False if it has none.

    rclpy's TimeSource subscribes to ``/clock`` when ``use_sim_time`` is true; a negative time
    raises in its callback and ends the executor's spin. The callback is wrapped so that
    :func:`clock_problem` rejects such a message first and ``on_rejected(reason)`` is told.
    """
    for sub in node.subscriptions:
        if sub.msg_type is not ClockMsg:
            continue
        take = sub.callback

        def checked(msg: ClockMsg) -> None:
            reason = clock_problem(msg)
            if reason is None:
                take(msg)
            else:
                on_rejected(reason)
        sub.callback = checked
        return True
    return False


class LockstepTicker:
    """
    Ticks of a ``use_sim_time`` node: when ``/clock`` moves, on a timer, and until caught up.

    :param node: the node (its ROS clock follows ``/clock``)
    :param period_s: timer period on the ROS clock, s
    :param tick: ``tick() -> bool``: True if steps up to the clock are still due
    :param each_second: called once a second of steady time (the diagnostics)
    :param on_bad_clock: ``on_bad_clock(reason)`` for each rejected ``/clock`` message
    """

    def __init__(self, node, period_s: float, tick: Callable[[], bool],
                 each_second: Callable, on_bad_clock: Callable[[str], None]) -> None:
        self._tick = tick
        check_clock_messages(node, on_bad_clock)
        node.create_timer(period_s, self._on_tick)
        # Another tick, after whatever else the executor has ready, while steps are due.
        self._more = node.create_guard_condition(self._on_tick)
        node.create_timer(1.0, each_second, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._node = node
        self._jump = None

    def start(self) -> None:
        """
        Tick the moment /clock moves, not only when the executor next wakes for the timer.

        The jump callback runs inside the clock update; a tick that finds no whole step due does
        nothing, so the callback and the timer never double-step.
        """
        self._jump = self._node.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1),
                          min_backward=Duration(nanoseconds=-1), on_clock_change=True),
            post_callback=lambda _jump: self._on_tick())

    def stop(self, timeout_s: float) -> bool:
        """Unregister the clock jump callback (the executor's callbacks end with the node)."""
        if self._jump is not None:
            self._jump.unregister()
            self._jump = None
        return True

    def _on_tick(self) -> None:
        if self._tick():
            self._more.trigger()
