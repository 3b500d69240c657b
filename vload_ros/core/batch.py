"""Batch simulation: whole load histories, in memory or streamed in chunks (vload-sim).

The batch path runs the same ``DiscreteModel`` recurrence as the node's ``Stepper`` (the reference
path, ``method='step'``), vectorized over time (``method='fast'``, the default); the two agree to
rounding (test/test_batch_fast.py: 1e-10 of each column's range, ~1e-13 in practice).

Fast path (figures in BENCHMARKS.md)
------------------------------------
The recurrence ``s_{k+1} = Phi s_k + G0 u_k + G1 u_{k+1}`` (``G0``, ``G1`` the halves of Gamma
acting on the step's start and end inputs, ``u = [y, y']`` per tyre) is linear and time
invariant, so it is evaluated in blocks of ``L = _BLOCK`` steps. With ``S'_b = S_b - G1 u_{bL}``
(``S_b`` the state at the start of block b)::

    s_{bL+i} = Phi^i S'_b + sum_{j<=i} H_ij u_{bL+j}                   (i = 0 .. L-1)
    S'_{b+1} = Phi^L S'_b + sum_{j<L}  E_j  u_{bL+j}

with constant matrices ``H_ij``, ``E_j`` (``_block_plan``). Every state of a chunk then comes
from one batched matrix product ``[u_0(block), u_1(block), ..., Z_b] @ H`` (BLAS, written so that
each state is one contiguous time series), and only the block-start recursion, L times shorter
than the run, is sequential. x'' and the tyre forces are one more product, of the Stepper's own
``OutputMap`` matrices with ``[x, x', y, y']``.

The block-start recursion runs in modal coordinates, ``Phi^L = V diag(mu) V^-1``: every mode is
a first-order complex recursion (``scipy.signal.lfilter``, compiled); of a conjugate pair only
one mode is computed (``S' = sum 2 Re(v zeta)``) and ``V^-1`` is folded into ``E``. The basis is
computed for the state scaled as [x, x' / omega0], which keeps it well conditioned (``cond(V)``
of the presets <= 5.2 at 1 ms). If it is ill-conditioned anyway (``cond(V) > _MODAL_COND_LIMIT``,
a (nearly) defective Phi, e.g. critical damping) or the modes are not exact conjugate pairs, the
recursion runs on the complex Schur form ``Phi^L = Q T Q^H`` instead (unitary Q, always well
conditioned), by back substitution one triangular row at a time, each again a first-order
lfilter (about 3x slower than the modal recursion, still a small part of a step's cost).

The road under the tyres of a ``RoadProfile`` (and of the RoadProfile parts of a
``SuperposedRoad``) is evaluated here in a batch-only form (``_profile_eval``) that gives the same
numbers, bit for bit, as ``RoadProfile.elevation`` / ``slope``: the Hermite coefficients are
computed once per grid interval a chunk touches instead of once per sample, and the clips of the
general path (no-ops on the grid) are skipped; off the grid the road's own methods are used. A
probe at the start of every run checks the bit-identity against the road's methods and falls back
to them if road.py's interpolation changed. Any other road is evaluated by its own methods.

Wheel lift-off (``contact.py``): the fast path is the linear model (every tyre on the road) and
is used while every tyre force at the samples is positive. From the sample before the first one
that is not, the Stepper integrates the contact events exactly (started with ``set_state`` from
the fast path's state there) until every tyre is on the road again at a sample; the fast path
resumes from the Stepper's state at that sample, with a short first chunk (``_RESUME_STEPS``)
growing back to ``chunk_steps``. So both methods give the same results with lift-off too, and a
run without any costs only one check of the contact flags per chunk.

Working memory is O(chunk_steps): the output columns of a chunk are views of a few chunk-sized
arrays, plus the block matrix (about 5 values per step) and the road temporaries of one
``_ROAD_ROWS`` sub-block; ``simulate`` fills preallocated result arrays chunk by chunk. Every BLAS
call is sized to run on one thread (on this 2-core machine two BLAS threads were slower and, with
their busy-waiting, took the core the rest of the pipeline needed).
"""
from __future__ import annotations

import dataclasses
import math
import sys
import threading
from functools import lru_cache
from typing import Iterator

import numpy as np
from scipy.linalg import schur
from scipy.signal import lfilter

from .discretize import DiscreteModel, discretize
from .models import VehicleModel, check_initial_state, start_state
from .road import RoadProfile, SuperposedRoad
from .simulate import OutputMap, Stepper, check_speed

#: Steps per block of the block recursion (the output matrix product costs O(L) per step, the
#: sequential recursion O(1 / L)).
_BLOCK = 16
#: Rows (steps) per sub-block of the road evaluation, so its temporaries stay in cache; a multiple
#: of _BLOCK.
_ROAD_ROWS = 16384
#: Blocks per output matrix product: small enough for the operands to stay in cache (and for
#: OpenBLAS to run it on one thread, which on 2 cores was faster and steadier than two).
_GEMM_STEPS = 7168
#: Steps per product for the algebraic outputs (x'', Fdyn).
_ALG_ROWS = 4096
#: Steps of the first fast chunk after the Stepper handed back (then x4 per chunk up to
#: chunk_steps): on a road with frequent lift-offs a long chunk would mostly be recomputed.
_RESUME_STEPS = 256
#: Largest condition number of the eigenvector matrix for the modal recursion; above it the Schur
#: form is used. The modal path's deviation from the step-by-step recurrence grows like
#: eps * cond(V) * (number of blocks over which a mode decays).
_MODAL_COND_LIMIT = 1e3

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


