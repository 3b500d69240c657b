"""Driving a vehicle model along a road step by step: the integrator of the nodes.

The batch path (``batch.py``) uses the same ``DiscreteModel`` and the same road evaluation, so a
node streams the numbers the batch tool computes. Time starts at t = 0 with the front (or only) tyre
at chainage ``start_x`` and the model at rest in static equilibrium.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .discretize import DiscreteModel, discretize
from .models import VehicleModel


def check_speed(speed: float) -> float:
    """Return ``speed`` (m/s) as float if it is a valid vehicle speed, else raise ValueError."""
    speed = float(speed)
    if not np.isfinite(speed) or speed < 0.0 or speed > 200.0:
        raise ValueError(f'speed (m/s) must be in [0, 200] m/s, got {speed!r}')
    return speed


class OutputMap:
    """Algebraic outputs of a model from state and road input (exact at the sample instants)."""

    def __init__(self, model: VehicleModel) -> None:
        n = model.n_dof
        self.model = model
        minv = np.linalg.inv(model.M) if n else np.zeros((0, 0))
        # x'' = M^-1 (-K x - C x' + K_y y + C_y y'); as one matrix on [x, x', y, y'].
        self.accel = np.hstack([-minv @ model.K, -minv @ model.C, minv @ model.K_y,
                                minv @ model.C_y])
        k, c, r = model.tyre_k, model.tyre_c, model.R
        # Fdyn = k (y - R x) + c (y' - R x'); as one matrix on [x, x', y, y'].
        self.force = np.hstack([-k[:, None] * r, -c[:, None] * r, np.diag(k), np.diag(c)])


@dataclasses.dataclass
class StepOutputs:
    """Outputs at the current step; arrays are reused between steps (copy to keep them).

    Attributes:
        t: simulation time, s.
        x, xdot, xddot: DOF displacements (m, rad), velocities (m/s, rad/s), accelerations.
        wheel_x: tyre contact chainage, m.  wheel_y: road elevation there, m.
        wheel_ydot: time derivative of the road elevation under the tyre, m/s.
        force: contact force F >= 0, N (compression positive).  force_dyn: dynamic part, N.
        contact: True where the tyre presses on the road (F_static + F_dyn > 0).
        speed: vehicle speed, m/s.  cg_x: chainage of the centre of gravity, m.
    """

    t: float
    x: np.ndarray
    xdot: np.ndarray
    xddot: np.ndarray
    wheel_x: np.ndarray
    wheel_y: np.ndarray
    wheel_ydot: np.ndarray
    force: np.ndarray
    force_dyn: np.ndarray
    contact: np.ndarray
    speed: float
    cg_x: float


class Stepper:
    """Advance one model along one road in fixed steps of ``dt``; the nodes' integrator.

    The recurrence is precomputed once (``discretize``); a step costs one small matrix-vector
    product plus two road evaluations per tyre, with no allocation.
    """

    def __init__(self, model: VehicleModel, road, speed: float, dt: float,
                 start_x: float = 0.0) -> None:
        self.model = model
        self.discrete: DiscreteModel = discretize(model, dt)
        self.dt = self.discrete.dt
        self.road = road
        self._outmap = OutputMap(model)
        self._offsets = np.asarray(model.wheel_offsets, dtype=float)
        self._offset_list = [float(a) for a in model.wheel_offsets]
        n2, w2 = 2 * model.n_dof, 2 * model.n_wheels
        # One buffer z = [s, u_k, u_{k+1}] (state [x, x'], road input [y, y'] now and next), so a
        # step is one matrix-vector product and the outputs read [s, u_k] as a contiguous view.
        self._z = np.zeros(n2 + 2 * w2)
        self._state = self._z[:n2]
        self._u = self._z[n2:n2 + w2]
        self._u_next = self._z[n2 + w2:]
        self._xu = self._z[:n2 + w2]
        self._next_state = np.zeros(n2)
        self._step_matrix = np.ascontiguousarray(self.discrete.step_matrix)
        self._speed = check_speed(speed)
        self.start_x = float(start_x)
        self.reset()

    # -- state -----------------------------------------------------------------------------
    def reset(self, t: float = 0.0, front_x: float | None = None) -> None:
        """Return to rest (static equilibrium) at time ``t`` with the front tyre at ``front_x``."""
        self.step_count = 0
        self._t0 = float(t)
        self._ref_x = self.start_x if front_x is None else float(front_x)
        self._ref_step = 0
        self._state[:] = 0.0
        self._eval_road(self._u, self._front_x(0))

    @property
    def t(self) -> float:
        """Simulation time of the current state, s."""
        return self._t0 + self.step_count * self.dt

    @property
    def state(self) -> np.ndarray:
        """Current state [x, x'] (read-only view)."""
        view = self._state.view()
        view.setflags(write=False)
        return view

    @property
    def speed(self) -> float:
        """Vehicle speed, m/s."""
        return self._speed

    def set_speed(self, speed: float) -> None:
        """Change the speed from the current step on (m/s); the chainage stays continuous."""
        speed = check_speed(speed)
        front = self._front_x(self.step_count)
        self._speed = speed
        self.relocate(front)

    def relocate(self, front_x: float) -> None:
        """Move the front tyre to chainage ``front_x`` (m) from the current step on, state kept."""
        self._ref_x = float(front_x)
        self._ref_step = self.step_count
        self._eval_road(self._u, self._ref_x)

    def set_road(self, road) -> None:
        """Drive on a new road from the current step on (state kept)."""
        self.road = road
        self._eval_road(self._u, self._front_x(self.step_count))

    def front_x(self) -> float:
        """Chainage of the front (or only) tyre at the current step, m."""
        return self._front_x(self.step_count)

    # -- stepping --------------------------------------------------------------------------
    def _front_x(self, step: int) -> float:
        # Computed from a reference point, not accumulated, so that the chainage matches the batch
        # path bit for bit and carries no round-off drift over hours.
        return self._ref_x + self._speed * ((step - self._ref_step) * self.dt)

    def _eval_road(self, out: np.ndarray, front_x: float) -> None:
        # Scalar calls: a road evaluates one Python float faster than a small array.
        elevation, slope = self.road.elevation, self.road.slope
        speed, w = self._speed, len(self._offset_list)
        for j, offset in enumerate(self._offset_list):
            x = front_x + offset
            out[j] = elevation(x)
            out[w + j] = speed * slope(x)

    def step(self) -> None:
        """Advance the model by one step ``dt``."""
        self._eval_road(self._u_next, self._front_x(self.step_count + 1))
        if self._state.size:
            np.dot(self._step_matrix, self._z, out=self._next_state)
            self._state[:] = self._next_state
        self._u[:] = self._u_next
        self.step_count += 1

    def outputs(self, out: StepOutputs | None = None) -> StepOutputs:
        """Outputs at the current step (into ``out`` if given, reusing its arrays)."""
        m = self.model
        n, w = m.n_dof, m.n_wheels
        xu = self._xu
        front = self._front_x(self.step_count)
        if out is None:
            out = StepOutputs(0.0, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(w), np.zeros(w),
                              np.zeros(w), np.zeros(w), np.zeros(w), np.ones(w, dtype=bool),
                              0.0, 0.0)
        out.t = self.t
        out.x[:] = self._state[:n]
        out.xdot[:] = self._state[n:]
        np.matmul(self._outmap.accel, xu, out=out.xddot)
        np.add(front, self._offsets, out=out.wheel_x)
        out.wheel_y[:] = self._u[:w]
        out.wheel_ydot[:] = self._u[w:]
        np.matmul(self._outmap.force, xu, out=out.force_dyn)
        np.add(m.static_loads, out.force_dyn, out=out.force)
        np.greater(out.force, 0.0, out=out.contact)
        np.maximum(out.force, 0.0, out=out.force)
        out.speed = self._speed
        out.cg_x = front + m.cg_offset
        return out
