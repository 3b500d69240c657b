"""
Unilateral tyre contact: a tyre that would pull on the road leaves it (wheel lift-off).

Physics
-------
The linear tyre force of the models (compression positive, N) and the tyre spring compression
(m, the static deflection S_w / k_w included) are, per tyre w::

    F_w     = S_w + k_w (y_w - R_w x) + c_w (y'_w - R_w x')
    delta_w = y_w - R_w x + S_w / k_w

(S_w the static share, R_w the point the tyre spring acts on; for 1dof and hcm2 the suspension is
the tyre). A tyre presses on the road while ``delta_w > 0`` and ``F_w > 0``; otherwise its spring
and damper do not act and it carries nothing: the contact force is max(F_w, 0) for delta_w > 0 and
0 for delta_w <= 0 (a no-tension Kelvin-Voigt contact). The contact mode of a vehicle is the set of
airborne tyres (bit w of ``mode`` set: tyre w off the road; mode 0: all on the road, the paper's
linear model). Transitions:

* lift-off: F_w falls to 0. With tyre damping the spring is then still compressed (delta_w =
  -c_w delta'_w / k_w > 0): the damper unloads the tyre first, and the force stays continuous.
* landing: delta_w and F_w both positive again: either the wheel meets the road (delta_w rises
  through 0; the force jumps to c_w delta'_w, the damper's impact), or F_w rises back through 0
  while the spring is still compressed (the force is continuous).

In the equilibrium coordinates of the models an airborne tyre w removes k_w R_w^T R_w from K,
c_w R_w^T R_w from C, its columns k_w R_w^T of K_y and c_w R_w^T of C_y, and adds the constant
generalized force -S_w R_w^T (the static share it no longer carries; gravity still acts). Each
mode is linear, M x'' + C_m x' + K_m x = C_y,m y' + K_y,m y + f_m, integrated exactly per step
like the linear model (``discretize.hermite_step``: the cubic Hermite input hold plus the constant
f_m held exactly), so the whole motion is exact piecewise: only the switching instants have to be
found.

Events
------
Each tyre has a signed distance to its switching surface (m)::

    in contact: d_w = F_w / k_w               (lift-off where d_w <= 0)
    airborne:   d_w = max(-delta_w, -F_w / k_w)  (landing where d_w < 0)

A step of the current mode (one cached exact discretization per mode and dt) is checked at its
end. If a tyre switched, the switching instant is located inside the step on the sub-step length
tau: each trial integrates the sub-step [t_a, t_a + tau] exactly (``ContactMode.propagate``: the
Taylor series of the exact step, summed as one polynomial in rho = tau ||A_s|| whose matrices
are built once per mode, in pieces of the same input for a long sub-step, with the road input
over the sub-step again the cubic Hermite through y, y' at its ends: the road is known at every
chainage; the trials of one search share the part from their start point, ``propagator``).
A trial sits at the root of the cubic Hermite of the tyre's distance d(t) between the nearest
points on either side (d' from the mode's x''), moved by tol / 4 past it toward the side not
reached last, so that once that estimate is good two trials close the bracket; regula falsi
with the Illinois modification takes over where no estimate lies in the bracket, bisection
where it stops shrinking (``contact_search.locate``). The search ends when
the bracket is shorter than ``tol`` (default 1e-12 s). The rest of the step is then integrated
in the new mode the same way, and the search repeats if another switch happens (at most
``max_events`` per step). A tyre that switches and switches back between two checks (a contact
or a flight shorter than the remaining step, i.e. a grazing contact) is not seen.
"""
from __future__ import annotations

import bisect
import dataclasses
from functools import lru_cache
import math
from typing import Callable, NamedTuple

import numpy as np

from .contact_search import locate
from .discretize import discretize, hermite_step, state_scale
from .models import VehicleModel

#: Default tolerance on an event time, s.
EVENT_TOL = 1e-12
#: Most contact events located within one step (a Zeno-like sequence is cut there).
MAX_EVENTS_PER_STEP = 32
#: Largest rho = h ||A_s||_1 (the scaled A) of one series sub-step. One series sums faster than
#: two pieces of it; at rho <= 1 no term exceeds 1, so its rounding stays that of a few terms.
_SERIES_NORM_LIMIT = 1.0
_INV_FACTORIAL = [1.0 / math.factorial(k) for k in range(70)]


