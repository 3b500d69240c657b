"""
traffic_node: a stream of vehicles on one road, every tyre load of every step in one message.

Reads a traffic description (``traffic_file``, docs/traffic.md): lanes, vehicle classes of the
fleet presets, speeds and arrivals. Drives the road of ``road/profile`` (as vehicle_node) or of
a road spec. Vehicles enter in their quasi-static state and leave at their lane's exit; each
equals its own single-vehicle run (``core.traffic.TrafficSim``). Publishes, stamped with the
simulation time of the step (docs/traffic_node.md has every field):

* ``contact/loads`` (sensor_msgs/PointCloud2), every step: one point per tyre on the road;
* ``traffic/vehicles`` (std_msgs/String, JSON, latched), when vehicles enter or leave: the
  vehicles on the road then, with their wheels and parameters;
* ``/diagnostics`` (1 Hz); optionally per-vehicle wrench and point topics.

Real time or, with ``use_sim_time``, lockstep with ``/clock``: the tickers, the step scheduler
and the step contract of vehicle_node (every step of every tyre is published). In lockstep, with
``worker_process`` (the default), the steps are computed in a second process while the node
publishes (``ros.traffic_engine``).
"""
from __future__ import annotations

import json
import sys
import threading
import time

from .core.clock import StepScheduler
from .ros.node_main import NodeFailure, run_node
from .ros.parameters import ParameterBinding
from .ros.road_input import road_summary, RoadInput
from .ros.ticked_node import TickedNode
from .ros.traffic_config import build_settings, check_road, TABLE
from .ros.traffic_diagnostics import TrafficDiagnostics, TrafficRunState
from .ros.traffic_engine import LocalTraffic, StepRecord, TrafficCounts, WorkerError, \
    WorkerTraffic
from .ros.traffic_messages import vehicles_text
from .ros.traffic_topics import TrafficTopics
from .vehicle_node import keep_use_sim_time, steps_per_tick


