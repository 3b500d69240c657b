"""
The group stepper: vehicles of any model structure advanced together, one step at a time.

Every vehicle of the group sits in one stack of arrays, padded with zeros to the group's
capacity (``n_dof`` DOFs, ``n_wheels`` tyres): the step inputs ``Z`` (N, 2n + 4w + 1) =
[S, U, U', 1] (state, road input [y, y'] per tyre now and at the next step, the constant 1),
each vehicle's step matrix ``P_i = [Phi_m, Gamma_m, gamma_f,m]`` of its current contact mode m
(``ContactMode.step_matrix``: the linear model's ``DiscreteModel`` in mode 0; parameter scatter
makes them differ) and its guard map ``G_i = [F_i; D_i]`` (``ContactModel.guard_map``: the tyre
forces F_w and the spring compressions delta_w, linear in [S', U']), embedded in the padded
layout. ``[S', U'] = [P; E] Z``, E the selector of U' in Z, so one product gives the step and
its tyre forces (``fused_step``)::

    U'       = road input at the tyres at the next step    (one road lookup, all tyres)
    [S', F]  = [P; F_i [P; E] + S_w e_1] @ [S, U, U', 1]    (one batched product)
    delta    = D_i [S', U'] + S_w / k_w                     (where a tyre in the air has F > 0)

(e_1 the constant column: the static shares ride on Z's 1), the numbers the single vehicle's
Stepper computes, as stacks: the padded rows and columns are zero, so a vehicle's own entries
are sums of its own products (their order of summation differs from the Stepper's: agreement
to rounding, ~1e-16 relative). Padded tyres (``real`` False) stand at the front tyre's
chainage, have no road input (the road is looked up at the tyres on the road only), carry no
force and are never in contact.

Lift-off stays exact. A vehicle in the air (mode m != 0) steps in the group with mode m's exact
step as long as no tyre crosses its guard in the step; the guards are checked at the step's end
as ``ContactModel.distances`` checks them (on the road: lift-off where F_w <= 0; in the air:
landing where delta_w > 0 and F_w > 0). A vehicle whose guard is crossed takes that step on
its own Stepper from the step's start (``Stepper.step_from``, given the road input at both ends
and the end state the group computed: the exact event location of ``contact.py``), and the
group takes its state, mode and forces back (and the step matrix of its new mode).
"""
from __future__ import annotations

import numpy as np

from .fleet import tyre_y, VehicleInstance
from .lanes import input_rate, road_inputs
from ..contact import contact_model
from ..discretize import discretize
from ..models import start_state, VehicleModel
from ..stepper import Stepper

_NONE = np.zeros(0, np.intp)
_PER_VEHICLE = ('_z', '_q', '_g', '_goff', '_offsets', '_start', '_speed', '_sign', '_j',
                '_last', 'ids', '_mode', '_air', 'real', 'force', 'x', 'y', 'contact')


def _tyre_columns(w: int, cap: int) -> np.ndarray:
    """Columns of a vehicle's [y (w), y' (w)] in the padded [y (cap), y' (cap)]."""
    return np.concatenate([np.arange(w), cap + np.arange(w)])


def padded_step(model: VehicleModel, dt: float, n_cap: int, w_cap: int, mode: int = 0,
                contact=None) -> np.ndarray:
    """
    Return the step matrix of ``model`` in contact ``mode`` in a group of ``n_cap``, ``w_cap``.

    P (2 n_cap, 2 n_cap + 4 w_cap + 1) acts on [S, U, U', 1]; mode 0 is the linear model's
    ``DiscreteModel`` (no constant column), another mode its ``ContactMode.step_matrix`` (of
    ``contact``, the model's ``ContactModel``, if given: its modes may be built already).
    """
    n2, w = 2 * model.n_dof, model.n_wheels
    c2, cw = 2 * n_cap, w_cap
    tyre = _tyre_columns(w, cw)
    if mode:
        p_src = (contact or contact_model(model)).mode(mode).step_matrix(dt)
        const = np.array([c2 + 4 * cw])
    else:
        p_src, const = discretize(model, dt).step_matrix, np.zeros(0, np.intp)
    p_cols = np.concatenate([np.arange(n2), c2 + tyre, c2 + 2 * cw + tyre, const])
    p = np.zeros((c2, c2 + 4 * cw + 1))
    p[np.ix_(np.arange(n2), p_cols)] = p_src
    return p