#: rho^k / k! <= 1.4e-17 (2^-56) where rho <= _RHO_OF_TERMS[k - 1] (increasing in k).
_RHO_OF_TERMS = [(1.4e-17 * math.factorial(k)) ** (1.0 / k) for k in range(1, 61)]


def _series_terms(rho: float) -> int:
    """Terms of the series past the first for rho: the first k with rho^k / k! <= 1.4e-17."""
    return min(bisect.bisect_left(_RHO_OF_TERMS, rho) + 1, 60)


#: Powers N^k of the series, k <= _K_LIMIT (its terms past rho = _SERIES_NORM_LIMIT are < 2^-56).
_K_LIMIT = _series_terms(_SERIES_NORM_LIMIT)
#: The powers rho^p of the sub-step polynomial: N^k times up to h^2 from the input.
_P_RANGE = np.arange(_K_LIMIT + 3, dtype=float)
#: The Hermite cubic's Taylor coefficients in sigma = tau / h, c_j = (alpha_j + h beta_j) . v
#: with v = [y0, y'0, y1, y'1] (rows j = 0..4; c_4 = 0).
_HERMITE_ALPHA = ((1, 0, 0, 0), (0, 0, 0, 0), (-3, 0, 3, 0), (2, 0, -2, 0), (0, 0, 0, 0))
_HERMITE_BETA = ((0, 0, 0, 0), (0, 1, 0, 0), (0, -2, 0, -1), (0, 1, 0, 1), (0, 0, 0, 0))
_ONE = np.ones(1)
#: The weights of B_y and B_d in g_j (``_forcing_terms``), per power h^e and block of v.
_FORCING_Y = np.array([[[0.0] * 4, _HERMITE_ALPHA[j], _HERMITE_BETA[j]] for j in range(4)])
_FORCING_D = np.array([[[(j + 1) * c for c in _HERMITE_ALPHA[j + 1]],
                        [(j + 1) * c for c in _HERMITE_BETA[j + 1]], [0.0] * 4]
                       for j in range(4)])
#: Longest sub-step integrated in pieces (in series lengths); beyond it one expm.
_MAX_PIECES = 2


def _forcing_terms(b: np.ndarray, f: np.ndarray) -> np.ndarray:
    """
    Return G (4, 3, 2n, 4w + 1): g_j = sum_e h^e G[j, e] @ [v, 1], the forcing of sigma^j.

    With the input y(sigma) = sum_j c_j sigma^j (sigma = tau / h), the sub-step's forcing is
    h (B_y y + B_d y' + f) with y' = (dy / dsigma) / h, so that

        g_j = h B_y c_j + (j + 1) B_d c_(j+1) + h f [j = 0],

    and c_j = (alpha_j + h beta_j) . v splits it by powers h^0, h^1, h^2.
    """
    n2, w = b.shape[0], b.shape[1] // 2
    g = np.zeros((4, 3, n2, 4 * w + 1))
    # Block blk of G[j, e] is _FORCING_Y[j, e, blk] B_y + _FORCING_D[j, e, blk] B_d.
    g[..., :-1] = (np.einsum('jeb,nw->jenbw', _FORCING_Y, b[:, :w])
                   + np.einsum('jeb,nw->jenbw', _FORCING_D, b[:, w:])).reshape(4, 3, n2, 4 * w)
    g[0, 1, :, -1] = f
    return g


