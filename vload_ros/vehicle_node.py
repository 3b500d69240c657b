"""
vehicle_node: drive a vehicle model along the published road and stream its tyre loads.

Subscribes ``road/profile`` (sensor_msgs/PointCloud2, see roughness_node). Publishes, stamped
with the simulation time of the state (see README "vehicle_node" for every field and sign):
``contact/<wheel>/wrench``, ``contact/<wheel>/point`` (every integrated step),
``contact/footprint`` (optional), ``body/joint_states``, ``body/accel``, ``odom`` (once per tick)
and ``/diagnostics`` (1 Hz).

Each tick advances the model from its last simulated time to now in whole steps ``dt``
(``vload_ros.core.clock.StepScheduler``): with ``use_sim_time`` in lockstep with ``/clock``,
without it in real time (``ros.ticker``).
"""
from __future__ import annotations

import math
import sys
import threading
import time

from rcl_interfaces.msg import SetParametersResult

from .core.clock import StepScheduler
from .core.models import build_model
from .core.road import per_track, PeriodicRoad, Road
from .core.stepper import Stepper
from .core.vehicles import DEFAULT_PRESET, vehicle_params
from .ros.diagnostics import RunState, VehicleDiagnostics
from .ros.node_main import run_node
from .ros.parameters import ParameterBinding
from .ros.road_input import road_summary, RoadInput
from .ros.ticked_node import TickedNode
from .ros.vehicle_config import (build_runtime, check_road_fits, node_table, STRUCTURE,
                                 vehicle_overrides)
from .ros.vehicle_info import vehicle_info
from .ros.vehicle_topics import VehicleTopics


def steps_per_tick(config, sim_time: bool) -> int:
    """
    Return the steps of one tick at ``publish_rate`` (whole steps, at least one).

    Real time: a tick every whole number of steps, just after the last of them is due, so a
    tick's work never waits for its own deadline. That number must fit in one tick.
    """
    steps = max(1, round(1.0 / (config.publish_rate * config.dt)))
    if not sim_time and steps > config.max_steps_per_tick:
        raise ValueError(
            f'publish_rate {config.publish_rate:g} Hz at dt {config.dt:g} s needs {steps} steps '
            f'per tick, more than max_steps_per_tick {config.max_steps_per_tick}: raise '
            'publish_rate (Hz) or max_steps_per_tick')
    return steps


def keep_use_sim_time(sim_time: bool, node_name: str = 'vehicle_node'):
    """
    Return an on-set callback refusing any change of ``use_sim_time``.

    The clock decides the scheduling (lockstep or real time) and the step origin: switching it
    at run time would jump the model by decades. rclpy's TimeSource switches the clock in its
    own on-set callback; a later-added one runs first.
    """
    def on_set(params):
        for p in params:
            if p.name == 'use_sim_time' and p.value != sim_time:
                return SetParametersResult(
                    successful=False,
                    reason=f'use_sim_time is read-only in {node_name} (set it at start-up)')
        return SetParametersResult(successful=True)
    return on_set