def fused_step(p: np.ndarray, g: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """
    Return the padded step ``p`` with its tyre forces: rows F of ``g``, ``offset``.

    (G, offset from ``padded_guards``.) Acting on Z = [S, U, U', 1] it gives [S', F] (E selects
    U'; the static shares ride on the constant column). The spring compressions are left out:
    only a tyre in the air needs them, and only once its force is positive (``_gaps``).
    """
    c2, w2 = p.shape[0], g.shape[0]
    w = w2 // 2
    force = g[:w, :c2] @ p
    force[:, c2 + w2:c2 + 2 * w2] += g[:w, c2:]
    force[:, -1] += offset[:w]
    return np.vstack([p, force])


def padded_guards(model: VehicleModel, n_cap: int, w_cap: int) -> tuple:
    """
    Return (G, offset) of ``model``'s guards in a group of capacity ``n_cap``, ``w_cap``.

    [F, delta] = G @ [S', U'] + offset: G (2 w_cap, 2 n_cap + 2 w_cap) is
    ``ContactModel.guard_map`` embedded, offset (2 w_cap,) its ``guard_offset`` (the static
    shares and deflections); padded entries are 0.
    """
    cm = contact_model(model)
    n2, w = 2 * model.n_dof, model.n_wheels
    c2, cw = 2 * n_cap, w_cap
    rows = np.concatenate([np.arange(w), cw + np.arange(w)])
    g = np.zeros((2 * cw, c2 + 2 * cw))
    g[np.ix_(rows, np.concatenate([np.arange(n2), c2 + _tyre_columns(w, cw)]))] = cm.guard_map
    offset = np.zeros(2 * cw)
    offset[rows] = cm.guard_offset
    return g, offset


class GroupStepper:
    """
    Vehicles of at most ``n_dof`` DOFs and ``n_wheels`` tyres on ``road``, step by step.

    ``add`` puts a vehicle on the road at its local step 0 (quasi-static state), ``remove``
    takes vehicles off, ``step`` advances every vehicle by ``dt``. After each call the outputs
    of the current step are ``ids`` (N,), and per tyre slot (N, w), padded: ``real`` (True for
    a tyre of the vehicle), ``force`` (N, compression positive, 0 in the air and padded),
    ``contact``, ``x`` (road chainage, m), ``y`` (lateral position, m); ``state`` (N, 2n,
    padded with 0) and ``local_step`` (N,); ``tyre_index`` the flat positions of the tyres on
    the road in those (N, w) arrays, ``tyre_z()`` the road elevation under them (m). They are
    the group's own arrays: read them, do not modify them. ``lift_off_events`` counts the
    lift-offs of every vehicle so far (also of those removed), as their Steppers locate them;
    ``events`` the vehicle steps taken on a Stepper. Vehicles stay in the order they were
    added.
    """

    def __init__(self, n_dof: int, n_wheels: int, road, dt: float,
                 unilateral: bool = True) -> None:
        self.n_dof, self.n_wheels, self.road = int(n_dof), int(n_wheels), road
        self.dt = float(dt)
        self.unilateral = bool(unilateral)
        c2, w = 2 * self.n_dof, self.n_wheels
        self.vehicles: list[VehicleInstance] = []
        self._z = np.zeros((0, c2 + 4 * w + 1))
        self._q = np.zeros((0, c2 + w, c2 + 4 * w + 1))
        self._g = np.zeros((0, 2 * w, c2 + 2 * w))
        self._goff = np.zeros((0, 2 * w))
        for name in ('_offsets', 'force', 'x', 'y'):
            setattr(self, name, np.zeros((0, w)))
        for name in ('_start', '_speed', '_sign', '_j', '_last'):
            setattr(self, name, np.zeros((0, 1)))
        self.ids = np.zeros(0, dtype=np.int64)
        self._mode = np.zeros(0, dtype=np.int64)
        for name in ('_air', 'contact', 'real'):
            setattr(self, name, np.zeros((0, w), dtype=bool))
        self._steppers: dict[int, Stepper] = {}
        self._steps: dict[int, dict[int, np.ndarray]] = {}
        # Row m: the airborne tyres of contact mode m (bit w set: tyre w in the air).
        self._mode_air = (np.arange(1 << w)[:, None] >> np.arange(w)) & 1 == 1
        # Per tyre count: the columns of a vehicle's [y, y'] in the padded [y, y'].
        self._tyre_cols = [_tyre_columns(k, w) for k in range(w + 1)]
        self.events = 0
        self.lift_off_events = 0
        #: Changes with every add and remove (consumers cache the tyre layout by it).
        self.version = 0
        self._views()

    def _views(self) -> None:
        """After a change of members: name the parts of ``_z``, index the vehicles' tyres."""
        c2, w = 2 * self.n_dof, self.n_wheels
        k = c2 + 4 * w + 1
        self._s = self._z[:, :c2]
        self._u = self._z[:, c2:c2 + 2 * w]
        self._u_next = self._z[:, c2 + 2 * w:c2 + 4 * w]
        # [S', F] of a step, and F > 0.
        self._out = np.empty((len(self._z), c2 + w))
        self._s_end = self._out[:, :c2]
        self._total = self._out[:, c2:]
        self._positive = np.empty(self.real.shape, bool)
        rows, cols = np.nonzero(self.real)
        #: Flat positions of the tyres on the road in the (N, w) outputs, in vehicle order.
        self.tyre_index = rows * w + cols
        # Flat positions of their y (now) and y, y' (next step) in _z.
        self._y_index = rows * k + c2 + cols
        self._next_y = self._y_index + 2 * w
        self._next_yd = self._y_index + 3 * w
        self._vs = (self._speed * self._sign)[rows, 0]
        # Per tyre slot, flat: the constants of its chainage (``_road_x``).
        self._slot_start, self._slot_speed, self._slot_sign = (
            np.repeat(a[:, 0], w) for a in (self._start, self._speed, self._sign))
        self._slot_offset = self._offsets.ravel()
        self._live = self.real & ~self._air
        self._air_rows = np.flatnonzero(self._mode)

    # -- outputs -----------------------------------------------------------------------------
    @property
    def size(self) -> int:
        """Vehicles on the road."""
        return len(self.vehicles)

    @property
    def tyres(self) -> int:
        """Tyres of the vehicles on the road (without the padded slots)."""
        return int(np.count_nonzero(self.real))

    def tyre_z(self) -> np.ndarray:
        """Road elevation under the tyres on the road (``tyre_index`` order), m: a new array."""
        return self._z.take(self._y_index)

    @property
    def state(self) -> np.ndarray:
        """States [x, x'] per vehicle (the array itself: do not modify)."""
        return self._s

    @property
    def local_step(self) -> np.ndarray:
        """Local step j of each vehicle (0 at its entry)."""
        return self._j[:, 0].astype(np.int64)

    def finished(self) -> np.ndarray:
        """Return True per vehicle at its last step (``VehicleInstance.last_step``)."""
        return self._j[:, 0] >= self._last[:, 0]

    def lift_offs(self, index: int) -> np.ndarray:
        """Lift-offs per tyre of the vehicle at ``index`` so far."""
        v = self.vehicles[index]
        stepper = self._steppers.get(v.vid)
        w = v.model.n_wheels
        return np.zeros(w, np.int64) if stepper is None else stepper.lift_offs.copy()

    # -- membership --------------------------------------------------------------------------
    def fits(self, model: VehicleModel) -> bool:
        """Tell whether a vehicle of ``model`` fits the group's capacity."""
        return model.n_dof <= self.n_dof and model.n_wheels <= self.n_wheels

    def add(self, vehicle: VehicleInstance) -> None:
        """Put ``vehicle`` on the road at its local step 0, in its quasi-static state."""
        m = vehicle.model
        if not self.fits(m):
            raise ValueError(f'vehicle {vehicle.vid}: {m.n_dof} DOF / {m.n_wheels} tyres do not '
                             f'fit a group of {self.n_dof} / {self.n_wheels}')
        w, cw, n2, c2 = m.n_wheels, self.n_wheels, 2 * m.n_dof, 2 * self.n_dof
        g, goff = padded_guards(m, self.n_dof, cw)
        row = {'_start': np.array([[vehicle.start]]), '_speed': np.array([[vehicle.speed]]),
               '_sign': np.array([[float(vehicle.direction)]]), '_j': np.zeros((1, 1)),
               '_last': np.array([[float(vehicle.last_step)]]),
               'ids': np.array([vehicle.vid], dtype=np.int64),
               '_mode': np.zeros(1, np.int64), '_air': np.zeros((1, cw), bool),
               '_q': fused_step(padded_step(m, self.dt, self.n_dof, cw), g, goff)[None],
               '_g': g[None], '_goff': goff[None]}
        for name, values in (('_offsets', m.wheel_offsets), ('y', tyre_y(vehicle))):
            row[name] = np.zeros((1, cw))
            row[name][0, :w] = values
        row['real'] = np.arange(cw)[None] < w
        zrow = np.zeros((1, c2 + 4 * cw + 1))
        zrow[0, -1] = 1.0
        u = zrow[:, c2:c2 + 2 * cw]
        travel = row['_start'] + row['_offsets']
        row['x'] = road_inputs(self.road, travel, row['_sign'], row['_speed'], u)
        u[:, w:cw] = u[:, cw + w:] = 0.0      # padded tyres: no road input
        zrow[0, :n2] = start_state(m, 'quasi_static', u[0, _tyre_columns(w, cw)])
        total = goff[:cw] + g[:cw] @ np.concatenate([zrow[0, :c2], u[0]])
        row['contact'] = (total > 0.0) & row['real']
        row['force'] = np.maximum(total, 0.0)[None]
        row['_z'] = zrow
        for name in _PER_VEHICLE:
            setattr(self, name, np.concatenate([getattr(self, name), row[name]]))
        self._views()
        self.vehicles.append(vehicle)
        self._steps[vehicle.vid] = {0: row['_q'][0]}
        self.version += 1
        if self.unilateral and not row['contact'][0, :w].all():
            # A tyre the start already unloads: the Stepper's own rule decides its mode.
            i = len(self.vehicles) - 1
            stepper = self._stepper(i)
            self._set_mode(i, stepper.mode, 0)
            self._read_back(i, stepper)

    def remove(self, keep: np.ndarray) -> list[VehicleInstance]:
        """Keep the vehicles where ``keep`` (N,) is True; return the others."""
        gone = [v for v, k in zip(self.vehicles, keep) if not k]
        for v in gone:
            self._steppers.pop(v.vid, None)
            self._steps.pop(v.vid, None)
        for name in _PER_VEHICLE:
            setattr(self, name, getattr(self, name)[keep])
        self._views()
        self.vehicles = [v for v, k in zip(self.vehicles, keep) if k]
        self.version += 1
        return gone

    # -- stepping ----------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every vehicle by one step dt (exact lift-off where a vehicle needs it)."""
        if self.vehicles:
            self.advance(*self.road.elevation_slope(self.chainages()))

    def chainages(self) -> np.ndarray:
        """
        Begin a step: return the road chainage of every tyre on the road at the next step, m.

        The tyres in vehicle order (``tyre_index``); ``x`` holds every tyre slot. ``advance``
        with the road's elevation and slope there finishes the step (``step`` does both;
        ``TrafficSim`` looks the road up once for everything in between).
        """
        x = self._road_x(1)
        self._j += 1.0
        self.x = x.reshape(self.x.shape)
        return x.take(self.tyre_index, axis=1)[0]

    def _road_x(self, k: int) -> np.ndarray:
        """Road chainage (k, N w) of every tyre slot at each of the next ``k`` steps, m."""
        # Travel chainages as the Stepper computes them: start + v (j dt), + offset per tyre.
        x = np.repeat(self._j[:, 0], self.n_wheels) + np.arange(1.0, k + 1.0)[:, None]
        x *= self.dt
        x *= self._slot_speed
        x += self._slot_start
        x += self._slot_offset
        x *= self._slot_sign
        return x

    def steps_to_exit(self) -> int:
        """Return the steps that all vehicles still take before one is at its last step."""
        return int((self._last - self._j).min()) if self.vehicles else 0

    def chainages_ahead(self, k: int) -> np.ndarray:
        """
        Begin ``k`` steps: return the chainages (k, n) of the tyres on the road at each, m.

        The numbers of ``chainages()`` at each of those steps; ``advance_ahead`` takes them in
        order, with no vehicle added or removed in between.
        """
        x = self._road_x(k)
        self._x_ahead = x.reshape((k,) + self.x.shape)
        return x.take(self.tyre_index, axis=1)

    def advance_ahead(self, m: int, z: np.ndarray, slope: np.ndarray) -> None:
        """
        Take step ``m`` (0, 1, ...) of ``chainages_ahead``.

        ``z`` (m) and ``slope`` (-): the road's elevation and slope (k, n) at all k of them.
        """
        if m == 0:
            self._rate_ahead = input_rate(slope, self._vs)
        self._j += 1.0
        self.x = self._x_ahead[m]
        self._finish(z[m], self._rate_ahead[m])

    def advance(self, z: np.ndarray, slope: np.ndarray) -> None:
        """Finish the step: elevation z (m) and slope (-) of the road at ``chainages()``."""
        self._finish(z, input_rate(slope, self._vs))

    def _finish(self, z: np.ndarray, rate: np.ndarray) -> None:
        """Take the step to the road input z (m), rate (m/s) at the tyres' next chainages."""
        zb = self._z
        # The road input [y, y'] of the tyres; y' = v dz_m/ds = (v sign) z'(sign s), exactly.
        zb.put(self._next_y, z)
        zb.put(self._next_yd, rate)
        np.matmul(self._q, zb[..., None], out=self._out[..., None])
        positive = np.greater(self._total, 0.0, out=self._positive)
        self.contact = positive & self._live
        self.force = np.where(self.contact, self._total, 0.0)
        rows = self._crossed(positive) if self.unilateral else _NONE
        if rows.size:
            s_prev, u_prev = self._s[rows], self._u[rows]
        self._s[...] = self._s_end
        self._u[...] = self._u_next
        for k, i in enumerate(rows):
            self._event_step(int(i), s_prev[k], u_prev[k])

    def _crossed(self, positive: np.ndarray) -> np.ndarray:
        """Return the vehicles whose guard the step crossed (``ContactModel.distances``)."""
        # On the road: F_w <= 0 (a live tyre not in contact). In the air: delta_w > 0 and
        # F_w > 0 (only vehicles in the air).
        crossed = self._live ^ self.contact
        if self._air_rows.size:
            landing = self._air & positive
            if np.count_nonzero(landing):
                rows = np.flatnonzero(landing.any(axis=1))
                crossed[rows] |= landing[rows] & (self._gaps(rows) > 0.0)
        if not np.count_nonzero(crossed):
            return _NONE
        return np.flatnonzero(crossed.any(axis=1))

    def _gaps(self, rows: np.ndarray) -> np.ndarray:
        """Spring compressions delta (m) of the vehicles ``rows`` at the step's end (S', U')."""
        cw = self.n_wheels
        end = np.concatenate([self._s_end[rows], self._u_next[rows]], axis=1)
        return np.matmul(self._g[rows, cw:], end[..., None])[..., 0] + self._goff[rows, cw:]

    def _stepper(self, i: int) -> Stepper:
        v = self.vehicles[i]
        stepper = self._steppers.get(v.vid)
        if stepper is None:
            # Its contact modes are built as they occur (a vehicle visits few of 2^w).
            stepper = Stepper(v.model, v.road, v.speed, self.dt, start_x=v.start,
                              unilateral=self.unilateral, initial_state='quasi_static',
                              prepare_modes=False)
            self._steppers[v.vid] = stepper
        return stepper

    def _set_mode(self, i: int, mode: int, old: int) -> None:
        """Put vehicle ``i`` from contact mode ``old`` in ``mode``: its step matrix, tyres."""
        if mode == old:
            return
        v = self.vehicles[i]
        steps = self._steps[v.vid]
        q = steps.get(mode)
        if q is None:
            q = steps[mode] = fused_step(
                padded_step(v.model, self.dt, self.n_dof, self.n_wheels, mode,
                            self._stepper(i).contact_model), self._g[i], self._goff[i])
        self._q[i] = q
        self._mode[i] = mode
        self._air[i] = air = self._mode_air[mode]
        np.greater(self.real[i], air, out=self._live[i])        # real and not in the air
        if not (mode and old):
            self._air_rows = self._mode.nonzero()[0]

    def _event_step(self, i: int, s_prev: np.ndarray, u_prev: np.ndarray) -> None:
        """Step ``i`` from ``s_prev``, input ``u_prev``, on its own Stepper (exact events)."""
        stepper = self._stepper(i)
        m = stepper.model
        n2, tyres = 2 * m.n_dof, self._tyre_cols[m.n_wheels]
        # The group's own step: the road input at both ends and the end state in the mode.
        mode = int(self._mode[i])
        events = stepper.step_from(s_prev[:n2], int(self._j[i, 0]) - 1, mode,
                                   u_prev[tyres], self._u_next[i, tyres], self._s[i, :n2])
        self.events += 1
        for e in events:
            self.lift_off_events += e.kind == 'lift-off'
        self._s[i, :n2] = stepper.state
        self._set_mode(i, stepper.mode, mode)
        self._read_back(i, stepper)

    def _read_back(self, i: int, stepper: Stepper) -> None:
        force, contact = stepper.contact_forces()
        w = len(force)
        self.force[i, :w] = force
        self.contact[i, :w] = contact
