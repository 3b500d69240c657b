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
and the step contract of vehicle_node (every step of every tyre is published).
"""
from __future__ import annotations

import json
import sys
import threading
import time

from .core.clock import StepScheduler, TickKind
from .core.traffic import TrafficSim, vehicle_record
from .ros.node_main import run_node
from .ros.parameters import ParameterBinding
from .ros.road_input import road_summary, RoadInput
from .ros.ticked_node import TickedNode
from .ros.traffic_config import build_settings, check_road, TABLE
from .ros.traffic_diagnostics import TrafficDiagnostics, TrafficRunState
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
        self._sim: TrafficSim | None = None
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
            f'{"" if self._topics.fast else ", plain messages"}; '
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
            if target_ns is not None and self._sim is not None:
                self._diagnostics.wake.add(now_ns - target_ns)
            plan = self._scheduler.plan(now_ns)
            if plan.kind is TickKind.START or plan.kind is TickKind.RESET:
                self._start(plan.kind is TickKind.RESET)
            else:
                if plan.kind is TickKind.SKIP:
                    self.get_logger().warning(
                        f'{plan.skipped} steps ({plan.skipped * self.dt:.3f} s) skipped: the '
                        'traffic fell behind the clock by more than max_lag')
                self._run_steps(plan.steps)
            return now_ns - self._scheduler.sim_time_ns >= self._scheduler.dt_ns

    def _start(self, clock_went_back: bool) -> None:
        """Start the traffic afresh: its first step at the scheduler's origin."""
        if self._sim is not None:
            self._restarts += 1
            if self._topics.per_vehicle is not None:
                self._topics.per_vehicle.clear()
        if clock_went_back:
            self.get_logger().warning('clock jumped backwards: traffic restarted (every '
                                      'vehicle from its description again)')
        self._sim = TrafficSim(self.settings.description, self._road, self.dt, self.unilateral)
        self._records = {}
        self._publish_step(self._scheduler.origin_ns)

    def _run_steps(self, steps: int) -> None:
        sim, dt_ns, costs = self._sim, self._scheduler.dt_ns, self._diagnostics.costs
        t_ns = self._scheduler.sim_time_ns - steps * dt_ns
        perf = time.perf_counter
        # One iteration of TrafficSim.run per step (steps of one tick share a road lookup).
        stepping = sim.run(steps)
        for _ in range(steps):
            t_a = perf()
            next(stepping)
            costs.integration += perf() - t_a
            t_ns += dt_ns
            self._publish_step(t_ns)

    def _publish_step(self, t_ns: int) -> None:
        """Publish the step ``t_ns``: the vehicle list if it changed, the cloud (timed)."""
        sim, costs, perf, topics = self._sim, self._diagnostics.costs, time.perf_counter, \
            self._topics
        t_a = perf()
        if sim.entered or sim.left:
            self._announce(t_ns)
        t_b = perf()
        loads = sim.loads()
        t_c = perf()
        cloud = topics.pack_loads(loads, t_ns)
        t_d = perf()
        topics.publish_loads(cloud, loads, t_ns)
        costs.integration += t_c - t_b
        costs.messages += (t_b - t_a) + (t_d - t_c)
        costs.publishing += perf() - t_d
        costs.steps += 1

    def _announce(self, t_ns: int) -> None:
        """Publish the vehicles on the road at step ``t_ns`` (some entered or left)."""
        sim, desc, per_vehicle = self._sim, self.settings.description, self._topics.per_vehicle
        for v in sim.left:
            self._records.pop(v.vid, None)
            if per_vehicle is not None:
                per_vehicle.remove(v.vid)
        for v in sim.entered:
            record = vehicle_record(v, desc.vclass(v.vclass).preset)
            record['entry_stamp_ns'] = t_ns
            # Ids grow in order of entry: the records stay in id order.
            self._records[v.vid] = json.dumps(record)
            if per_vehicle is not None:
                per_vehicle.add(v)
        self._topics.publish_vehicles(vehicles_text(
            t_ns, self._scheduler.origin_ns, self.dt, self._records,
            [v.vid for v in sim.entered], [v.vid for v in sim.left]))

    # -- diagnostics -----------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        with self._lock:
            status = self._diagnostics.status(self._run_state())
        self._topics.publish_diagnostics(status, self.get_clock().now().nanoseconds)
        held = None if self._roads is None else self._roads.summary()
        if held is not None:
            self.get_logger().warning(held)

    def _run_state(self) -> TrafficRunState:
        sim = self._sim
        return TrafficRunState(
            waiting=self._road is None, on_road=0 if sim is None else sim.size,
            tyres=0 if sim is None else sim.tyres,
            entered=0 if sim is None else sim.entered_total,
            left=0 if sim is None else sim.left_total,
            lift_offs=0 if sim is None else sim.lift_off_events, restarts=self._restarts,
            rejected_roads=0 if self._roads is None else self._roads.rejected,
            rejected_clocks=self._rejected_clocks)


def main(args=None) -> int:
    """Entry point of ``ros2 run vload_ros traffic_node``; returns the exit code."""
    return run_node(TrafficNode, 'traffic_node', args)


if __name__ == '__main__':
    sys.exit(main())