class TrafficNode(TickedNode):
    """Many vehicles on one road: parameters -> core TrafficSim -> one cloud per step."""

    def __init__(self, **kwargs) -> None:
        super().__init__('traffic_node', **kwargs)
        self._params = ParameterBinding(self, TABLE, build_settings, typed=True)
        config, self.settings = self._params.config, self._params.built
        self.dt, self.unilateral = config.dt, config.tyres == 'unilateral'
        sim_time = self.get_parameter('use_sim_time').value
        self.add_on_set_parameters_callback(keep_use_sim_time(sim_time, 'traffic_node'))
        per_tick = steps_per_tick(config, sim_time)
        self._scheduler = StepScheduler(
            round(config.dt * 1e9), config.max_steps_per_tick, round(config.max_lag * 1e9),
            late_threshold=2 ** 62 if sim_time else per_tick)
        self._diagnostics = TrafficDiagnostics(f'{self.get_fully_qualified_name()}: traffic',
                                               self._scheduler, not sim_time)
        self._topics = TrafficTopics(self, config)
        self._road = self.settings.road
        # Lockstep may compute ahead in a worker; real time and per-vehicle topics in the node.
        self._engine = (WorkerTraffic() if sim_time and config.worker_process
                        and self._topics.per_vehicle is None else LocalTraffic())
        self._last: StepRecord | None = None
        self._records: dict[int, str] = {}
        self._restarts = self._rejected_clocks = 0
        # Ticks, diagnostics and new roads come from up to three threads: one lock keeps every
        # tick atomic with respect to the others.
        self._lock = threading.Lock()
        self._roads = (RoadInput(self, self._check_road, self._use_road)
                       if self._road is None else None)
        self._ticker = self._make_ticker(config, sim_time, per_tick)
        desc = self.settings.description
        self.get_logger().info(
            f'traffic of {self.settings.path}: {len(desc.lanes)} lanes, classes '
            f'{", ".join(c.name for c in desc.classes)}, seed {desc.seed}, dt {self.dt:g} s'
            f'{"" if self._topics.fast else ", plain messages"}'
            f'{", steps in a worker process" if isinstance(self._engine, WorkerTraffic) else ""}; '
            + ('waiting for road/profile' if self._road is None
               else f'road {self.settings.road_spec}'))
        self._ticker.start()

    # -- road ------------------------------------------------------------------------------
    def _check_road(self, road) -> None:
        check_road(self.settings.description, road)

    def _use_road(self, road) -> None:
        with self._lock:
            first = self._road is None
            self._road = road
            # The next tick starts the traffic afresh on it (every vehicle at its entry).
            self._scheduler.restart()
        self.get_logger().info(
            f'road {"received" if first else "replaced, traffic restarts"}: {road_summary(road)}')

    # -- integration -----------------------------------------------------------------------
    def _grid_position(self):
        """(origin_ns, sim_ns) of the running traffic for the real-time ticker, else None."""
        sim = self._scheduler.sim_time_ns
        return None if sim is None or self._road is None else (self._scheduler.origin_ns, sim)

    def _on_tick(self, now_ns: int | None = None, target_ns: int | None = None) -> bool:
        """Run the steps due at ``now_ns`` (else the clock once locked); True if more are due."""
        with self._lock:
            if now_ns is None:
                # The time once the lock is held: a callback may have held it a while (the
                # first road builds the model), and a stale time would start the run late.
                now_ns = self.get_clock().now().nanoseconds
            if self._road is None:
                return False
            if target_ns is not None and self._last is not None:
                self._diagnostics.wake.add(now_ns - target_ns)
            try:
                self._follow(self._scheduler.plan(now_ns), 'traffic')
            except WorkerError as exc:
                raise NodeFailure(str(exc)) from None
            return now_ns - self._scheduler.sim_time_ns >= self._scheduler.dt_ns

    def _start(self, clock_went_back: bool) -> None:
        """Start the traffic afresh: its first step at the scheduler's origin."""
        if self._last is not None:
            self._restarts += 1
            if self._topics.per_vehicle is not None:
                self._topics.per_vehicle.clear()
        if clock_went_back:
            self.get_logger().warning('clock jumped backwards: traffic restarted (every '
                                      'vehicle from its description again)')
        costs, t_a = self._diagnostics.costs, time.perf_counter()
        record = self._engine.start(self.settings.description, self._road, self.dt,
                                    self.unilateral)
        costs.integration += time.perf_counter() - t_a
        self._records = {}
        self._publish_step(self._scheduler.origin_ns, record)

    def _run_steps(self, steps: int) -> None:
        dt_ns, costs, perf = self._scheduler.dt_ns, self._diagnostics.costs, time.perf_counter
        t_ns = self._scheduler.sim_time_ns - steps * dt_ns
        # One record per step (the steps of one tick share a road lookup).
        stepping = self._engine.run(steps)
        for _ in range(steps):
            t_a = perf()
            record = next(stepping)
            costs.integration += perf() - t_a
            t_ns += dt_ns
            self._publish_step(t_ns, record)

    def _publish_step(self, t_ns: int, record: StepRecord) -> None:
        """Publish the step ``t_ns``: the vehicle list if it changed, the cloud (timed)."""
        costs, perf, topics = self._diagnostics.costs, time.perf_counter, self._topics
        self._last = record
        t_a = perf()
        if record.entered or record.left:
            self._announce(t_ns, record)
        cloud = topics.pack_loads(record.points, t_ns)
        t_b = perf()
        topics.publish_loads(cloud)
        if topics.per_vehicle is not None:
            topics.per_vehicle.step(self._engine.sim, record.points, t_ns)
        costs.messages += t_b - t_a
        costs.publishing += perf() - t_b
        costs.steps += 1

    def _announce(self, t_ns: int, record: StepRecord) -> None:
        """Publish the vehicles on the road at step ``t_ns`` (some entered or left)."""
        for vid in record.left:
            self._records.pop(vid, None)
        for entry in record.entered:
            entry['entry_stamp_ns'] = t_ns
            # Ids grow in order of entry: the records stay in id order.
            self._records[entry['id']] = json.dumps(entry)
        self._topics.publish_vehicles(vehicles_text(
            t_ns, self._scheduler.origin_ns, self.dt, self._records,
            [entry['id'] for entry in record.entered], record.left))

    # -- diagnostics -----------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        with self._lock:
            status = self._diagnostics.status(self._run_state())
        self._topics.publish_diagnostics(status, self.get_clock().now().nanoseconds)
        held = None if self._roads is None else self._roads.summary()
        if held is not None:
            self.get_logger().warning(held)

    def _run_state(self) -> TrafficRunState:
        c = TrafficCounts() if self._last is None else self._last.counts
        return TrafficRunState(
            waiting=self._road is None, on_road=c.on_road, tyres=c.tyres, entered=c.entered,
            left=c.left, lift_offs=c.lift_offs, restarts=self._restarts,
            rejected_roads=0 if self._roads is None else self._roads.rejected,
            rejected_clocks=self._rejected_clocks)

    def destroy_node(self) -> None:
        """Stop the ticks, end the worker process (if any), destroy the node."""
        super().destroy_node()
        self._engine.close()


def main(args=None) -> int:
    """Entry point of ``ros2 run vload_ros traffic_node``; returns the exit code."""
    return run_node(TrafficNode, 'traffic_node', args)


if __name__ == '__main__':
    sys.exit(main())
