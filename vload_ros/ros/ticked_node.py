"""
The base of the nodes that step a model on a tick: vehicle_node and traffic_node.

:class:`TickedNode` makes the ticker (``ros.ticker``: a real-time thread on the step grid, or
lockstep with ``/clock`` under ``use_sim_time``), counts the rejected ``/clock`` messages and
stops the ticks before the node is destroyed. A subclass provides ``_scheduler`` (its
``StepScheduler``), ``_lock``, ``_rejected_clocks`` and the three callbacks the tickers call:
``_on_tick(now_ns, target_ns) -> bool``, ``_grid_position() -> (origin_ns, sim_ns) | None`` and
``_publish_diagnostics()``. :meth:`TickedNode._follow` carries out a scheduler's plan with the
subclass's ``_start(clock_went_back)`` and ``_run_steps(steps)``.
"""
from __future__ import annotations

from rclpy.node import Node

from .ticker import LockstepTicker, RealTimeTicker
from ..core.clock import TickKind


class TickedNode(Node):
    """A node whose steps come from a ticker (see the module docstring)."""

    #: How long destroy_node waits for the real-time tick thread to end, s.
    STOP_TIMEOUT_S = 2.0

    def _make_ticker(self, config, sim_time: bool, per_tick: int):
        """Return the ticker of ``config`` (publish_rate, tick tuning): lockstep or real time."""
        if sim_time:
            return LockstepTicker(self, 1.0 / config.publish_rate, self._on_tick,
                                  self._publish_diagnostics, self._on_bad_clock)
        return RealTimeTicker(
            per_tick * self._scheduler.dt_ns, self._grid_position, self._on_tick,
            self._publish_diagnostics, self.get_logger(), self.context.ok,
            config.tick_cpu, config.tick_priority, config.cpu_dma_latency)

    def _follow(self, plan, what: str) -> None:
        """Start, restart or step as the scheduler's ``plan`` says (``what``: in the warning)."""
        if plan.kind is TickKind.START or plan.kind is TickKind.RESET:
            self._start(plan.kind is TickKind.RESET)
            return
        if plan.kind is TickKind.SKIP:
            self.get_logger().warning(
                f'{plan.skipped} steps ({plan.skipped * self._scheduler.dt_ns * 1e-9:.3f} s) '
                f'skipped: the {what} fell behind the clock by more than max_lag')
        if plan.steps:
            self._run_steps(plan.steps)

    def destroy_node(self) -> None:
        """
        Stop the ticks, then destroy the node.

        If the tick thread does not end within STOP_TIMEOUT_S, the node's publishers and
        subscriptions are not destroyed under it: they stay until the process exits.
        """
        if not self._ticker.stop(self.STOP_TIMEOUT_S):
            self.get_logger().error(
                f'the tick thread did not stop within {self.STOP_TIMEOUT_S:g} s: the node is '
                'not destroyed under it (its entities go with the process)')
            return
        super().destroy_node()

    def _on_bad_clock(self, reason: str) -> None:
        with self._lock:
            self._rejected_clocks += 1
        self.get_logger().warning(reason, throttle_duration_sec=5.0)