def _series_matrix(a_scaled: np.ndarray, a_norm: float, scale: np.ndarray, b: np.ndarray,
                   f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (L_a, L_b), rows (p, i): the exact sub-step is s(h) = sum_p rho^p L_p z.

    z = [s0, y0, y'0, y1, y'1, 1] and L_p z = L_a,p [s0, y0, y'0, 1] + L_b,p [y1, y'1];
    rho = h ||A_s||, A_s = D A D^-1 (D = diag(scale)), N = A_s / ||A_s||. The Taylor
    series of the normalized-time step (sigma = tau / h),

        D s(h) = sum_k rho^k N^k a_k,  a_k = D (s0 / k! + sum_j j! g_j / (k + j + 1)!),

    has g_j = sum_e h^e G[j, e] @ [v, 1] (``_forcing_terms``) and h = rho / ||A_s||: a
    polynomial in rho whose coefficient of rho^p gathers N^p s0 / p! and, for e = 0..2,
    ||A_s||^-e N^(p-e) D H[p-e, e] with H[k, e] = sum_j j! / (k + j + 1)! G[j, e].
    """
    n2 = a_scaled.shape[0]
    unit = a_scaled / a_norm
    g = _forcing_terms(b, f)
    coef = np.array([[math.factorial(j) * _INV_FACTORIAL[k + j + 1] for j in range(4)]
                     for k in range(_K_LIMIT + 1)])
    h_ke = np.einsum('kj,jeab->keab', coef, g)
    powers = [np.diag(scale)]                    # N^k D
    for _ in range(_K_LIMIT):
        powers.append(unit @ powers[-1])
    powers = np.array(powers)
    inputs = powers[:, None] @ h_ke              # N^k D H[k, e]
    poly = np.zeros((len(_P_RANGE), n2, n2 + g.shape[3]))
    poly[:_K_LIMIT + 1, :, :n2] = powers * np.array(_INV_FACTORIAL[:_K_LIMIT + 1])[:, None, None]
    for e in range(3):
        poly[e:e + _K_LIMIT + 1, :, n2:] += a_norm ** -e * inputs[:, e]
    poly /= scale[None, :, None]
    poly = poly.reshape(-1, poly.shape[2])
    end = np.arange(n2 + g.shape[3] // 2, poly.shape[1] - 1)      # the columns of y1, y'1
    return (np.ascontiguousarray(np.delete(poly, end, axis=1)),
            np.ascontiguousarray(poly[:, end]))


class ContactEvent(NamedTuple):
    """One contact switch: time (s), tyre index, ``'lift-off'`` or ``'landing'``."""

    t: float
    wheel: int
    kind: str


@dataclasses.dataclass(eq=False)
class ContactMode:
    """
    The linear model of one contact mode (bit w of ``mode``: tyre w airborne).

    ``A``, ``B``, ``f``: s' = A s + B [y, y'] + f with s = [x, x'] (f from the static shares the
    airborne tyres no longer carry); ``accel`` (n x (2n + 2w)) and ``accel_f`` (n,):
    x'' = accel @ [x, x', y, y'] + accel_f.
    """

    mode: int
    airborne: tuple[bool, ...]
    K: np.ndarray
    C: np.ndarray
    K_y: np.ndarray
    C_y: np.ndarray
    f_gen: np.ndarray          # (n,) constant generalized force, N (N m for theta)
    A: np.ndarray
    B: np.ndarray
    f: np.ndarray              # (2n,) = [0, M^-1 f_gen]
    accel: np.ndarray
    accel_f: np.ndarray
    scale: np.ndarray          # state scaling [x, x' / omega0] of the series
    a_scaled: np.ndarray       # D A D^-1
    a_norm: float              # 1-norm of a_scaled
    linear: VehicleModel | None = None   # mode 0: the model (its DiscreteModel is the step)
    _steps: dict = dataclasses.field(default_factory=dict)
    series: tuple | None = None         # the sub-step polynomial (built on first use)
    guard_rates: np.ndarray | None = None   # [F; delta; F'; delta'] map (ContactModel.guards)

    def step_matrix(self, dt: float) -> np.ndarray:
        """Exact step over ``dt`` (cached): s1 = S @ [s0, y0, y'0, y1, y'1, 1]."""
        mat = self._steps.get(dt)
        if mat is None:
            if self.linear is not None:
                # All tyres on the road: the model's own DiscreteModel, no constant forcing.
                d = discretize(self.linear, dt)
                phi, gamma, gamma_f = d.Phi, d.Gamma, np.zeros(d.Phi.shape[0])
            else:
                phi, gamma, gamma_f = hermite_step(self.A, self.B, dt, self.f)
            mat = np.ascontiguousarray(np.hstack([phi, gamma, gamma_f[:, None]]))
            mat.setflags(write=False)
            self._steps[dt] = mat
        return mat

    def propagate(self, h: float, s0: np.ndarray, u0: np.ndarray, u1: np.ndarray) -> np.ndarray:
        """
        Exact state after a sub-step of length ``h`` (s) from ``s0``, input u0 -> u1 (Hermite).

        The numbers of ``hermite_step`` for ``h`` (the Taylor series of the normalized-time step
        in the scaled state), summed as one polynomial in rho = h ||A_s|| built once per mode. A
        sub-step too long for one series is integrated in equal pieces, each driven by its part
        of the same Hermite cubic (a cubic is its own Hermite interpolant): the same input,
        integrated exactly.
        """
        if s0.shape[0] == 0:
            return np.zeros(0)
        rho = h * self.a_norm
        if rho <= _SERIES_NORM_LIMIT:
            return self._series(rho, self._series_lead(s0, u0, rho), u1)
        if not rho <= _SERIES_NORM_LIMIT * _MAX_PIECES:
            phi, gamma, gamma_f = hermite_step(self.A, self.B, h, self.f)
            return phi @ s0 + gamma @ np.concatenate([u0, u1]) + gamma_f
        pieces = math.ceil(rho / _SERIES_NORM_LIMIT)
        w = u0.shape[0] // 2
        # The cubic y(sigma) = y0 + h y'0 sigma + c2 sigma^2 + c3 sigma^3, sigma = tau / h.
        y0, hd0, hd1 = u0[:w], h * u0[w:], h * u1[w:]
        dy = u1[:w] - y0
        c2 = 3.0 * dy - 2.0 * hd0 - hd1
        c3 = hd0 + hd1 - 2.0 * dy
        s, ua = s0, u0
        for k in range(1, pieces + 1):
            if k == pieces:
                ub = u1
            else:
                sig = k / pieces
                ub = np.concatenate([y0 + sig * (hd0 + sig * (c2 + sig * c3)),
                                     (hd0 + sig * (2.0 * c2 + sig * 3.0 * c3)) / h])
            s, ua = self._series(rho / pieces, self._series_lead(s, ua, rho / pieces), ub), ub
        return s

    def propagator(self, s0: np.ndarray, u0: np.ndarray) -> Callable:
        """
        Return ``at(h, u1)``, the same as ``propagate(h, s0, u0, u1)``, for many h and u1.

        The part of the series from s0 and u0 is summed once (the trials of an event search
        all start from one point).
        """
        lead = []

        def at(h: float, u1: np.ndarray) -> np.ndarray:
            rho = h * self.a_norm
            if not (rho <= _SERIES_NORM_LIMIT and s0.shape[0]):
                return self.propagate(h, s0, u0, u1)
            if not lead:
                lead.append(self._series_lead(s0, u0, _SERIES_NORM_LIMIT))
            return self._series(rho, lead[0], u1)
        return at

    def _series_lead(self, s0: np.ndarray, u0: np.ndarray, rho: float) -> np.ndarray:
        """Return the L_p z of the series from s0, u0 and the constant (rows p, i) up to rho."""
        if self.series is None:
            lead, tail = _series_matrix(self.a_scaled, self.a_norm, self.scale, self.B, self.f)
            lead.setflags(write=False)
            tail.setflags(write=False)
            self.series = (lead, tail)
        cut = (_series_terms(rho) + 3) * s0.shape[0]
        return self.series[0][:cut].dot(np.concatenate((s0, u0, _ONE)))

    def _series(self, rho: float, lead: np.ndarray, u1: np.ndarray) -> np.ndarray:
        """Sum the series of ``propagate`` at rho <= the series limit: sum_p rho^p L_p z."""
        # The terms N^k rho^k up to the last above 2^-56, times up to h^2 from the input.
        rows = _series_terms(rho) + 3
        cut = rows * self.scale.shape[0]
        return (rho ** _P_RANGE[:rows]).dot(
            (lead[:cut] + self.series[1][:cut].dot(u1)).reshape(rows, -1))


@lru_cache(maxsize=64)
def contact_model(model: VehicleModel) -> ContactModel:
    """Return the ContactModel of ``model`` (cached per model, like ``discretize``)."""
    return ContactModel(model)


def _check_tyre_columns(model: VehicleModel) -> None:
    """Check that the tyre columns of K_y, C_y are k_w R_w^T, c_w R_w^T (true of every model)."""
    for j in range(model.n_wheels):
        for name, mat, coef in (('K_y', model.K_y, model.tyre_k),
                                ('C_y', model.C_y, model.tyre_c)):
            expect = coef[j] * model.R[j]
            scale = max(float(np.max(np.abs(expect))), 1e-300)
            if np.max(np.abs(mat[:, j] - expect)) > 1e-12 * scale:
                raise ValueError(f"{model.kind}: column {j} of {name} is not the tyre's "
                                 f'{name[0].lower()}_w R_w^T; lift-off cannot be modelled')


class ContactModel:
    """
    Contact modes of one model, their exact steps and the event location (see the module doc).

    ``guards(cm, s, u)`` returns the tyre forces, spring compressions and their rates at a
    state, ``distances_of(mode, g)`` the signed distances d_w (m) from them and the tyres that
    switch there; ``advance`` integrates one step with its contact events.
    """

    def __init__(self, model: VehicleModel) -> None:
        self.model = model
        n, w = model.n_dof, model.n_wheels
        self.n_dof, self.n_wheels = n, w
        if n:
            _check_tyre_columns(model)
        self.static = np.asarray(model.static_loads, dtype=float)
        self.k = np.asarray(model.tyre_k, dtype=float)
        self.c = np.asarray(model.tyre_c, dtype=float)
        self.k_list, self.c_list = self.k.tolist(), self.c.tolist()
        r = np.asarray(model.R, dtype=float)
        self.R = r
        self._minv = np.linalg.inv(model.M) if n else np.zeros((0, 0))
        # [F_w - S_w; delta_w - S_w / k_w] = guard_map @ [x, x', y, y'].
        eye = np.eye(w)
        force = np.hstack([-self.k[:, None] * r, -self.c[:, None] * r, np.diag(self.k),
                           np.diag(self.c)])
        gap = np.hstack([-r, np.zeros((w, n)), eye, np.zeros((w, w))])
        self.guard_map = np.ascontiguousarray(np.vstack([force, gap]))
        # The static model has no tyre spring (k = 0) and no contact modes to switch: its gap
        # guard is never crossed.
        deflection = np.divide(self.static, self.k, out=np.full(w, np.inf), where=self.k > 0)
        self.guard_offset = np.concatenate([self.static, deflection])
        self._modes: dict[int, ContactMode] = {}

    def prepare(self, dt: float) -> None:
        """Build every contact mode and its exact step at ``dt`` now (a few expm, done once)."""
        if self.n_dof:
            for mode in range(self.n_modes):
                self.mode(mode).step_matrix(dt)

    @property
    def n_modes(self) -> int:
        """Return the number of contact modes, 2^n_wheels."""
        return 1 << self.n_wheels

    def mode(self, mode: int) -> ContactMode:
        """Return the linear model of contact mode ``mode`` (cached)."""
        cached = self._modes.get(mode)
        if cached is not None:
            return cached
        if not 0 <= mode < self.n_modes:
            raise ValueError(f'contact mode must be in [0, {self.n_modes}), got {mode!r}')
        m = self.model
        n, w = self.n_dof, self.n_wheels
        air = tuple(bool((mode >> j) & 1) for j in range(w))
        kk, cc = np.array(m.K, dtype=float), np.array(m.C, dtype=float)
        k_y, c_y = np.array(m.K_y, dtype=float), np.array(m.C_y, dtype=float)
        f_gen = np.zeros(n)
        for j in range(w):
            if air[j]:
                rj = self.R[j]
                kk -= self.k[j] * np.outer(rj, rj)
                cc -= self.c[j] * np.outer(rj, rj)
                k_y[:, j] = 0.0
                c_y[:, j] = 0.0
                f_gen -= self.static[j] * rj
        minv = self._minv
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -minv @ kk
        a[n:, n:] = -minv @ cc
        b = np.zeros((2 * n, 2 * w))
        b[n:, :w] = minv @ k_y
        b[n:, w:] = minv @ c_y
        f = np.concatenate([np.zeros(n), minv @ f_gen])
        accel = np.hstack([-minv @ kk, -minv @ cc, minv @ k_y, minv @ c_y])
        scale = state_scale(a) if n else np.zeros(0)
        a_scaled = (scale[:, None] * a) / scale[None, :] if n else a
        a_norm = float(np.abs(a_scaled).sum(axis=0).max()) if n else 0.0
        for arr in (kk, cc, k_y, c_y, f_gen, a, b, f, accel):
            arr.setflags(write=False)
        cm = ContactMode(mode, air, kk, cc, k_y, c_y, f_gen, a, b, f, accel, minv @ f_gen,
                         scale, a_scaled, a_norm, m if mode == 0 else None)
        cm.guard_rates = self._guard_rates(cm)
        self._modes[mode] = cm
        return cm

    def _guard_rates(self, cm: ContactMode) -> np.ndarray:
        """
        Return G: [F, delta, F' - c y'', delta'] = G @ [s, u, 1] in mode ``cm``.

        F, delta as ``guard_map``; F'_w = k_w (y'_w - R_w x') + c_w (y''_w - R_w x'') without
        its c_w y''_w (the road's curvature, not in [s, u]); delta'_w = y'_w - R_w x';
        x'' = accel @ [s, u] + accel_f.
        """
        n, w = self.n_dof, self.n_wheels
        r = self.R
        gap_rate = np.hstack([np.zeros((w, n)), -r, np.zeros((w, w)), np.eye(w)])
        force_rate = self.k[:, None] * gap_rate - self.c[:, None] * (r @ cm.accel)
        offset = np.concatenate([self.guard_offset, -self.c * (r @ cm.accel_f), np.zeros(w)])
        mat = np.hstack([np.vstack([self.guard_map, force_rate, gap_rate]), offset[:, None]])
        mat.setflags(write=False)
        return mat

    # -- guards ------------------------------------------------------------------------------
    def forces(self, s: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear tyre forces F_w (N) and spring compressions delta_w (m) at state s, input u."""
        g = self.guard_map @ np.concatenate([s, u]) + self.guard_offset
        w = self.n_wheels
        return g[:w], g[w:]

    def guards(self, cm: ContactMode, s: np.ndarray, u: np.ndarray) -> list:
        """Return [F, delta, F' - c y'', delta'] (4w floats) at state s, input u in mode cm."""
        return cm.guard_rates.dot(np.concatenate((s, u, _ONE))).tolist()

    def distances_of(self, mode: int, g: list) -> tuple[list, list]:
        """Signed distances d_w (m) from the guards ``g``, and the tyres that switch there."""
        w = self.n_wheels
        d, switched = [], []
        for j, k in enumerate(self.k_list):
            fk = g[j] / k
            if (mode >> j) & 1:
                dj = max(-g[w + j], -fk)
                if dj < 0.0:
                    switched.append(j)
            else:
                dj = fk
                if dj <= 0.0:
                    switched.append(j)
            d.append(dj)
        return d, switched

    def distances(self, mode: int, s: np.ndarray, u: np.ndarray) -> tuple[list, list]:
        """Signed distances d_w (m) to the switching surfaces, and the tyres that switch here."""
        return self.distances_of(mode, self.guards(self.mode(mode), s, u))

    def mode_of_state(self, s: np.ndarray, u: np.ndarray) -> int:
        """Return the contact mode of a state: tyre w airborne unless delta_w > 0 and F_w > 0."""
        force, gap = self.forces(s, u)
        mode = 0
        for j in range(self.n_wheels):
            if not (force[j] > 0.0 and gap[j] > 0.0):
                mode |= 1 << j
        return mode

    # -- one step with events -------------------------------------------------------------
    def advance(self, mode: int, dt: float, s0: np.ndarray, u0: np.ndarray, u1: np.ndarray,
                road_at: Callable[[float], np.ndarray], t0: float = 0.0,
                s_end: np.ndarray | None = None, tol: float = EVENT_TOL,
                max_events: int = MAX_EVENTS_PER_STEP
                ) -> tuple[np.ndarray, int, list[ContactEvent]]:
        """
        Integrate one step of ``dt`` from state ``s0`` in contact mode ``mode``.

        ``u0``, ``u1``: road input [y, y'] per tyre at the step's start and end;
        ``road_at(tau)`` returns it at ``tau`` s into the step; ``t0`` the start time (for the
        event times); ``s_end`` the end state in ``mode`` if already known. Returns the end state,
        the end mode and the events, in time order.
        """
        events: list[ContactEvent] = []
        ta, sa, ua, mode_a, ga = 0.0, s0, u0, mode, None
        while True:
            cm = self.mode(mode_a)
            if ta == 0.0:
                sb = s_end if s_end is not None else (
                    cm.step_matrix(dt) @ np.concatenate([s0, u0, u1, _ONE]))
            else:
                sb = cm.propagate(dt - ta, sa, ua, u1)
            gb = self.guards(cm, sb, u1)
            db = self.distances_of(mode_a, gb)
            if not db[1] or len(events) >= max_events:
                return sb, mode_a, events
            if ga is None:
                ga = self.guards(cm, sa, ua)
            b, sb, ub, switched = locate(
                self, cm, mode_a, ta, sa, ua, ga, dt, sb, u1, gb, db, road_at, tol)
            for j in switched:
                kind = 'landing' if (mode_a >> j) & 1 else 'lift-off'
                events.append(ContactEvent(float(t0 + b), j, kind))
                mode_a ^= 1 << j
            ta, sa, ua, ga = b, sb, ub, None
            if ta >= dt:
                return sa, mode_a, events
