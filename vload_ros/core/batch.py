"""Batch simulation: whole load histories, in memory or streamed in chunks (vload-sim).

The batch path runs the same ``DiscreteModel`` recurrence as the node's ``Stepper`` (the reference
path, ``method='step'``), vectorized over time.
"""
from __future__ import annotations

import dataclasses
from typing import Iterator

import numpy as np
from scipy.signal import lfilter

from .discretize import DiscreteModel, discretize
from .models import VehicleModel
from .simulate import OutputMap, Stepper, check_speed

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
    speed = check_speed(speed)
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