# -- block recursion --------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class _BlockPlan:
    """Constant matrices of the block recursion of one DiscreteModel (see the module docstring).

    One row of the block matrix X holds one block of L steps, input by input::

        X[b] = [u_0(bL .. bL+L-1), u_1(bL .. bL+L-1), ..., Z_b (nz)]        (K = nu L + nz)

    and ``(X @ H[r])[b, i]`` is state r at step bL + i, so ``X @ H`` of shape (ns, nb, L) holds
    every state as one contiguous time series. The recursion runs on S'_b = S_b - G1 u(bL) (G1
    the columns of Gamma on the step-end input), whose input ``X[b, :nu L] @ E`` involves the
    block's own inputs only (complex, as interleaved real/imaginary columns, in the recursion's
    coordinates); H adds G1 u(bL) back. Z_b represents S'_b: modal ``[Re zeta_1, Im zeta_1,
    ...]`` (one mode per conjugate pair), Schur S'_b itself.
    """

    L: int
    ns: int                  # states (2 n)
    nu: int                  # inputs per step (2 w)
    nz: int                  # columns of Z
    H: np.ndarray            # (ns, nu L + nz, L)
    E: np.ndarray            # (nu L, 2 nr) interleaved re/im, nr recursion coordinates
    G1: np.ndarray           # (ns, nu) the step-end input columns of Gamma
    method: str              # 'modal', 'schur' or 'none' (no states)
    pole: np.ndarray         # (nr,) complex: eigenvalues of Phi^L (modal) or diag(T) (schur)
    to_rec: np.ndarray       # (nr, ns) complex: state -> recursion coordinates
    T: np.ndarray | None     # schur: upper triangular (ns, ns)
    Q: np.ndarray | None     # schur: unitary (ns, ns), S = Re(Q w)
    cond: float              # condition number of the eigenvector matrix (inf if not used)


def _interleave(m: np.ndarray) -> np.ndarray:
    """(r, c) complex -> (c, 2 r) real with columns [Re row 0, Im row 0, Re row 1, ...]."""
    out = np.empty((m.shape[1], 2 * m.shape[0]))
    out[:, 0::2] = m.real.T
    out[:, 1::2] = m.imag.T
    return out


def _modal_basis(phi: np.ndarray, phi_l: np.ndarray, dt: float):
    """Modal decomposition of ``phi_l`` = Phi^L for the block recursion.

    Returns the kept eigenvalues (one per conjugate pair), eigenvectors, weights (1 real mode,
    2 pair), the matching rows of V^-1 and cond(V); None if the eigenbasis is ill-conditioned or
    the modes are not in exact conjugate pairs. The eigenbasis is computed for the state scaled
    as [x, x' / omega0], omega0 the geometric mean of the slowest and fastest modal frequency of
    Phi, which conditions it much better (hcm4 preset at 1 ms: cond(V) 71 -> 5), and directly for
    Phi^L (V diag(mu) V^-1 reproduces Phi^L to ~1e-15 instead of 3e-14 with mu = lambda^L): the
    modal path then follows the step-by-step recurrence to ~1e-13 instead of ~5e-12.
    """
    n = phi.shape[0] // 2
    with np.errstate(divide='ignore'):
        omega = np.abs(np.log(np.linalg.eigvals(phi).astype(complex))) / dt
    omega = omega[np.isfinite(omega) & (omega > 0)]
    omega0 = float(np.sqrt(omega.min() * omega.max())) if omega.size else 1.0
    scale = np.r_[np.ones(n), np.full(n, 1.0 / omega0)]
    lam, vec_s = np.linalg.eig(scale[:, None] * phi_l / scale[None, :])
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(vec_s))):
        return None
    cond = float(np.linalg.cond(vec_s))
    if not cond <= _MODAL_COND_LIMIT:
        return None
    vinv_s = np.linalg.inv(vec_s)
    keep, weight = [], []
    used = np.zeros(lam.size, dtype=bool)
    for p in range(lam.size):
        if used[p]:
            continue
        used[p] = True
        if lam[p].imag == 0.0:
            if np.any(vec_s[:, p].imag != 0.0):
                return None
            keep.append(p)
            weight.append(1.0)
            continue
        # The partner must be the exact conjugate (LAPACK returns pairs so for a real Phi).
        partner = [q for q in range(lam.size) if not used[q] and lam[q] == np.conj(lam[p])
                   and np.array_equal(vec_s[:, q], np.conj(vec_s[:, p]))]
        if not partner:
            return None
        used[partner[0]] = True
        keep.append(p if lam[p].imag > 0 else partner[0])
        weight.append(2.0)
    keep = np.array(keep, dtype=np.intp)
    # Back to the physical state: V = scale^-1 V_s, V^-1 = V_s^-1 scale.
    vec = vec_s[:, keep] / scale[:, None]
    vinv = vinv_s[keep] * scale[None, :]
    return lam[keep], vec, np.array(weight), vinv, cond


