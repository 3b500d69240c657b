"""
Driving a vehicle model along a road step by step: the integrator of the nodes.

The batch engine (``batch``) uses the same ``DiscreteModel`` and the same road evaluation, so a
node streams the numbers the batch tool computes. Time starts at t = 0 with the front (or only)
tyre at chainage ``start_x`` and the model in its ``initial_state``: at rest in the static
equilibrium of a flat road (``rest``, x = 0, x' = 0), or in the quasi-static state of the road
under the tyres (``quasi_static``, ``models.start_state``: no start-up transient where
y(0) != 0).

Tyres are unilateral (``contact.py``): a tyre whose force would become negative leaves the road
and lands again, each switch located inside its step and integrated exactly. While all tyres are
on the road (contact mode 0) a step is still the linear model's single matrix-vector product (the
step matrix has one more row per tyre, predicting the tyre force at the step's end); only a step
in which a force would become negative, or one started with a tyre in the air, takes the event
path.
"""
from __future__ import annotations

import collections
import dataclasses
import typing

import numpy as np

from .contact import contact_model, ContactEvent, EVENT_TOL
from .discretize import DiscreteModel, discretize
from .models import check_initial_state, start_state, VehicleModel
from .road import Road, tyre_roads
from .road.base import check_finite

#: Contact events kept in ``Stepper.events`` (the most recent ones).
EVENT_LOG_LENGTH = 4096


def check_speed(speed: float) -> float:
    """Return ``speed`` (m/s) as float if it is a valid vehicle speed, else raise ValueError."""
    speed = float(speed)
    if not np.isfinite(speed) or speed < 0.0 or speed > 200.0:
        raise ValueError(f'speed (m/s) must be in [0, 200] m/s, got {speed!r}')
    return speed


def tyre_positions(model: VehicleModel, track_y: float = 0.0) -> tuple:
    """Return each tyre's lateral position on the road, track_y + wheel_lateral (m, + left)."""
    track_y = check_finite('track_y', track_y, 'm')
    return tuple(track_y + float(v) for v in model.wheel_lateral)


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


class StepValues(typing.NamedTuple):
    """
    The outputs at the current step as lists of Python floats (see :class:`StepOutputs`).

    The same numbers as ``Stepper.outputs()`` (one computation serves both); lists are what a
    message packer consumes, so the node's per-step path builds no numpy arrays.
    """

    t: float
    x: list
    xdot: list
    xddot: list
    wheel_x: list
    wheel_y: list
    wheel_ydot: list
    force: list
    force_dyn: list
    contact: list
    speed: float
    cg_x: float