class VehicleNode(TickedNode):
    """A vehicle on the road: parameters -> core model and Stepper -> ROS topics."""

    def __init__(self, **kwargs) -> None:
        super().__init__('vehicle_node', **kwargs)
        config = self._config = self._declare_parameters()
        self.dt, self.start_x, self.track_y = config.dt, config.start_x, config.track_y
        self.unilateral = config.tyres == 'unilateral'
        sim_time = self.get_parameter('use_sim_time').value
        self.add_on_set_parameters_callback(keep_use_sim_time(sim_time))
        per_tick = steps_per_tick(config, sim_time)
        self._scheduler = StepScheduler(
            round(config.dt * 1e9), config.max_steps_per_tick, round(config.max_lag * 1e9),
            # "Late" (a tick that found more than its steps due) only means something in real
            # time.
            late_threshold=2 ** 62 if sim_time else per_tick)
        self._diagnostics = VehicleDiagnostics(f'{self.get_fully_qualified_name()}: vehicle',
                                               self.model, self._scheduler, not sim_time)
        self._topics = VehicleTopics(self, self.model, config, self._diagnostics.costs)
        self._road: Road | None = None
        self._stepper: Stepper | None = None
        self._stopped = False
        # Lift-offs of earlier runs (the Stepper's own counters restart with a reset).
        self._lift_offs = [0] * self.model.n_wheels
        self._laps = self._rejected_clocks = 0
        # Ticks, diagnostics, parameter changes and new roads may come from two threads: one lock
        # keeps every tick atomic with respect to them.
        self._lock = threading.Lock()
        self._roads = RoadInput(self, self._check_road, self._on_road)
        self._params.activate(self._apply)
        self._ticker = self._make_ticker(config, sim_time, per_tick)
        self.get_logger().info(
            f'{self.model.kind} vehicle, wheels {", ".join(self.model.wheel_names)}, '
            f'static loads {", ".join(f"{f:.1f}" for f in self.model.static_loads)} N, '
            f'dt {self.dt:g} s, speed {self._runtime.speed:g} m/s'
            f'{"" if self._topics.fast else ", plain messages"}; waiting for road/profile')
        self._ticker.start()

    def _declare_parameters(self):
        """Declare the structure, then the model's parameters; build the model; return config."""
        structure = STRUCTURE.declare(self)
        preset = structure.preset or None
        self._params = ParameterBinding(
            self, node_table(vehicle_params(structure.model, preset)), self._build_runtime,
            typed=True)
        values, table = self._params.values, self._params.table
        self.model = build_model(structure.model, vehicle_params(
            structure.model, preset, vehicle_overrides(values)))
        self._vehicle = {'vehicle_name': preset or DEFAULT_PRESET[structure.model],
                         'overrides': {k: v for k, v in vehicle_overrides(values).items()
                                       if v != table[f'vehicle.{k}'].default}}
        return self._params.config

    # -- parameters ------------------------------------------------------------------------
    def _build_runtime(self, config):
        """Validate a change: the runtime settings, and that the road in use still fits them."""
        runtime = build_runtime(config)
        road = getattr(self, '_road', None)
        if road is not None:
            self._check_road(road, runtime)
        return runtime

    def _check_road(self, road: Road, runtime=None) -> None:
        """Raise ValueError unless ``road`` fits ``runtime`` (default: the settings in force)."""
        check_road_fits(road.x_end - road.x_start, -float(self.model.wheel_offsets[-1]),
                        runtime or self._runtime, self.dt)

    def _apply(self, runtime) -> None:
        if runtime.footprint_enabled:
            self._topics.prepare_footprint()     # before a tick can ask for a footprint
        with self._lock:
            old = getattr(self, '_runtime', None)
            self._runtime = runtime
            if self._stepper is not None:
                if self._stepper.speed != runtime.speed:
                    self._stepper.set_speed(runtime.speed)
                if old is not None and old.end_of_road != runtime.end_of_road:
                    self._stepper.set_road(self._driven_road())
        if runtime != old:
            self._publish_info()

    def _publish_info(self) -> None:
        """Publish ``vehicle/info`` for the settings and the road in use now."""
        self._topics.publish_info(vehicle_info(self.model, self._config, self._runtime,
                                               road_info=self._roads.info, **self._vehicle))

    # -- road ------------------------------------------------------------------------------
    def _on_road(self, road: Road) -> None:
        with self._lock:
            self._use_road(road)
        self._publish_info()      # with the new road's spec

    def _driven_road(self):
        # With wrap the tyres drive the periodic continuation (of each track), so the rear tyre
        # sees the end of the previous lap when the front one has wrapped (seamless on ISO 8608
        # roads).
        if self._runtime.end_of_road == 'wrap':
            return per_track(self._road, PeriodicRoad)
        return self._road

    def _use_road(self, road: Road) -> None:
        first = self._road is None
        self._road = road
        if first:
            # Each tyre reads the track at track_y + its wheel_lateral (core Stepper).
            self._stepper = Stepper(self.model, self._driven_road(), self._runtime.speed, self.dt,
                                    self.start_x, unilateral=self.unilateral,
                                    initial_state=self._runtime.initial_state,
                                    track_y=self.track_y)
            self._scheduler.restart()
        else:
            self._stepper.set_road(self._driven_road())
            if self._stopped:
                # Stopped at the end of the old road: start afresh at start_x on the new one.
                self._stopped = False
                self._scheduler.restart()
        self.get_logger().info(f'road {"received" if first else "replaced"}: {road_summary(road)}')

    # -- integration -----------------------------------------------------------------------
    def _running(self) -> bool:
        return self._stepper is not None and not self._stopped

    def _grid_position(self):
        """(origin_ns, sim_ns) of the running model for the real-time ticker, else None."""
        sim = self._scheduler.sim_time_ns
        return None if sim is None or not self._running() else (self._scheduler.origin_ns, sim)

    def _on_tick(self, now_ns: int | None = None, target_ns: int | None = None) -> bool:
        """Run the steps due at ``now_ns`` (else the clock once locked); True if more are due."""
        with self._lock:
            if now_ns is None:
                # The time once the lock is held: a callback may have held it a while (the
                # first road builds the model), and a stale time would start the run late.
                now_ns = self.get_clock().now().nanoseconds
            if target_ns is not None and self._running():
                self._diagnostics.wake.add(now_ns - target_ns)
            self._tick(now_ns)
            sim = self._scheduler.sim_time_ns
            return self._running() and sim is not None and now_ns - sim >= self._scheduler.dt_ns

    def _tick(self, now_ns: int) -> None:
        if self._running():
            self._follow(self._scheduler.plan(now_ns), 'model')

    def _start(self, clock_went_back: bool) -> None:
        # Every (re)start (first road, new road after a stop, backward clock jump) takes the
        # initial_state in force now: a runtime change of it applies here.
        initial_state = self._runtime.initial_state
        if clock_went_back:
            self.get_logger().warning(
                'clock jumped backwards: vehicle reset to '
                f'{"rest" if initial_state == "rest" else "its quasi-static state"} at start_x')
        stepper = self._stepper
        self._lift_offs = [a + b for a, b in zip(self._lift_offs, stepper.lift_offs)]
        stepper.reset(front_x=self.start_x, initial_state=initial_state)
        values = stepper.output_values()
        self._topics.publish_loads(values, self._scheduler.origin_ns)
        self._topics.publish_body(values, self._scheduler.origin_ns,
                                  self._runtime.footprint_enabled)

    def _run_steps(self, steps: int) -> None:
        stepper, dt_ns, costs = self._stepper, self._scheduler.dt_ns, self._diagnostics.costs
        t_ns = self._scheduler.sim_time_ns - steps * dt_ns
        perf = time.perf_counter
        published = values = None
        for _ in range(steps):
            t_a = perf()
            stepper.step()
            t_ns += dt_ns
            # Past the end: wrap the chainage first (published chainages stay on the road), or
            # stop without publishing a state beyond it.
            if self._end_of_road():
                costs.integration += perf() - t_a
                break
            values = stepper.output_values()
            costs.integration += perf() - t_a
            self._topics.publish_loads(values, t_ns)
            published = t_ns
        if published is not None:
            # The body topics carry the state of the last step whose loads were published.
            self._topics.publish_body(values, published, self._runtime.footprint_enabled)

    def _end_of_road(self) -> bool:
        road, stepper = self._road, self._stepper
        if stepper.front_x() <= road.x_end:
            return False
        if self._runtime.end_of_road == 'wrap':
            # Whole laps back onto the road (more than one only for a start beyond its end).
            length = road.x_end - road.x_start
            laps = math.floor((stepper.front_x() - road.x_start) / length)
            stepper.relocate(stepper.front_x() - laps * length)
            self._laps += laps
            return False
        self._stopped = True
        self.get_logger().warning('end of road reached: vehicle stopped (end_of_road=stop)')
        return True

    # -- diagnostics -----------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        with self._lock:
            status = self._diagnostics.status(self._run_state())
            held = self._roads.summary()
        self._topics.publish_diagnostics(status, self.get_clock().now().nanoseconds)
        if held is not None:
            self.get_logger().warning(held)

    def _run_state(self) -> RunState:
        lift_offs = list(self._lift_offs)
        if self._stepper is not None:
            # Counted by the Stepper at the located instants, so flights between samples count.
            lift_offs = [a + b for a, b in zip(lift_offs, self._stepper.lift_offs)]
        return RunState(
            waiting=self._stepper is None, stopped=self._stopped,
            road_left_m=(float('nan') if self._stepper is None
                         else self._road.x_end - self._stepper.front_x()),
            speed=self._runtime.speed, laps=self._laps, rejected_roads=self._roads.rejected,
            rejected_clocks=self._rejected_clocks, lift_offs=tuple(lift_offs))


def main(args=None) -> int:
    """Entry point of ``ros2 run vload_ros vehicle_node``; returns the exit code."""
    return run_node(VehicleNode, 'vehicle_node', args)


if __name__ == '__main__':
    sys.exit(main())