@lru_cache(maxsize=32)
def _block_plan(d: DiscreteModel, L: int = _BLOCK, force_schur: bool = False) -> _BlockPlan:
    """Build (and cache per DiscreteModel) the block recursion matrices."""
    model = d.model
    ns, nu = 2 * model.n_dof, 2 * model.n_wheels
    g0, g1 = d.gamma_now, d.gamma_next
    powers = [np.eye(ns)]
    for _ in range(L):
        powers.append(d.Phi @ powers[-1])
    # State at step bL + i from input q at step bL + j (0 <= j <= i < L):
    #   Phi^(i-1-j) G0 [j < i] + Phi^(i-j) G1, the j = 0 term of G1 because Z holds S'_b.
    h_u = np.zeros((ns, nu, L, L))                      # [state, q, j, i]
    for i in range(L):
        for j in range(i + 1):
            blk = powers[i - j] @ g1
            if j < i:
                blk = blk + powers[i - 1 - j] @ g0
            h_u[:, :, j, i] = blk
    h_u = h_u.reshape(ns, nu * L, L)
    # Recursion on S'_b = S_b - G1 u(bL): S'_{b+1} = Phi^L S'_b + sum_j E_j u(bL + j) with
    # E_j = Phi^(L-1-j) G0 + Phi^(L-j) G1 (the j = 0 term of G1 from Phi^L G1 u(bL)).
    e_s = np.zeros((ns, nu, L))                         # [state, q, j]
    for j in range(L):
        e_s[:, :, j] = powers[L - 1 - j] @ g0 + powers[L - j] @ g1
    e_s = e_s.reshape(ns, nu * L)

    if ns == 0:
        empty = np.zeros((0, nu * L, L))
        return _BlockPlan(L, ns, nu, 0, empty, np.zeros((nu * L, 0)), np.zeros((0, nu)), 'none',
                          np.zeros(0, complex), np.zeros((0, 0), complex), None, None, np.inf)
    modal = None if force_schur else _modal_basis(d.Phi, powers[L], d.dt)
    if modal is not None:
        lam, vec, weight, vinv, cond = modal
        # s = sum_p weight_p Re(v_p zeta_p) = sum_p weight_p (Re v_p Re zeta_p - Im v_p Im zeta_p).
        r_z = np.empty((ns, 2 * lam.size))
        r_z[:, 0::2] = weight * vec.real
        r_z[:, 1::2] = -weight * vec.imag
        method, pole, to_rec, tmat, qmat = 'modal', lam, vinv, None, None
    else:
        tmat, qmat = schur(powers[L], output='complex')
        cond = np.inf
        r_z = np.eye(ns)
        method, pole, to_rec = 'schur', np.diag(tmat).copy(), qmat.conj().T
    nz = r_z.shape[1]
    h_z = np.empty((ns, nz, L))
    for i in range(L):
        h_z[:, :, i] = powers[i] @ r_z
    h = np.concatenate([h_u, h_z], axis=1)
    e = _interleave(to_rec @ e_s)
    for arr in (h, e, pole, to_rec):
        arr.setflags(write=False)
    return _BlockPlan(L, ns, nu, nz, h, e, g1, method, pole, to_rec, tmat, qmat, cond)


def _first_order(pole: complex, x: np.ndarray, y_prev: complex) -> np.ndarray:
    """y_k = pole y_{k-1} + x_k for k = 0.. with y_{-1} = y_prev (compiled, lfilter)."""
    y, _ = lfilter(np.ones(1, dtype=complex), np.array([1.0, -pole]), x,
                   zi=np.array([pole * y_prev]))
    return y