@dataclasses.dataclass
class StepOutputs:
    """
    Outputs at the current step; arrays are reused between steps (copy to keep them).

    Fields:
        t: simulation time, s.
        x, xdot, xddot: DOF displacements (m, rad), velocities (m/s, rad/s), accelerations.
        wheel_x: tyre contact chainage, m.  wheel_y: road elevation there, m.
        wheel_ydot: time derivative of the road elevation under the tyre, m/s.
        force: contact force F >= 0, N (compression positive).  force_dyn: dynamic part
            F - static share, N (-static share while the tyre is in the air, so that
            sum(force_dyn) = sum(m_i x_i'') holds at every step).
        contact: True where the tyre presses on the road (F_static + F_dyn > 0); False while
            it is in the air (then force = 0).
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
    """
    Advance one model along one road in fixed steps of ``dt``; the nodes' integrator.

    The recurrence is precomputed once (``discretize``); a step costs one small matrix-vector
    product plus two road evaluations per tyre, with no allocation, while every tyre is on the
    road. Wheel lift-off is integrated exactly (``contact.py``): ``contact`` (per tyre) is the
    current contact state, ``lift_offs`` / ``landings`` count the events per tyre since the last
    ``reset`` and ``events`` keeps the last ``EVENT_LOG_LENGTH`` of them (``ContactEvent``: time,
    tyre index, kind) with their located times (tolerance ``event_tol``, s).

    ``initial_state`` (``rest`` or ``quasi_static``, see ``models.start_state``) is the state of
    construction and of every ``reset`` that does not name another one.

    ``track_y`` (m, REP 103: + left) is the lateral position of the vehicle's centreline on the
    road: tyre j runs along ``track_y + model.wheel_lateral[j]`` (``tyre_y``). On a road with
    several tracks (``TrackedRoad``) each tyre reads the road at its own lateral position,
    resolved once per road (``road.tyre_roads``); a single-track road serves every tyre.

    ``prepare_modes`` builds every contact mode's exact step at construction (a few expm per
    mode, no delay at a first lift-off); False builds each mode when it first occurs.
    """

    def __init__(self, model: VehicleModel, road, speed: float, dt: float,
                 start_x: float = 0.0, unilateral: bool = True,
                 initial_state: str = 'rest', track_y: float = 0.0,
                 prepare_modes: bool = True) -> None:
        self.model = model
        self.tyre_y = tyre_positions(model, track_y)
        # False: the paper's linear model, tyres bonded to the road (no lift-off physics; a tyre
        # force <= 0 is only flagged). The IRI's Golden Car is defined that way.
        self.unilateral = bool(unilateral)
        self.discrete: DiscreteModel = discretize(model, dt)
        self.dt = self.discrete.dt
        self._outmap = OutputMap(model)
        self.contact_model = contact_model(model)
        if prepare_modes:
            self.contact_model.prepare(self.dt)
        self.event_tol = EVENT_TOL
        self._offset_list = [float(a) for a in model.wheel_offsets]
        self.road = road
        n2, w2 = 2 * model.n_dof, 2 * model.n_wheels
        self._n2 = n2
        # One buffer z = [s, u_k, u_{k+1}, 1] (state [x, x'], road input [y, y'] now and next, and
        # the constant input of the airborne modes), so a step is one matrix-vector product and
        # the outputs read [s, u_k] as a contiguous view.
        self._z_ext = np.zeros(n2 + 2 * w2 + 1)
        self._z_ext[-1] = 1.0
        self._z = self._z_ext[:-1]
        self._state = self._z[:n2]
        self._u = self._z[n2:n2 + w2]
        self._u_next = self._z[n2 + w2:]
        self._xu = self._z[:n2 + w2]
        # The step matrix with w more rows: the dynamic tyre forces at the step's end,
        # Fdyn_{k+1} = F_s (Phi s_k + Gamma u) + F_u u_{k+1}, predicted from the same z, so one
        # product gives the next state and the forces the contact check needs.
        self._step_matrix = np.ascontiguousarray(self.discrete.step_matrix)
        force = self._outmap.force
        predict = force[:, :n2] @ self._step_matrix
        predict[:, n2 + w2:] += force[:, n2:]
        self._step_aug = np.ascontiguousarray(np.vstack([self._step_matrix, predict]))
        self._next = np.zeros(n2 + model.n_wheels)
        self._next_state = self._next[:n2]
        self._fdyn_next = self._next[n2:]
        # x'' = accel @ [x, x', y, y'] (+ the mode's constant part), per contact mode, built
        # when the mode first occurs; Fdyn = force @ [x, x', y, y'] in every mode.
        self._accel_mats: dict[int, tuple[np.ndarray, list | None]] = {}
        self._accel_buf = np.zeros(model.n_dof)
        self._fdyn_buf = np.zeros(model.n_wheels)
        self._static_list = [float(v) for v in model.static_loads]
        self._neg_static = [-float(v) for v in model.static_loads]
        self._speed = check_speed(speed)
        self.start_x = float(start_x)
        self.initial_state = initial_state
        self.events: collections.deque[ContactEvent] = collections.deque(
            maxlen=EVENT_LOG_LENGTH)
        self.reset()

    # -- state -----------------------------------------------------------------------------
    @property
    def initial_state(self) -> str:
        """State of ``reset``: ``rest`` or ``quasi_static`` (see ``models.start_state``)."""
        return self._initial_state

    @initial_state.setter
    def initial_state(self, initial_state: str) -> None:
        self._initial_state = check_initial_state(initial_state)

    def reset(self, t: float = 0.0, front_x: float | None = None,
              initial_state: str | None = None) -> None:
        """
        Restart at time ``t`` (s) with the front tyre at ``front_x`` (m, default ``start_x``).

        The model starts in ``initial_state`` (default: the Stepper's ``initial_state``; given, it
        becomes the Stepper's): ``rest`` (x = 0, x' = 0, the static equilibrium of a flat road) or
        ``quasi_static`` (the quasi-static state of the road under the tyres there, tyre forces at
        their static shares). The tyres are on the road unless the state and road input there
        unload one already; the lift-off counters and event log are cleared.
        """
        if initial_state is not None:
            self.initial_state = initial_state
        self.step_count = 0
        self._t0 = float(t)
        self._ref_x = self.start_x if front_x is None else float(front_x)
        self._ref_step = 0
        w = self.model.n_wheels
        self.lift_offs = np.zeros(w, dtype=np.int64)
        self.landings = np.zeros(w, dtype=np.int64)
        self.events.clear()
        self._eval_road(self._u, self._front_x(0))
        self._state[:] = start_state(self.model, self._initial_state, self._u)
        # A tyre the road input already unloads (at rest: a steep flank or a deep dip under it)
        # starts in the air; in the quasi-static state every tyre carries its static share.
        self._mode = self._mode_of_state()

    def _mode_of_state(self) -> int:
        if not (self._n2 and self.unilateral):
            return 0
        return self.contact_model.mode_of_state(self._state, self._u)

    def set_state(self, state, step: int | None = None, mode: int | None = None) -> None:
        """
        Put the model in ``state`` = [x, x'] at step ``step`` (default: the current step).

        The time and chainages follow from the step as in ``step()``. The contact mode is the
        one of the state (a tyre is on the road where its spring is compressed and its force
        positive) unless ``mode`` (bit w set: tyre w in the air) is given. Counters are kept.
        """
        state = np.asarray(state, dtype=float)
        if state.shape != self._state.shape:
            raise ValueError(f'state must have shape {self._state.shape}, got {state.shape}')
        if step is not None:
            self.step_count = int(step)
        self._state[:] = state
        self._eval_road(self._u, self._front_x(self.step_count))
        if mode is None:
            mode = self._mode_of_state()
        if not 0 <= int(mode) < self.contact_model.n_modes:
            raise ValueError(f'contact mode must be in [0, {self.contact_model.n_modes}), '
                             f'got {mode!r}')
        self._mode = int(mode)

    @property
    def t(self) -> float:
        """Return the simulation time of the current state, s."""
        return self._t0 + self.step_count * self.dt

    @property
    def state(self) -> np.ndarray:
        """Return the current state [x, x'] (read-only view)."""
        view = self._state.view()
        view.setflags(write=False)
        return view

    @property
    def mode(self) -> int:
        """Contact mode: bit w set while tyre w is in the air (0: every tyre on the road)."""
        return self._mode

    @property
    def contact(self) -> np.ndarray:
        """Return True per tyre while it is on the road (a new array)."""
        return np.array([not (self._mode >> j) & 1 for j in range(self.model.n_wheels)])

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
        self._input_changed()

    def set_road(self, road) -> None:
        """Drive on a new road from the current step on (state kept)."""
        self.road = road
        self._eval_road(self._u, self._front_x(self.step_count))
        self._input_changed()

    def _input_changed(self) -> None:
        # A jump of the road input (new road, relocation, speed) may lift a tyre or put it back
        # on the road at once: the mode follows the state, as a counted event at this instant.
        if not self._n2:
            return
        mode = self._mode_of_state()
        changed = mode ^ self._mode
        for j in range(self.model.n_wheels):
            if (changed >> j) & 1:
                self._record(ContactEvent(self.t, j, 'lift-off' if (mode >> j) & 1
                                          else 'landing'))
        self._mode = mode

    def front_x(self) -> float:
        """Chainage of the front (or only) tyre at the current step, m."""
        return self._front_x(self.step_count)

    # -- stepping --------------------------------------------------------------------------
    def _front_x(self, step: int) -> float:
        # Computed from a reference point, not accumulated, so that the chainage matches the batch
        # path bit for bit and carries no round-off drift over hours.
        return self._ref_x + self._speed * ((step - self._ref_step) * self.dt)

    @property
    def road(self):
        """Return the road driven (``set_road`` changes it)."""
        return self._road

    @road.setter
    def road(self, road: Road) -> None:
        if not isinstance(road, Road):
            raise TypeError('road must implement vload_ros.core.road.Road (x_start, x_end, '
                            f'elevation, slope, elevation_slope), got {type(road).__name__}')
        self._road = road
        # Per tyre: its chainage offset and the elevation_slope of the road under it.
        self._tyre_lookups = [(offset, r.elevation_slope) for offset, r in
                              zip(self._offset_list, tyre_roads(road, self.tyre_y))]

    def _eval_road(self, out: np.ndarray, front_x: float) -> None:
        # Scalar calls: a road evaluates one Python float faster than a small array.
        speed, w = self._speed, len(self._offset_list)
        for j, (offset, elevation_slope) in enumerate(self._tyre_lookups):
            y, s = elevation_slope(front_x + offset)
            out[j] = y
            out[w + j] = speed * s

    def step(self) -> None:
        """Advance the model by one step ``dt`` (locating any lift-off or landing in it)."""
        self._eval_road(self._u_next, self._front_x(self.step_count + 1))
        if self._n2:
            if self._mode == 0:
                np.dot(self._step_aug, self._z, out=self._next)
                # Every tyre force static + Fdyn still positive: the linear step stands. (The
                # prediction may differ from outputs' Fdyn by rounding: at a force within ~1e-12
                # N of 0 a sample may read F = 0 on the road, as before lift-off was modelled.)
                for fdyn, neg_static in zip(self._fdyn_next.tolist(), self._neg_static):
                    if not fdyn > neg_static and self.unilateral:
                        break
                else:
                    self._state[:] = self._next_state
                    self._u[:] = self._u_next
                    self.step_count += 1
                    return
                self._step_events(self._state, self._u, self._u_next, self._next_state)
            else:
                self._step_events(self._state, self._u, self._u_next, None)
        else:
            self._u[:] = self._u_next
        self.step_count += 1

    def step_from(self, state: np.ndarray, step: int, mode: int, u_start: np.ndarray,
                  u_next: np.ndarray, s_end: np.ndarray) -> list[ContactEvent]:
        """
        Take step ``step`` from ``state`` in contact ``mode``, locating its contact events.

        For a caller that took the step itself and saw a guard crossed (the group stepper):
        ``u_start`` and ``u_next`` are the road input [y, y'] at the step's start and end,
        ``s_end`` the end state of ``mode``'s exact step. The step is ``step()``'s event path
        from there; counters are kept. Returns the events of the step (also recorded).
        """
        self.step_count = step
        self._mode = mode
        events = self._step_events(state, u_start, u_next, s_end)
        self.step_count += 1
        return events

    def _step_events(self, s0: np.ndarray, u0: np.ndarray, u1: np.ndarray,
                     s_end) -> list[ContactEvent]:
        """Take the current step from s0, input u0 -> u1, with contact events (``advance``)."""
        front = self._front_x(self.step_count)
        speed, w2 = self._speed, self._u.shape[0]

        def road_at(tau: float) -> np.ndarray:
            u = np.empty(w2)
            self._eval_road(u, front + speed * tau)
            return u

        # advance reads its inputs and returns new arrays (or s_end): no copies needed.
        s1, mode, events = self.contact_model.advance(
            self._mode, self.dt, s0, u0, u1, road_at, t0=self.t, s_end=s_end,
            tol=self.event_tol)
        self._state[:] = s1
        self._u[:] = u1
        self._mode = mode
        for event in events:
            self._record(event)
        return events

    def _record(self, event: ContactEvent) -> None:
        if event.kind == 'lift-off':
            self.lift_offs[event.wheel] += 1
        else:
            self.landings[event.wheel] += 1
        self.events.append(event)

    def _accel_matrix(self, mode: int):
        entry = self._accel_mats.get(mode)
        if entry is None:
            if mode == 0:
                entry = (self._outmap.accel, None)
            else:
                cmode = self.contact_model.mode(mode)
                entry = (np.ascontiguousarray(cmode.accel), [float(v) for v in cmode.accel_f])
            self._accel_mats[mode] = entry
        return entry

    def output_values(self) -> StepValues:
        """Return the outputs at the current step as Python floats (allocates no numpy array)."""
        n, w = self.model.n_dof, self.model.n_wheels
        mode = self._mode
        accel, accel_f = self._accel_matrix(mode)
        # Two products (not one stacked): each output is then bit for bit x'' = accel @ xu and
        # Fdyn = force @ xu of OutputMap, whatever the BLAS kernel does with the row count.
        np.dot(accel, self._xu, out=self._accel_buf)
        np.dot(self._outmap.force, self._xu, out=self._fdyn_buf)
        xddot = self._accel_buf.tolist()
        if accel_f is not None:
            xddot = [a + b for a, b in zip(xddot, accel_f)]
        force_dyn = self._fdyn_buf.tolist()
        force, contact = self._contact_forces(force_dyn)
        state = self._state.tolist()
        u = self._u.tolist()
        front = self._front_x(self.step_count)
        return StepValues(self.t, state[:n], state[n:], xddot,
                          [front + offset for offset in self._offset_list], u[:w], u[w:],
                          force, force_dyn, contact, self._speed, front + self.model.cg_offset)

    def contact_forces(self) -> tuple[list, list]:
        """Return the contact force (N) and contact flag per tyre now, as ``output_values``."""
        return self._contact_forces(self._outmap.force.dot(self._xu).tolist())

    def _contact_forces(self, force_dyn: list) -> tuple[list, list]:
        """Contact forces and flags from the dynamic forces (set to -static in the air)."""
        mode, force, contact = self._mode, [], []
        for j, (static, fdyn) in enumerate(zip(self._static_list, force_dyn)):
            if (mode >> j) & 1:
                # In the air: no force; the dynamic part is minus the static share.
                force_dyn[j] = -static
                force.append(0.0)
                contact.append(False)
            else:
                f = static + fdyn
                force.append(f if f > 0.0 else 0.0)
                contact.append(f > 0.0)
        return force, contact

    def outputs(self, out: StepOutputs | None = None) -> StepOutputs:
        """Return the outputs at the current step (into ``out`` if given, reusing its arrays)."""
        m = self.model
        n, w = m.n_dof, m.n_wheels
        if out is None:
            out = StepOutputs(0.0, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(w), np.zeros(w),
                              np.zeros(w), np.zeros(w), np.zeros(w), np.ones(w, dtype=bool),
                              0.0, 0.0)
        v = self.output_values()
        out.t = v.t
        out.x[:] = v.x
        out.xdot[:] = v.xdot
        out.xddot[:] = v.xddot
        out.wheel_x[:] = v.wheel_x
        out.wheel_y[:] = v.wheel_y
        out.wheel_ydot[:] = v.wheel_ydot
        out.force[:] = v.force
        out.force_dyn[:] = v.force_dyn
        out.contact[:] = v.contact
        out.speed = v.speed
        out.cg_x = v.cg_x
        return out
