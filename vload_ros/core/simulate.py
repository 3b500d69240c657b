"""Driving a vehicle model along a road: step by step (nodes) or in batch (vload-sim).

Both paths use the same ``DiscreteModel`` and the same road evaluation, so a node streams the numbers
the batch tool computes. Time starts at t = 0 with the front (or only) tyre at chainage ``start_x``
and the model at rest in static equilibrium.
"""
from __future__ import annotations

import dataclasses
from typing import Iterator

import numpy as np
from scipy.signal import lfilter

from .discretize import DiscreteModel, discretize
from .models import VehicleModel


def _check_speed(speed: float) -> float:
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

    The recurrence is precomputed once (``discretize``); a step costs two small matrix-vector
    products plus two road evaluations per tyre, with no allocation of state arrays.
    """

    def __init__(self, model: VehicleModel, road, speed: float, dt: float,
                 start_x: float = 0.0) -> None:
        self.model = model
        self.discrete: DiscreteModel = discretize(model, dt)
        self.dt = self.discrete.dt
        self.road = road
        self._outmap = OutputMap(model)
        self._offsets = np.asarray(model.wheel_offsets, dtype=float)
        n, w = model.n_dof, model.n_wheels
        self._state = np.zeros(2 * n)
        self._u = np.zeros(2 * w)             # [y, y'] at the current step
        self._u_next = np.zeros(2 * w)
        self._xu = np.zeros(2 * n + 2 * w)    # [x, x', y, y'] scratch for the outputs
        self._speed = _check_speed(speed)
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
        speed = _check_speed(speed)
        self._ref_x = self._front_x(self.step_count)
        self._ref_step = self.step_count
        self._speed = speed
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
        w = self.model.n_wheels
        xs = front_x + self._offsets
        out[:w] = self.road.elevation(xs)
        out[w:] = self._speed * self.road.slope(xs)

    def step(self) -> None:
        """Advance the model by one step ``dt``."""
        self._eval_road(self._u_next, self._front_x(self.step_count + 1))
        if self._state.size:
            d = self.discrete
            self._state[:] = d.Phi @ self._state + d.gamma_now @ self._u + d.gamma_next @ self._u_next
        self._u, self._u_next = self._u_next, self._u
        self.step_count += 1

    def outputs(self, out: StepOutputs | None = None) -> StepOutputs:
        """Outputs at the current step (into ``out`` if given, reusing its arrays)."""
        m = self.model
        n, w = m.n_dof, m.n_wheels
        xu = self._xu
        xu[:2 * n] = self._state
        xu[2 * n:] = self._u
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


# ---------------------------------------------------------------------------------------------
# Batch
# ---------------------------------------------------------------------------------------------

def output_columns(model: VehicleModel) -> list[str]:
    """Column names of a simulation result, in order (the vload-sim CSV/NPZ layout)."""
    cols = ['t']
    for dof in model.dof_names:
        cols += [dof, f'{dof}_dot', f'{dof}_ddot']
    for wheel in model.wheel_names:
        cols += [f'x_{wheel}', f'y_{wheel}', f'F_{wheel}', f'Fdyn_{wheel}', f'contact_{wheel}']
    return cols


@dataclasses.dataclass
class SimulationResult:
    """Time histories of one run; ``data[name]`` per column of ``output_columns``."""

    model: VehicleModel
    dt: float
    speed: float
    data: dict[str, np.ndarray]

    def columns(self) -> dict[str, np.ndarray]:
        """Columns in output order."""
        return {name: self.data[name] for name in output_columns(self.model)}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def t(self) -> np.ndarray:
        """Time, s."""
        return self.data['t']


def _modal(phi: np.ndarray):
    """Diagonalize Phi for the modal recurrence; None if it is too ill-conditioned for it."""
    lam, vec = np.linalg.eig(phi)
    if np.linalg.cond(vec) > 1e6:
        return None
    return lam, vec, np.linalg.inv(vec)


def _recurrence(d: DiscreteModel, s0: np.ndarray, forcing: np.ndarray, modal) -> np.ndarray:
    """States s_1..s_N of s_{k+1} = Phi s_k + r_k for r_0..r_{N-1} (rows of ``forcing``)."""
    if modal is None:
        out = np.empty_like(forcing)
        s = s0.copy()
        phi = d.Phi
        for k in range(forcing.shape[0]):
            s = phi @ s + forcing[k]
            out[k] = s
        return out
    lam, vec, vinv = modal
    # In modal coordinates z = V^-1 s every mode is a first-order recursion z_{k+1} = lam z_k + q_k,
    # which lfilter runs in compiled code.
    q = forcing @ vinv.T
    z0 = vinv @ s0
    zs = np.empty(q.shape, dtype=complex)
    for i, li in enumerate(lam):
        zs[:, i], _ = lfilter([1.0], [1.0, -li], q[:, i], zi=[li * z0[i]])
    return (zs @ vec.T).real


def simulate_chunks(model: VehicleModel, road, speed: float, duration: float, dt: float,
                    start_x: float = 0.0, chunk_steps: int = 1 << 16,
                    method: str = 'fast') -> Iterator[dict[str, np.ndarray]]:
    """Yield the output columns in consecutive chunks of at most ``chunk_steps`` samples.

    The working memory is O(chunk_steps), so arbitrarily long runs can be streamed to a file.
    ``method`` is ``fast`` (modal recurrence in compiled code) or ``step`` (the node's Stepper,
    the reference path).
    """
    speed = _check_speed(speed)
    d = discretize(model, dt)
    if not (np.isfinite(duration) and duration >= 0.0):
        raise ValueError(f'duration (s) must be >= 0 s, got {duration!r}')
    n_steps = int(np.floor(duration / d.dt + 1e-9))
    if method == 'step':
        yield from _chunks_stepper(model, road, speed, d.dt, start_x, n_steps, chunk_steps)
        return
    if method != 'fast':
        raise ValueError(f"method must be 'fast' or 'step', got {method!r}")
    n, w = model.n_dof, model.n_wheels
    outmap = OutputMap(model)
    modal = _modal(d.Phi) if n else None
    offsets = np.asarray(model.wheel_offsets, dtype=float)
    state = np.zeros(2 * n)
    u_prev = None
    for first in range(0, n_steps + 1, chunk_steps):
        last = min(first + chunk_steps, n_steps + 1)
        k = np.arange(first, last)
        front = start_x + speed * (k * d.dt)
        wx = front[:, None] + offsets[None, :]
        u = np.empty((k.size, 2 * w))
        u[:, :w] = road.elevation(wx)
        u[:, w:] = speed * road.slope(wx)
        states = np.empty((k.size, 2 * n))
        if n:
            if first == 0:
                states[0] = 0.0
                prev_u, nxt_u, s0 = u[:-1], u[1:], states[0]
                forcing = prev_u @ d.gamma_now.T + nxt_u @ d.gamma_next.T
                states[1:] = _recurrence(d, s0, forcing, modal)
            else:
                both = np.vstack([u_prev[None, :], u])
                forcing = both[:-1] @ d.gamma_now.T + both[1:] @ d.gamma_next.T
                states[:] = _recurrence(d, state, forcing, modal)
            state = states[-1].copy()
        u_prev = u[-1].copy()
        yield _columns(model, outmap, k * d.dt, states, u, wx)


def _chunks_stepper(model, road, speed, dt, start_x, n_steps, chunk_steps):
    stepper = Stepper(model, road, speed, dt, start_x)
    n, w = model.n_dof, model.n_wheels
    out = None
    for first in range(0, n_steps + 1, chunk_steps):
        last = min(first + chunk_steps, n_steps + 1)
        size = last - first
        t = np.empty(size)
        states = np.empty((size, 2 * n))
        u = np.empty((size, 2 * w))
        wx = np.empty((size, w))
        for i in range(size):
            if first + i > 0:
                stepper.step()
            out = stepper.outputs(out)
            t[i] = out.t
            states[i, :n] = out.x
            states[i, n:] = out.xdot
            u[i, :w] = out.wheel_y
            u[i, w:] = out.wheel_ydot
            wx[i] = out.wheel_x
        yield _columns(model, OutputMap(model), t, states, u, wx)


def _columns(model, outmap, t, states, u, wx) -> dict[str, np.ndarray]:
    n = model.n_dof
    xu = np.hstack([states, u])
    acc = xu @ outmap.accel.T
    fdyn = xu @ outmap.force.T
    ftot = model.static_loads[None, :] + fdyn
    cols = {'t': t}
    for i, dof in enumerate(model.dof_names):
        cols[dof] = states[:, i]
        cols[f'{dof}_dot'] = states[:, n + i]
        cols[f'{dof}_ddot'] = acc[:, i]
    for j, wheel in enumerate(model.wheel_names):
        cols[f'x_{wheel}'] = wx[:, j]
        cols[f'y_{wheel}'] = u[:, j]
        cols[f'F_{wheel}'] = np.maximum(ftot[:, j], 0.0)
        cols[f'Fdyn_{wheel}'] = fdyn[:, j]
        cols[f'contact_{wheel}'] = (ftot[:, j] > 0.0).astype(np.int8)
    return cols


def simulate(model: VehicleModel, road, speed: float, duration: float, dt: float = 1e-3,
             start_x: float = 0.0, method: str = 'fast') -> SimulationResult:
    """Run a whole simulation in memory and return every output column."""
    chunks = list(simulate_chunks(model, road, speed, duration, dt, start_x, method=method))
    data = {name: np.concatenate([c[name] for c in chunks]) for name in chunks[0]}
    return SimulationResult(model, discretize(model, dt).dt, float(speed), data)