def _block_states(plan: _BlockPlan, x: np.ndarray, s0: np.ndarray) -> None:
    """Fill Z (the last nz columns of the block matrix x) from the chunk's start state s0."""
    L, nu, nb = plan.L, plan.nu, x.shape[0]
    # S'_0 = s0 - G1 u(first): x[0, q L] is input q at the chunk's first step.
    r0 = plan.to_rec @ (s0 - plan.G1 @ x[0, 0:nu * L:L])
    if nb > 1:
        forcing = np.empty((nb - 1, plan.E.shape[1]))
        gemm_blocks = max(1, _GEMM_STEPS // L)
        for b0 in range(0, nb - 1, gemm_blocks):
            b1 = min(b0 + gemm_blocks, nb - 1)
            np.matmul(x[b0:b1, :nu * L], plan.E, out=forcing[b0:b1])
        forcing = forcing.view(np.complex128)        # (nb - 1, nr)
    if plan.method == 'modal':
        z = x[:, nu * L:].view(np.complex128)        # (nb, nr) view into x
        z[0] = r0
        if nb > 1:
            for p in range(r0.size):
                z[1:, p] = _first_order(plan.pole[p], forcing[:, p], r0[p])
        return
    # Schur: w_{b+1} = T w_b + Q^H e_b, back substitution from the last row of T.
    t = plan.T
    ns = plan.ns
    wv = np.empty((nb, ns), dtype=complex)
    wv[0] = r0
    if nb > 1:
        for i in range(ns - 1, -1, -1):
            inp = forcing[:, i]
            if i < ns - 1:
                inp = inp + wv[:-1, i + 1:] @ t[i, i + 1:]
            wv[1:, i] = _first_order(t[i, i], inp, r0[i])
    x[:, nu * L:] = (wv @ plan.Q.T).real


# -- road evaluation --------------------------------------------------------------------------

def _node_slopes(z: np.ndarray, a: int, b: int) -> np.ndarray:
    """``np.gradient(z)[a:b + 1]``, the RoadProfile node slopes (grid units), from a window."""
    n = z.size
    m = np.empty(b - a + 1)
    ja, jb = max(a, 1), min(b, n - 2)
    if jb >= ja:
        # Central differences / 2 (times 0.5, exact), one-sided at the ends, as np.gradient.
        inner = m[ja - a:jb - a + 1]
        np.subtract(z[ja + 1:jb + 2], z[ja - 1:jb], out=inner)
        inner *= 0.5
    if a == 0:
        m[0] = z[1] - z[0]
    if b == n - 1:
        m[-1] = z[n - 1] - z[n - 2]
    return m


def _new_array(name: str, shape: tuple, dtype=np.float64) -> np.ndarray:
    return np.empty(shape, dtype=dtype)


def _profile_eval(road: RoadProfile, x: np.ndarray, y_out: np.ndarray,
                  scratch=_new_array) -> np.ndarray:
    """Elevation (into ``y_out``) and slope (returned) of ``road`` at chainages ``x`` (w, r).

    Bit for bit what ``road.elevation(x)`` and ``road.slope(x)`` return, for ``x`` non-decreasing
    along its last axis (each tyre of a vehicle at speed >= 0 is one row). On the grid the Hermite
    coefficients of every interval the call touches are computed once instead of once per sample,
    and the clips of the general path (no-ops there) are skipped; the columns where a tyre is off
    the grid or at its last sample are left to the road's own methods. Temporaries come from
    ``scratch(name, shape, dtype)`` (the slope returned may be one, valid until the next call).
    """
    x0, z = road.x0, road.z
    n = z.size
    inv_dx = 1.0 / road.dx
    shape = x.shape
    u = np.subtract(x, x0, out=scratch('road_u', shape))
    u *= inv_dx
    # Non-decreasing along the last axis: the extremes are in the first and last column.
    lo = float(u[:, 0].min())
    hi = float(u[:, -1].max())
    if not (0.0 <= lo and hi < n - 1):
        # Columns [c0, c1) have every tyre on the grid (0 <= u < n - 1).
        c0 = max(int(np.searchsorted(row, 0.0, 'left')) for row in u)
        c1 = min(int(np.searchsorted(row, n - 1, 'left')) for row in u)
        s = np.empty(x.shape)
        for a, b in ((0, c0), (c1, x.shape[1])):
            if b > a:
                y_out[:, a:b] = road.elevation(x[:, a:b])
                s[:, a:b] = road.slope(x[:, a:b])
        if c1 > c0:
            s[:, c0:c1] = _profile_eval(road, x[:, c0:c1], y_out[:, c0:c1], scratch)
        return s
    # 0 <= u < n - 1: i = floor(u) in [0, n - 2]. For an integer a <= u (< 2**53), u - a is
    # exact, so t = (u - a) - floor(u - a) == u - floor(u), the road's t, bit for bit.
    a = int(lo)
    b = int(hi)
    u -= a
    fl = np.floor(u, out=scratch('road_fl', shape))
    t = u
    t -= fl
    idx = fl.astype(np.intp)
    m = _node_slopes(z, a, b + 1)
    z0 = z[a:b + 1]
    m0 = m[:-1]
    m1 = m[1:]
    dz = z[a + 1:b + 2] - z0
    c2 = 3.0 * dz - 2.0 * m0 - m1
    c3 = m0 + m1 - 2.0 * dz
    # mode='wrap' skips the bounds error check (the indices are in range by construction).
    g_z0 = np.take(z0, idx, mode='wrap', out=scratch('road_z0', shape))
    g_m0 = np.take(m0, idx, mode='wrap', out=scratch('road_m0', shape))
    g_c2 = np.take(c2, idx, mode='wrap', out=scratch('road_c2', shape))
    g_c3 = np.take(c3, idx, mode='wrap', out=scratch('road_c3', shape))
    # Elevation z0 + t (m0 + t (c2 + t c3)), the same operations in the same order.
    tmp = np.multiply(t, g_c3, out=scratch('road_tmp', shape))
    tmp += g_c2
    tmp *= t
    tmp += g_m0
    tmp *= t
    np.add(g_z0, tmp, out=y_out)
    # Slope (m0 + t (2 c2 + 3 t c3)) / dx.
    s = np.multiply(3.0, t, out=scratch('road_s', shape))
    s *= g_c3
    np.multiply(g_c2, 2.0, out=tmp)
    s += tmp
    s *= t
    s += g_m0
    s *= inv_dx
    return s


def _profile_eval_matches(road: RoadProfile) -> bool:
    """True if ``_profile_eval`` reproduces ``road.elevation`` / ``slope`` here, bit for bit.

    A guard against road.py changing its interpolation: 2 x 24 points (grid points and
    fractions) in short windows at the start, middle and end of the grid, so that the probe
    costs well under a millisecond whatever the road's length.
    """
    n = road.n
    frac = np.array([0.0, 0.123456789, 0.5, 0.75, 0.999999, 0.3])
    for first in sorted({0, max(0, n // 2 - 2), max(0, n - 5)}):
        cells = np.arange(first, min(first + 4, n - 1))
        u = np.sort((cells[:, None] + frac[None, :]).ravel())
        x = road.x0 + u * road.dx
        x = np.vstack([x, x])[:, (x >= road.x0) & (x < road.x_end)]
        if x.shape[1] < 5:
            continue
        y = np.empty_like(x)
        try:
            s = _profile_eval(road, x, y)
        except Exception:                        # pragma: no cover - defensive
            return False
        # (2 x >= 5 points: the road's array path, not its few-wheel scalar path.)
        if not (np.array_equal(y, road.elevation(x)) and np.array_equal(s, road.slope(x))):
            return False
    return True


_PROBED: dict = {}


def _profile_fast_ok() -> bool:
    """``_profile_eval_matches`` on a random test profile, once per RoadProfile implementation.

    The arithmetic does not depend on the samples, so one probe per process (repeated if the
    class's methods are replaced) covers every profile; it costs about a millisecond.
    """
    key = (RoadProfile.__init__, RoadProfile.elevation, RoadProfile.slope)
    ok = _PROBED.get(key)
    if ok is None:
        rng = np.random.default_rng(8608)
        test = RoadProfile(-3.7, 0.05, np.cumsum(rng.normal(0.0, 0.002, 257)))
        ok = _PROBED[key] = _profile_eval_matches(test)
    return ok


def _road_evaluator(road, scratch=_new_array):
    """Return ``f(x, y_out) -> slope`` evaluating ``road`` (elevation into y_out) for a run.

    ``scratch(name, shape, dtype)`` provides the work arrays (see _Recycler.scratch).
    """
    profiles = [road] if type(road) is RoadProfile else (
        [p for p in road.parts if type(p) is RoadProfile] if type(road) is SuperposedRoad else [])
    fast = {id(p) for p in profiles} if profiles and _profile_fast_ok() else set()

    def part_eval(part, x, y_out):
        if id(part) in fast:
            return _profile_eval(part, x, y_out, scratch)
        y_out[...] = part.elevation(x)
        return part.slope(x)

    if type(road) is SuperposedRoad and fast:
        def evaluate(x, y_out):
            # As SuperposedRoad does: zeros, then the parts added in order.
            y_out[...] = 0.0
            s = np.zeros(x.shape)
            tmp = np.empty(x.shape)
            for part in road.parts:
                s += part_eval(part, x, tmp)
                y_out += tmp
            return s
        return evaluate
    return lambda x, y_out: part_eval(road, x, y_out)


# -- chunks -----------------------------------------------------------------------------------

def simulate_chunks(model: VehicleModel, road, speed: float, duration: float, dt: float,
                    start_x: float = 0.0, chunk_steps: int = 1 << 16,
                    method: str = 'fast', unilateral: bool = True,
                    initial_state: str = 'rest') -> Iterator[dict[str, np.ndarray]]:
    """Yield the output columns in consecutive chunks of at most ``chunk_steps`` samples.

    The working memory is O(chunk_steps), so arbitrarily long runs can be streamed to a file.
    ``method`` is ``fast`` (block recursion in compiled code, see the module docstring) or
    ``step`` (the node's Stepper, the reference path). ``unilateral=False`` keeps every tyre
    bonded to the road (the linear model; a force <= 0 is only flagged), as the IRI requires.
    ``initial_state``: ``rest`` (x = 0, x' = 0) or ``quasi_static`` (the quasi-static state of
    the road under the tyres at t = 0, tyre forces at their static shares; see
    ``models.start_state``).
    """
    speed = check_speed(speed)
    initial_state = check_initial_state(initial_state)
    d = discretize(model, dt)
    if not (np.isfinite(duration) and duration >= 0.0):
        raise ValueError(f'duration (s) must be >= 0 s, got {duration!r}')
    chunk_steps = int(chunk_steps)
    if chunk_steps < 1:
        raise ValueError(f'chunk_steps must be >= 1, got {chunk_steps!r}')
    n_steps = int(np.floor(duration / d.dt + 1e-9))
    if method == 'step':
        yield from _chunks_stepper(model, road, speed, d.dt, start_x, n_steps, chunk_steps,
                                   unilateral, initial_state)
        return
    if method != 'fast':
        raise ValueError(f"method must be 'fast' or 'step', got {method!r}")
    yield from _chunks_fast(model, road, speed, d, float(start_x), n_steps, chunk_steps,
                            _block_plan(d), unilateral, initial_state=initial_state)


def respond_chunks(model: VehicleModel, inputs, dt: float, chunk_steps: int = 1 << 16,
                   initial_state: str = 'rest') -> Iterator[dict[str, np.ndarray]]:
    """The linear model's response to given tyre inputs, in chunks (as ``simulate_chunks``).

    ``inputs`` (samples, 2 wheels): ``[y per tyre, y' per tyre]`` at t = k dt, k = 0 ..
    samples - 1, i.e. the road elevation under each tyre (m) and its time derivative (m/s), in
    the layout ``scipy.signal.lsim`` takes (e.g. measured, or resampled from another code). The
    model starts in ``initial_state`` (``rest``: x = 0, x' = 0; ``quasi_static``: the
    quasi-static state of ``inputs[0]``) with the tyres bonded to the road (as
    ``unilateral=False``: without a road there is no contact geometry to locate a lift-off in).
    Columns as ``simulate_chunks`` gives them, without the chainages ``x_<wheel>``. Same exact
    discretization and engine: the numbers equal ``simulate_chunks`` on a road with these inputs.
    """
    initial_state = check_initial_state(initial_state)
    d = discretize(model, dt)
    w = model.n_wheels
    inputs = np.asarray(inputs, dtype=np.float64)
    if inputs.ndim != 2 or inputs.shape[1] != 2 * w or inputs.shape[0] < 1:
        raise ValueError(f'inputs must have shape (samples >= 1, {2 * w}: y and ydot per wheel), '
                         f'got {inputs.shape}')
    if not np.all(np.isfinite(inputs)):
        raise ValueError('inputs y (m) and ydot (m/s) must be finite')
    chunk_steps = int(chunk_steps)
    if chunk_steps < 1:
        raise ValueError(f'chunk_steps must be >= 1, got {chunk_steps!r}')
    yield from _chunks_fast(model, None, 0.0, d, 0.0, inputs.shape[0] - 1, chunk_steps,
                            _block_plan(d), unilateral=False, given=inputs,
                            initial_state=initial_state)


class _Recycler:
    """Arrays of earlier chunks that the consumer has released, for reuse.

    Fresh memory costs a page fault per 4 KiB page on first touch (1-10 us each on the benchmark
    VM, as much as computing the chunk), so the output arrays of a chunk are taken from a chunk
    the consumer no longer references, if there is one: every view of an array (a column)
    references the array, so a reference count at its baseline proves that nothing outside this
    object uses it. Chunks the consumer keeps are never touched. At most ``keep`` released sets
    are held; when the run's generator ends (and this object goes with it) they are left, up to
    ``_SPARE_BYTES``, to the next run in the same thread, so that repeated runs do not fault.
    """

    def __init__(self, keep: int = 3) -> None:
        self._sets: list[tuple[tuple, tuple]] = getattr(_SPARE, 'sets', [])
        self._scratch: dict[str, np.ndarray] = getattr(_SPARE, 'scratch', {})
        _SPARE.sets, _SPARE.scratch = [], {}      # this run's alone (nested runs: their own)
        self._keep = keep

    def scratch(self, name: str, shape: tuple, dtype=np.float64) -> np.ndarray:
        """A C-contiguous work array (contents undefined), never part of the output."""
        size = math.prod(shape)
        buf = self._scratch.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self._scratch[name] = np.empty(size, dtype=dtype)
        return buf[:size].reshape(shape)

    @staticmethod
    def _released(arrays: tuple) -> bool:
        # References: the held tuple, the loop variable and getrefcount's argument.
        return all(sys.getrefcount(a) <= _RELEASED_REFS for a in arrays)

    def take(self, specs: tuple) -> list[np.ndarray]:
        """Arrays of the (shape, dtype) ``specs``: a released set if one matches, else new."""
        for i, (held_specs, arrays) in enumerate(self._sets):
            if held_specs == specs and self._released(arrays):
                del self._sets[i]
                return list(arrays)
        return [np.empty(shape, dtype=dtype) for shape, dtype in specs]

    def give(self, specs: tuple, arrays) -> None:
        """Hold the arrays of a chunk just handed out, for when the consumer releases them."""
        self._sets.append((specs, tuple(arrays)))
        if len(self._sets) > self._keep:
            del self._sets[0]

    def __del__(self) -> None:
        # The run is over: leave the work arrays and the newest sets, up to _SPARE_BYTES, to the
        # thread's next run.
        try:
            size = sum(a.nbytes for a in self._scratch.values())
            _SPARE.scratch = self._scratch if size <= _SPARE_BYTES else {}
            spare = []
            for item in reversed(self._sets):
                size += sum(a.nbytes for a in item[1])
                if size > _SPARE_BYTES:
                    break
                spare.append(item)
            _SPARE.sets = spare[::-1]
        except Exception:                        # pragma: no cover - interpreter shutdown
            pass


#: Released output arrays left from one run to the next, per thread (see _Recycler).
_SPARE = threading.local()
#: At most this many bytes of them (3 chunks of hcm4 at the default 65536 steps: 37 MB).
_SPARE_BYTES = 64 << 20


def _baseline_refs() -> int:
    probe = (np.empty(1),)
    return max(sys.getrefcount(a) for a in probe)


#: Reference count of an array held only by a _Recycler set, as _Recycler._released sees it.
_RELEASED_REFS = _baseline_refs()


def _chunk_inputs(evaluate, speed: float, dt: float, start_x: float, offsets,
                  plan: _BlockPlan, first: int, t, wx, su, x, front, given=None) -> None:
    """Time, tyre chainages, road inputs [y, y'] and the block matrix (inputs part) of a chunk.

    Fills t (rows,), wx (w, rows), the last nu rows of su (ns + nu, rows), whose first ns rows are
    left for the states, and the inputs part of x (nb, K); ``front`` (rows,) is scratch. With
    ``given`` (the inputs [y, y'] per sample, (n, nu)) they are copied from it instead of
    evaluated on a road (no chainage: wx is left as it is); rows past its end hold its last
    sample (they only feed states after the run's end).
    """
    L, ns, nu, w = plan.L, plan.ns, plan.nu, len(offsets)
    nb, rows = x.shape[0], t.shape[0]
    np.multiply(np.arange(first, first + rows), dt, out=t)
    if given is not None:
        last = min(first + rows, given.shape[0])
        su[ns:, :last - first] = given[first:last].T
        if last - first < rows:
            su[ns:, last - first:] = given[last - 1:last].T
    else:
        # Chainages exactly as the Stepper computes them: start_x + v (k dt), + offset per tyre.
        np.multiply(t, speed, out=front)
        front += start_x
        for j, off in enumerate(offsets):
            np.add(front, off, out=wx[j])
        for r0 in range(0, rows, _ROAD_ROWS):
            r1 = min(r0 + _ROAD_ROWS, rows)
            slope = evaluate(wx[:, r0:r1], su[ns:ns + w, r0:r1])
            np.multiply(slope, speed, out=su[ns + w:, r0:r1])
    if ns:
        np.copyto(x[:, :nu * L].reshape(nb, nu, L),
                  su[ns:].reshape(nu, nb, L).transpose(1, 0, 2))


def _chunks_fast(model, road, speed, d, start_x, n_steps, chunk_steps, plan, unilateral=True,
                 given=None, initial_state='rest'):
    n, w = model.n_dof, model.n_wheels
    L, ns, nu = plan.L, plan.ns, plan.nu
    outmap = OutputMap(model)
    # x'' and Fdyn from [x, x', y, y'] (the Stepper's OutputMap), one product for both.
    algebraic = np.vstack([outmap.accel, outmap.force])
    offsets = [float(a) for a in model.wheel_offsets]
    static = np.asarray(model.static_loads, dtype=float)[:, None]
    total = n_steps + 1
    gemm_blocks = max(1, _GEMM_STEPS // L)
    recycler = _Recycler()
    evaluate = None if given is not None else _road_evaluator(road, recycler.scratch)
    # Not part of the output, reused from chunk to chunk (and run to run): the block matrix and
    # a chainage row.
    nb_max = min(chunk_steps + 1, total) // L + 1
    xbuf = recycler.scratch('x', (nb_max, nu * L + plan.nz))
    front_buf = recycler.scratch('front', (nb_max * L,))
    # Lift-off: the fast path is the linear model, valid while every tyre force is positive. From
    # the sample before one is not, the Stepper (exact contact events) takes over until every tyre
    # is on the road again; the fast path resumes from its state at that sample (``skip`` = 1: the
    # chunk's first row is the Stepper's), with short chunks growing back to chunk_steps.
    first, skip, grow, prev, stepper = 0, 0, chunk_steps, None, None
    while first < total:
        size = min(grow + skip, total - first)
        # Blocks cover the chunk plus the first step of the next one (its start state).
        nb = size // L + 1
        rows = nb * L
        specs = (((rows,), np.float64), ((w, rows), np.float64), ((ns + nu, rows), np.float64),
                 ((n + w, rows), np.float64), ((w, size), np.float64), ((w, size), np.bool_))
        t, wx, su, alg, ftot, cbool = recycler.take(specs)
        x = xbuf[:nb]
        _chunk_inputs(evaluate, speed, d.dt, start_x, offsets, plan, first, t, wx, su, x,
                      front_buf[:rows], given)
        if first == 0:
            # The start state from the road input at t = 0 as this chunk evaluated it (the
            # numbers the Stepper's reset evaluates there, so both paths start identically);
            # later chunks carry the state on (a Stepper hand-over resumes at a step >= 1).
            state = start_state(model, initial_state, su[ns:, 0])
        if ns:
            _block_states(plan, x, state)
            states = su[:ns].reshape(ns, nb, L)
            for b0 in range(0, nb, gemm_blocks):
                b1 = min(b0 + gemm_blocks, nb)
                np.matmul(x[b0:b1], plan.H, out=states[:, b0:b1])
            # The chunk starts from the carried state itself (exactly 0 at rest), not its
            # reconstruction from modal coordinates.
            su[:ns, 0] = state
        for r0 in range(0, rows, _ALG_ROWS):
            r1 = min(r0 + _ALG_ROWS, rows)
            np.matmul(algebraic, su[:, r0:r1], out=alg[:, r0:r1])
        np.add(alg[n:, :size], static, out=ftot)
        np.greater(ftot, 0.0, out=cbool)
        # First sample (after the skipped one) where a tyre force is not positive, else size.
        lift = size
        if unilateral and ns and not cbool[:, skip:].all():
            lift = skip + int(np.argmin(cbool[:, skip:].all(axis=0)))
        if lift == size:
            state = su[:ns, size].copy()
            prev = su[:ns, size - 1].copy()
        else:
            before = su[:ns, lift - 1].copy() if lift else prev
        np.maximum(ftot, 0.0, out=ftot)
        contact = cbool.view(np.int8)
        cols = {'t': t[skip:lift]}
        for i, dof in enumerate(model.dof_names):
            cols[dof] = su[i, skip:lift]
            cols[f'{dof}_dot'] = su[n + i, skip:lift]
            cols[f'{dof}_ddot'] = alg[i, skip:lift]
        for j, wheel in enumerate(model.wheel_names):
            if given is None:
                cols[f'x_{wheel}'] = wx[j, skip:lift]
            cols[f'y_{wheel}'] = su[ns + j, skip:lift]
            cols[f'F_{wheel}'] = ftot[j, skip:lift]
            cols[f'Fdyn_{wheel}'] = alg[n + j, skip:lift]
            cols[f'contact_{wheel}'] = contact[j, skip:lift]
        recycler.give(specs, (t, wx, su, alg, ftot, cbool))
        # Drop this frame's own references, so that only the consumer's count.
        del t, wx, su, alg, ftot, cbool, contact, x
        if lift > skip:
            yield cols
        del cols
        if lift == size:
            first += size
            skip, grow = 0, min(4 * grow, chunk_steps)
            continue
        if stepper is None:
            stepper = Stepper(model, road, speed, d.dt, start_x)
        if before is None:                       # a tyre is off the road at t = 0
            stepper.set_state(state, 0)
            rows_from = 0
        else:
            stepper.set_state(before, first + lift - 1, mode=0)
            rows_from = first + lift
        yield from _stepper_rows(stepper, rows_from, total, chunk_steps, until_contact=True)
        if stepper.mode:                         # the run ended with a tyre in the air
            return
        first, state, prev = stepper.step_count, stepper.state.copy(), None
        skip, grow = 1, min(_RESUME_STEPS, chunk_steps)


def _chunks_stepper(model, road, speed, dt, start_x, n_steps, chunk_steps, unilateral=True,
                    initial_state='rest'):
    stepper = Stepper(model, road, speed, dt, start_x, unilateral=unilateral,
                      initial_state=initial_state)
    yield from _stepper_rows(stepper, 0, n_steps + 1, chunk_steps, until_contact=False)


def _stepper_rows(stepper: Stepper, first: int, total: int, chunk_steps: int,
                  until_contact: bool) -> Iterator[dict[str, np.ndarray]]:
    """Columns of samples ``first`` .. from the Stepper's outputs, in chunks of chunk_steps.

    The Stepper is at sample ``first`` (then its outputs come first) or at ``first - 1``. Stops
    after the last sample (``total - 1``) or, with ``until_contact``, after the first sample with
    every tyre on the road (the Stepper stays there).
    """
    model = stepper.model
    n, w = model.n_dof, model.n_wheels
    out = None
    done = False
    while not done:
        size = min(chunk_steps, total - first)
        vals = np.empty((1 + 3 * n + 4 * w, size))     # t, x, x', x'', wheel x, y, F, Fdyn
        contact = np.empty((w, size), dtype=np.int8)
        filled = 0
        while filled < size:
            if stepper.step_count < first + filled:
                stepper.step()
            out = stepper.outputs(out)
            col = vals[:, filled]
            col[0] = out.t
            col[1:1 + n] = out.x
            col[1 + n:1 + 2 * n] = out.xdot
            col[1 + 2 * n:1 + 3 * n] = out.xddot
            o = 1 + 3 * n
            col[o:o + w] = out.wheel_x
            col[o + w:o + 2 * w] = out.wheel_y
            col[o + 2 * w:o + 3 * w] = out.force
            col[o + 3 * w:o + 4 * w] = out.force_dyn
            contact[:, filled] = out.contact
            filled += 1
            if until_contact and stepper.mode == 0:
                break
        first += filled
        done = first >= total or (until_contact and stepper.mode == 0)
        cols = {'t': vals[0, :filled]}
        for i, dof in enumerate(model.dof_names):
            cols[dof] = vals[1 + i, :filled]
            cols[f'{dof}_dot'] = vals[1 + n + i, :filled]
            cols[f'{dof}_ddot'] = vals[1 + 2 * n + i, :filled]
        o = 1 + 3 * n
        for j, wheel in enumerate(model.wheel_names):
            cols[f'x_{wheel}'] = vals[o + j, :filled]
            cols[f'y_{wheel}'] = vals[o + w + j, :filled]
            cols[f'F_{wheel}'] = vals[o + 2 * w + j, :filled]
            cols[f'Fdyn_{wheel}'] = vals[o + 3 * w + j, :filled]
            cols[f'contact_{wheel}'] = contact[j, :filled]
        yield cols


def simulate(model: VehicleModel, road, speed: float, duration: float, dt: float = 1e-3,
             start_x: float = 0.0, method: str = 'fast',
             unilateral: bool = True, initial_state: str = 'rest') -> SimulationResult:
    """Run a whole simulation in memory and return every output column (see simulate_chunks).

    The result arrays are allocated once and filled chunk by chunk (peak memory: the result plus
    one chunk).
    """
    d = discretize(model, dt)
    data: dict[str, np.ndarray] = {}
    pos = 0
    for chunk in simulate_chunks(model, road, speed, duration, dt, start_x, method=method,
                                 unilateral=unilateral, initial_state=initial_state):
        size = len(chunk['t'])
        if not data:
            total = int(np.floor(duration / d.dt + 1e-9)) + 1
            data = {name: np.empty(total, dtype=col.dtype) for name, col in chunk.items()}
        for name, col in chunk.items():
            data[name][pos:pos + size] = col
        pos += size
    return SimulationResult(model, d.dt, float(speed), data)
