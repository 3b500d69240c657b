"""Road profiles: the elevation z(x) (m) a vehicle drives over, and their generators.

Every road implements the :class:`Road` protocol: ``elevation(x)`` (m) and ``slope(x)``
(dz/dx, -) at any chainage x (m), vectorized, float64.  A Python ``float``/``int`` argument takes a
fast path that returns a ``float`` (a node evaluates two wheels a thousand times per second); any
array-like argument returns an ``np.ndarray`` of the same shape.

Roads:

* :class:`RoadProfile`: gridded, uniform spacing, C1 piecewise-cubic Hermite interpolation.
* :class:`FlatRoad`, :class:`HarmonicRoad`, :class:`BumpRoad`, :class:`StepRoad`,
  :class:`RampRoad`: analytic (exact elevation and slope, defined on the whole real line).
* :class:`SuperposedRoad`: the sum of roads, evaluated part by part so analytic parts stay exact.

Generators: :func:`iso8608` (random road of an ISO 8608:2016 class), :func:`harmonic`,
:func:`bump`, :func:`step`, :func:`ramp`, :func:`flat`, :func:`from_csv` (measured profile), and
the tyre enveloping filters :func:`envelope` / :func:`moving_average`.  See README.md, section Roads for the
method and references.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Protocol, Sequence, Union, runtime_checkable

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.signal import oaconvolve

ArrayLike = Union[float, Sequence[float], np.ndarray]

#: ISO 8608:2016 geometric-mean displacement PSD Gd(n0) at n0 = 0.1 cycles/m, in m^3, per class.
#: These are the class CENTRES (geometric mean of the class bounds), not the upper bounds.
ISO8608_GD0: Mapping[str, float] = {
    'A': 16e-6,
    'B': 64e-6,
    'C': 256e-6,
    'D': 1024e-6,
    'E': 4096e-6,
    'F': 16384e-6,
    'G': 65536e-6,
    'H': 262144e-6,
}
#: Reference spatial frequency of ISO 8608, cycles/m.
ISO8608_N0 = 0.1
#: Default spatial-frequency band of the generated roads, cycles/m (wavelengths 91 m to 0.35 m).
ISO8608_N_MIN = 0.011
ISO8608_N_MAX = 2.83

#: Bounds that keep every accepted road numerically meaningful: elevations, slopes and the
#: vehicle's road input (k y + c v dz/dx) stay finite, with no overflow to inf or NaN.  They are
#: far outside any real road; a value beyond them is rejected with a ValueError naming the field.
MAX_ELEVATION = 1.0e5       # m: largest |z| of a profile, |amplitude| and |height| of a road
MIN_LENGTH = 1.0e-6         # m: smallest dx, wavelength, bump and ramp length
MAX_CHAINAGE = 1.0e12       # m: largest |x| of a profile's samples
MAX_SAMPLES = 100_000_000   # samples of one profile built here (800 MB of float64)
MAX_CSV_BYTES = 1 << 30     # bytes of one measured-profile file

# Arrays up to this size are evaluated element by element in Python (cheaper than numpy calls).
_SMALL = 8
# Relative tolerance on the spacing of samples accepted as uniform.
_UNIFORM_RTOL = 1e-6


@runtime_checkable
class Road(Protocol):
    """A road elevation z(x) (m) over chainage x (m); see docs/ARCHITECTURE.md."""

    @property
    def x_start(self) -> float:
        """First chainage where the road is defined, m (-inf for analytic roads)."""

    @property
    def x_end(self) -> float:
        """Last chainage where the road is defined, m (inf for analytic roads)."""

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return the elevation z (m) at chainage x (m)."""

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return the slope dz/dx (-) at chainage x (m)."""


def _is_scalar(x) -> bool:
    # bool is an int subclass but never a chainage: let it take the array path (and fail there).
    return (type(x) is float or type(x) is int) or (
        isinstance(x, (float, int, np.floating, np.integer))
        and not isinstance(x, (bool, np.bool_)))


def _finite(name: str, value, unit: str) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f'{name} must be a number ({unit}), got {value!r}')
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int such as 10**400
        raise ValueError(f'{name} must be a number ({unit}), got {value!r}') from None
    if not math.isfinite(v):
        raise ValueError(f'{name} must be finite ({unit}), got {value!r}')
    return v


def _positive(name: str, value, unit: str) -> float:
    v = _finite(name, value, unit)
    if v <= 0.0:
        raise ValueError(f'{name} must be > 0 ({unit}), got {value!r}')
    return v


def _length(name: str, value) -> float:
    """Check a length (m) >= MIN_LENGTH: a shorter one overflows slopes (height / length)."""
    v = _positive(name, value, 'm')
    if v < MIN_LENGTH:
        raise ValueError(f'{name} must be >= {MIN_LENGTH:g} m, got {value!r}')
    return v


def _height(name: str, value) -> float:
    """Check an elevation (m): finite, |value| <= MAX_ELEVATION."""
    v = _finite(name, value, 'm')
    if abs(v) > MAX_ELEVATION:
        raise ValueError(f'{name} must be within +-{MAX_ELEVATION:g} m, got {value!r}')
    return v


def _sample_count(name: str, n) -> int:
    """Refuse a profile too large to build, before allocating it; ``n`` may be a float (inf)."""
    if not n <= MAX_SAMPLES:
        raise ValueError(f'{name} makes {n:.4g} samples, more than {MAX_SAMPLES}: use a larger '
                         'dx (m) or a shorter length (m)')
    return int(n)


# -------------------------------------------------------------------------------------------------
# Gridded profile
# -------------------------------------------------------------------------------------------------


def _node_slopes(z: np.ndarray) -> np.ndarray:
    """Return np.gradient(z) (per sample), bit for bit, without its full-size temporaries."""
    m = np.empty_like(z)
    m[0] = z[1] - z[0]
    m[-1] = z[-1] - z[-2]
    if z.size > 2:
        inner = m[1:-1]
        np.subtract(z[2:], z[:-2], out=inner)
        inner *= 0.5
    return m


class RoadProfile:
    """Elevation on a uniform chainage grid, C1 piecewise-cubic Hermite interpolation.

    The node slopes are ``np.gradient(z, dx)`` (central differences, one-sided at the ends), so the
    interpolant passes through every sample, has a continuous slope, and reproduces polynomials up
    to degree 2 exactly away from the two end intervals.  Outside ``[x_start, x_end]`` the end
    elevation is held and the slope is 0.

    :param x0: chainage of the first sample, m
    :param dx: sample spacing, m (> 0)
    :param z: elevations, m (finite, at least 2 samples); copied, stored read-only as float64
    :param source: what generated the samples (e.g. the ISO8608Params), kept as ``.source``
    """

    __slots__ = ('_x0', '_dx', '_inv_dx', '_z', '_m', '_n', '_x_end', '_z_first', '_z_last',
                 '_zi', '_mi', '_source')

    def __init__(self, x0: float, dx: float, z: ArrayLike, *, source=None, _owned=False):
        x0 = _finite('RoadProfile x0', x0, 'm')
        dx = _length('RoadProfile dx', dx)
        za = z if _owned else np.array(z, dtype=np.float64)
        if za.ndim != 1:
            raise ValueError(f'RoadProfile z must be 1-D (m), got shape {za.shape}')
        if za.size < 2:
            raise ValueError(f'RoadProfile z needs at least 2 samples (m), got {za.size}')
        # One pass for both checks (NaN fails the comparison): huge finite elevations would
        # overflow the node slopes (z[i+1] - z[i-1]) and the interpolation into inf and NaN.
        if not np.all(np.abs(za) <= MAX_ELEVATION):
            if not np.all(np.isfinite(za)):
                bad = int(np.flatnonzero(~np.isfinite(za))[0])
                raise ValueError(f'RoadProfile z must be finite (m): sample {bad} is {za[bad]}')
            bad = int(np.flatnonzero(np.abs(za) > MAX_ELEVATION)[0])
            raise ValueError(f'RoadProfile z must be within +-{MAX_ELEVATION:g} m: sample {bad} '
                             f'is {za[bad]:g} m')
        x_end = x0 + (za.size - 1) * dx
        if not (abs(x0) <= MAX_CHAINAGE and abs(x_end) <= MAX_CHAINAGE):
            raise ValueError(f'RoadProfile chainage must be within +-{MAX_CHAINAGE:g} m, got '
                             f'{x0:g} .. {x_end:g} m')
        za.flags.writeable = False
        # Node slopes in grid units (dz per sample), i.e. dx * dz/dx, so the Hermite basis needs
        # no scaling per evaluation.
        m = _node_slopes(za)
        m.flags.writeable = False
        self._x0 = x0
        self._dx = dx
        self._inv_dx = 1.0 / dx
        self._z = za
        self._m = m
        self._n = za.size
        self._x_end = x_end
        self._z_first = float(za[0])
        self._z_last = float(za[-1])
        self._zi = za.item
        self._mi = m.item
        self._source = source

    @classmethod
    def from_samples(cls, x: ArrayLike, z: ArrayLike) -> 'RoadProfile':
        """Build from chainages x (m, increasing, uniformly spaced to rel. tol 1e-6) and z (m)."""
        xa = np.asarray(x, dtype=np.float64)
        za = np.asarray(z, dtype=np.float64)
        if xa.ndim != 1 or za.shape != xa.shape:
            raise ValueError(f'x (m) and z (m) must be 1-D of equal length, got {xa.shape} and '
                             f'{za.shape}')
        if xa.size < 2:
            raise ValueError(f'need at least 2 samples, got {xa.size}')
        if not np.all(np.isfinite(xa)):
            raise ValueError('chainage x (m) must be finite')
        d = np.diff(xa)
        dx = (xa[-1] - xa[0]) / (xa.size - 1)
        if not dx > 0.0 or np.any(d <= 0.0):
            raise ValueError('chainage x (m) must be strictly increasing')
        if np.max(np.abs(xa - (xa[0] + dx * np.arange(xa.size)))) > _UNIFORM_RTOL * dx:
            raise ValueError(f'chainage x (m) is not uniformly spaced (spacing {d.min():g} to '
                             f'{d.max():g} m); resample it first (see from_csv)')
        return cls(float(xa[0]), float(dx), za)

    # read-only attributes ------------------------------------------------------------------------
    @property
    def x0(self) -> float:
        """Chainage of the first sample, m."""
        return self._x0

    @property
    def dx(self) -> float:
        """Sample spacing, m."""
        return self._dx

    @property
    def z(self) -> np.ndarray:
        """Elevation samples, m (read-only float64 view)."""
        return self._z

    @property
    def source(self):
        """Generator parameters of the samples (e.g. ISO8608Params), or None."""
        return self._source

    @property
    def n(self) -> int:
        """Number of samples."""
        return self._n

    @property
    def x(self) -> np.ndarray:
        """Chainage of the samples, m (computed)."""
        return self._x0 + self._dx * np.arange(self._n, dtype=np.float64)

    @property
    def length(self) -> float:
        """Length covered by the samples, (n - 1) dx, m."""
        return self._x_end - self._x0

    @property
    def x_start(self) -> float:
        """First sample chainage, m."""
        return self._x0

    @property
    def x_end(self) -> float:
        """Last sample chainage, m."""
        return self._x_end

    def __len__(self) -> int:
        """Return the number of samples."""
        return self._n

    def __repr__(self) -> str:
        """Return a short description (no samples)."""
        return f'RoadProfile(x0={self._x0!r}, dx={self._dx!r}, n={self._n})'

    # evaluation ----------------------------------------------------------------------------------
    def _locate(self, x: np.ndarray, for_slope: bool = False):
        u = (x - self._x0) * self._inv_dx
        if for_slope:
            # Slope 0 off the grid, decided on u exactly as the scalar path does.
            flag = (u < 0.0) | (u > self._n - 1)
        else:
            # Beyond the last sample the scalar path returns z[-1] itself, not the cubic at t = 1
            # (equal only to rounding): keep both paths bit-identical.
            flag = u >= self._n - 1
        np.clip(u, 0.0, self._n - 1, out=u)
        with np.errstate(invalid='ignore'):
            i = u.astype(np.intp)
        # u == n-1 (last sample, or beyond) evaluates the last interval at t = 1; a NaN chainage
        # casts to an arbitrary index, clipped here, and its NaN t propagates to the result.
        np.clip(i, 0, self._n - 2, out=i)
        u -= i
        return i, u, flag

    def _hermite1(self, i: int) -> tuple[float, float, float, float]:
        # (z0, m0, c2, c3) of interval i: z = z0 + t (m0 + t (c2 + t c3)), t in [0, 1].
        z0 = self._zi(i)
        m0 = self._mi(i)
        m1 = self._mi(i + 1)
        d = self._zi(i + 1) - z0
        return z0, m0, 3.0 * d - 2.0 * m0 - m1, m0 + m1 - 2.0 * d

    def _elevation1(self, x: float) -> float:
        u = (x - self._x0) * self._inv_dx
        if 0.0 < u < self._n - 1:
            i = int(u)
            t = u - i
            z0, m0, c2, c3 = self._hermite1(i)
            return z0 + t * (m0 + t * (c2 + t * c3))
        if u <= 0.0:
            return self._z_first
        if u >= self._n - 1:
            return self._z_last
        return math.nan

    def _slope1(self, x: float) -> float:
        u = (x - self._x0) * self._inv_dx
        if 0.0 <= u <= self._n - 1:
            i = min(int(u), self._n - 2)
            t = u - i
            _, m0, c2, c3 = self._hermite1(i)
            return (m0 + t * (2.0 * c2 + 3.0 * t * c3)) * self._inv_dx
        if u < 0.0 or u > self._n - 1:
            return 0.0
        return math.nan

    def elevation_slope1(self, x: float) -> tuple[float, float]:
        """(elevation (m), slope (-)) at one float chainage x (m): both from one interval lookup.

        Bit for bit ``(elevation(x), slope(x))``: the same operations inside the grid, the two
        methods themselves at its ends and outside. The integrators' per-step path.
        """
        u = (x - self._x0) * self._inv_dx
        if 0.0 < u < self._n - 1:
            i = int(u)
            t = u - i
            z0, m0, c2, c3 = self._hermite1(i)
            return (z0 + t * (m0 + t * (c2 + t * c3)),
                    (m0 + t * (2.0 * c2 + 3.0 * t * c3)) * self._inv_dx)
        return self._elevation1(x), self._slope1(x)

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return the elevation z (m) at chainage x (m); a float for a scalar x."""
        if _is_scalar(x):
            return self._elevation1(x)
        xa = np.array(x, dtype=np.float64)
        if xa.size <= _SMALL:
            # A few wheels per control step: Python scalars beat ~15 numpy calls.
            f = self._elevation1
            return np.array([f(v) for v in xa.ravel().tolist()],
                            dtype=np.float64).reshape(xa.shape)
        i, t, beyond = self._locate(xa)
        z0 = self._z[i]
        m0 = self._m[i]
        d = self._z[i + 1] - z0
        m1 = self._m[i + 1]
        c2 = 3.0 * d - 2.0 * m0 - m1
        c3 = m0 + m1 - 2.0 * d
        out = z0 + t * (m0 + t * (c2 + t * c3))
        if beyond.any():
            out[beyond] = self._z_last
        return out

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return the slope dz/dx (-) at chainage x (m), 0 off the grid; a float for scalar x."""
        if _is_scalar(x):
            return self._slope1(x)
        xa = np.array(x, dtype=np.float64)
        if xa.size <= _SMALL:
            f = self._slope1
            return np.array([f(v) for v in xa.ravel().tolist()],
                            dtype=np.float64).reshape(xa.shape)
        i, t, outside = self._locate(xa, for_slope=True)
        z0 = self._z[i]
        m0 = self._m[i]
        d = self._z[i + 1] - z0
        m1 = self._m[i + 1]
        c2 = 3.0 * d - 2.0 * m0 - m1
        c3 = m0 + m1 - 2.0 * d
        s = (m0 + t * (2.0 * c2 + 3.0 * t * c3)) * self._inv_dx
        if outside.any():
            s[outside] = 0.0
        return s


# -------------------------------------------------------------------------------------------------
# Analytic roads
# -------------------------------------------------------------------------------------------------


class _Analytic:
    """Mixin: analytic roads are defined on the whole real line."""

    __slots__ = ()

    @property
    def x_start(self) -> float:
        """Return -inf: analytic roads have no start, m."""
        return -math.inf

    @property
    def x_end(self) -> float:
        """Return inf: analytic roads have no end, m."""
        return math.inf


@dataclass(frozen=True)
class FlatRoad(_Analytic):
    """A flat road: z = 0 m everywhere."""

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return 0 m at every chainage x (m)."""
        if _is_scalar(x):
            return 0.0
        return np.zeros(np.shape(x), dtype=np.float64)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return slope 0 at every chainage x (m)."""
        return self.elevation(x)


@dataclass(frozen=True)
class HarmonicRoad(_Analytic):
    """Exact harmonic road z(x) = amplitude cos(2 pi x / wavelength + phase).

    :param amplitude: m (finite; negative flips the sign)
    :param wavelength: m (> 0)
    :param phase: rad (finite)
    """

    amplitude: float
    wavelength: float
    phase: float = 0.0
    _k: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        """Validate and cache the wavenumber 2 pi / wavelength (rad/m)."""
        object.__setattr__(self, 'amplitude', _height('harmonic amplitude', self.amplitude))
        object.__setattr__(self, 'wavelength', _length('harmonic wavelength', self.wavelength))
        object.__setattr__(self, 'phase', _finite('harmonic phase', self.phase, 'rad'))
        object.__setattr__(self, '_k', 2.0 * math.pi / self.wavelength)

    @property
    def wavenumber(self) -> float:
        """Angular wavenumber 2 pi / wavelength, rad/m."""
        return self._k

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return A cos(k x + phase), m, at chainage x (m)."""
        if _is_scalar(x):
            return self.amplitude * math.cos(self._k * x + self.phase)
        return self.amplitude * np.cos(self._k * np.asarray(x, dtype=np.float64) + self.phase)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return -A k sin(k x + phase), -, at chainage x (m)."""
        if _is_scalar(x):
            return -self.amplitude * self._k * math.sin(self._k * x + self.phase)
        return (-self.amplitude * self._k) * np.sin(
            self._k * np.asarray(x, dtype=np.float64) + self.phase)


@dataclass(frozen=True)
class BumpRoad(_Analytic):
    """Cosine bump z = height/2 (1 - cos(2 pi (x - at) / length)) on [at, at + length], else 0.

    A negative height makes a pothole.  Elevation and slope are continuous (C1).

    :param height: peak height, m (finite, negative for a pothole)
    :param length: base length, m (> 0)
    :param at: start chainage of the bump, m
    """

    height: float
    length: float
    at: float = 0.0

    def __post_init__(self):
        """Validate the fields."""
        object.__setattr__(self, 'height', _height('bump height', self.height))
        object.__setattr__(self, 'length', _length('bump length', self.length))
        object.__setattr__(self, 'at', _finite('bump at', self.at, 'm'))

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return the bump elevation, m, at chainage x (m)."""
        if _is_scalar(x):
            s = x - self.at
            if s <= 0.0 or s >= self.length:
                return 0.0
            return 0.5 * self.height * (1.0 - math.cos(2.0 * math.pi * s / self.length))
        s = np.asarray(x, dtype=np.float64) - self.at
        inside = (s > 0.0) & (s < self.length)
        return np.where(inside,
                        0.5 * self.height * (1.0 - np.cos((2.0 * math.pi / self.length) * s)), 0.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return the bump slope, -, at chainage x (m)."""
        k = 2.0 * math.pi / self.length
        if _is_scalar(x):
            s = x - self.at
            if s <= 0.0 or s >= self.length:
                return 0.0
            return 0.5 * self.height * k * math.sin(k * s)
        s = np.asarray(x, dtype=np.float64) - self.at
        inside = (s > 0.0) & (s < self.length)
        return np.where(inside, (0.5 * self.height * k) * np.sin(k * s), 0.0)


@dataclass(frozen=True)
class StepRoad(_Analytic):
    """Step of height (m) at chainage ``at`` (m): z = height for x >= at, else 0.

    The slope is reported as 0 everywhere (its Dirac impulse at ``at`` is not representable); a
    vehicle stepper sees the jump between two consecutive samples.
    """

    height: float
    at: float = 0.0

    def __post_init__(self):
        """Validate the fields."""
        object.__setattr__(self, 'height', _height('step height', self.height))
        object.__setattr__(self, 'at', _finite('step at', self.at, 'm'))

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return height for x >= at, else 0, m."""
        if _is_scalar(x):
            return self.height if x >= self.at else 0.0
        return np.where(np.asarray(x, dtype=np.float64) >= self.at, self.height, 0.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return 0 (see class docstring)."""
        if _is_scalar(x):
            return 0.0
        return np.zeros(np.shape(x), dtype=np.float64)


@dataclass(frozen=True)
class RampRoad(_Analytic):
    """Linear ramp from 0 at chainage ``at`` (m) to ``height`` (m) at ``at + length``, held after.

    :param height: rise, m (finite, negative for a descent)
    :param length: horizontal length of the ramp, m (> 0)
    :param at: start chainage, m
    """

    height: float
    length: float
    at: float = 0.0

    def __post_init__(self):
        """Validate the fields."""
        object.__setattr__(self, 'height', _height('ramp height', self.height))
        object.__setattr__(self, 'length', _length('ramp length', self.length))
        object.__setattr__(self, 'at', _finite('ramp at', self.at, 'm'))

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return the ramp elevation, m, at chainage x (m)."""
        if _is_scalar(x):
            s = min(max((x - self.at) / self.length, 0.0), 1.0)
            return self.height * s
        s = (np.asarray(x, dtype=np.float64) - self.at) / self.length
        return self.height * np.clip(s, 0.0, 1.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return height / length on [at, at + length), else 0, -."""
        g = self.height / self.length
        if _is_scalar(x):
            s = x - self.at
            return g if 0.0 <= s < self.length else 0.0
        s = np.asarray(x, dtype=np.float64) - self.at
        return np.where((s >= 0.0) & (s < self.length), g, 0.0)


class SuperposedRoad:
    """Sum of roads, evaluated part by part (analytic parts stay exact, no resampling).

    Defined where all parts are: ``x_start`` is the largest part start, ``x_end`` the smallest end.
    Nested superpositions are flattened.

    :param parts: the roads to add (at least one)
    """

    __slots__ = ('_parts', '_x_start', '_x_end')

    def __init__(self, parts: Iterable[Road]):
        flat = []
        for p in parts:
            if isinstance(p, SuperposedRoad):
                flat.extend(p.parts)
            elif isinstance(p, Road):
                flat.append(p)
            else:
                raise ValueError(f'SuperposedRoad parts must be roads, got {type(p).__name__}')
        if not flat:
            raise ValueError('SuperposedRoad needs at least one part')
        self._parts = tuple(flat)
        self._x_start = max(float(p.x_start) for p in flat)
        self._x_end = min(float(p.x_end) for p in flat)
        if self._x_start > self._x_end:
            raise ValueError(f'superposed roads do not overlap (start {self._x_start} m > end '
                             f'{self._x_end} m)')

    @property
    def parts(self) -> tuple:
        """The parts, in order."""
        return self._parts

    @property
    def x_start(self) -> float:
        """Largest part start, m."""
        return self._x_start

    @property
    def x_end(self) -> float:
        """Smallest part end, m."""
        return self._x_end

    def __repr__(self) -> str:
        """Return the parts."""
        return f'SuperposedRoad({list(self._parts)!r})'

    def elevation(self, x: ArrayLike) -> np.ndarray:
        """Return the sum of the part elevations, m, at chainage x (m)."""
        if _is_scalar(x):
            return sum(p.elevation(x) for p in self._parts)
        xa = np.asarray(x, dtype=np.float64)
        out = np.zeros(xa.shape, dtype=np.float64)
        for p in self._parts:
            out += p.elevation(xa)
        return out

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Return the sum of the part slopes, -, at chainage x (m)."""
        if _is_scalar(x):
            return sum(p.slope(x) for p in self._parts)
        xa = np.asarray(x, dtype=np.float64)
        out = np.zeros(xa.shape, dtype=np.float64)
        for p in self._parts:
            out += p.slope(xa)
        return out


def superpose(*roads: Road) -> Road:
    """Add roads; a single road is returned as is, RoadProfiles on one grid are summed to one."""
    if len(roads) == 1 and isinstance(roads[0], Road):
        return roads[0]
    if len(roads) > 1 and all(isinstance(r, RoadProfile) for r in roads):
        r0 = roads[0]
        if all(r.n == r0.n and r.x0 == r0.x0 and r.dx == r0.dx for r in roads):
            return RoadProfile(r0.x0, r0.dx, np.sum([r.z for r in roads], axis=0))
    return SuperposedRoad(roads)


def sample(road: Road, x0: float, dx: float, n: int) -> RoadProfile:
    """Sample ``road`` at x0 + dx * arange(n) (m) into a RoadProfile (n >= 2, dx > 0 m)."""
    x0 = _finite('sample x0', x0, 'm')
    dx = _length('sample dx', dx)
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f'sample n must be an integer >= 2 (samples), got {n!r}')
    _sample_count('sample n', n)
    end = x0 + (n - 1) * dx
    if not (abs(x0) <= MAX_CHAINAGE and abs(end) <= MAX_CHAINAGE):
        raise ValueError(f'sample x0 .. x0 + (n - 1) dx = {x0:g} .. {end:g} m must be within '
                         f'+-{MAX_CHAINAGE:g} m (chainage)')
    if isinstance(road, RoadProfile) and road.x0 == x0 and road.dx == dx and road.n == n:
        return road
    x = x0 + dx * np.arange(int(n), dtype=np.float64)
    return RoadProfile(x0, dx, road.elevation(x))


def to_profile(road: Road, x0: float = 0.0, length: float = 1000.0,
               dx: float = 0.05) -> RoadProfile:
    """Return ``road`` as a RoadProfile.

    A RoadProfile is returned as is.  A road with gridded parts (a SuperposedRoad) is sampled on
    the finest part grid over the common extent [x_start, x_end], aligned with that part's samples.
    A purely analytic road is sampled on [x0, x0 + length] (m) at ``dx`` (m), the last sample at or
    before x0 + length.
    """
    if isinstance(road, RoadProfile):
        return road
    grids = [p for p in getattr(road, 'parts', ()) if isinstance(p, RoadProfile)]
    if grids:
        g = min(grids, key=lambda p: p.dx)
        lo, hi = float(road.x_start), float(road.x_end)
        k0 = int(math.ceil((lo - g.x0) / g.dx - 1e-9))
        start = g.x0 + k0 * g.dx
        n = int(math.floor((hi - start) / g.dx + 1e-9)) + 1
        if n < 2:
            raise ValueError(f'road extent {lo:g} .. {hi:g} m holds fewer than 2 samples of '
                             f'dx = {g.dx:g} m')
        return sample(road, start, g.dx, n)
    x0 = _finite('profile x0', x0, 'm')
    length = _positive('profile length', length, 'm')
    dx = _length('profile dx', dx)
    # Counted as a float first: length / dx may overflow to inf.
    _sample_count(f'profile length {length:g} m / dx {dx:g} m', length / dx + 1.0)
    n = int(math.floor(length / dx + 1e-9)) + 1
    if n < 2:
        raise ValueError(f'profile length ({length:g} m) is shorter than dx ({dx:g} m)')
    return sample(road, x0, dx, n)


# -------------------------------------------------------------------------------------------------
# Simple generators
# -------------------------------------------------------------------------------------------------


def flat() -> FlatRoad:
    """Return a flat road."""
    return FlatRoad()


def harmonic(amplitude: float, wavelength: float, phase: float = 0.0) -> HarmonicRoad:
    """Return the exact harmonic road amplitude (m) cos(2 pi x / wavelength (m) + phase (rad))."""
    return HarmonicRoad(amplitude, wavelength, phase)


def bump(height: float, length: float, at: float = 0.0) -> BumpRoad:
    """Return a cosine bump of height (m, < 0: pothole) and base length (m) from ``at`` (m)."""
    return BumpRoad(height, length, at)


def step(height: float, at: float = 0.0) -> StepRoad:
    """Return a step of height (m) at chainage ``at`` (m)."""
    return StepRoad(height, at)


def ramp(height: float, length: float, at: float = 0.0) -> RampRoad:
    """Return a ramp rising by height (m) over length (m) from chainage ``at`` (m)."""
    return RampRoad(height, length, at)


# -------------------------------------------------------------------------------------------------
# ISO 8608 random road
# -------------------------------------------------------------------------------------------------


def iso8608_psd(n: ArrayLike, gd0: float, waviness: float = 2.0, n_min: float = 0.0,
                n_max: float = math.inf) -> np.ndarray:
    """Return the one-sided displacement PSD Gd(n) = gd0 (n / n0)^-w, m^3, zero outside the band.

    :param n: spatial frequency, cycles/m
    :param gd0: Gd(n0) at n0 = 0.1 cycles/m, m^3
    :param waviness: w (-)
    :param n_min: lower band edge, cycles/m
    :param n_max: upper band edge, cycles/m
    """
    na = np.asarray(n, dtype=np.float64)
    inside = (na >= n_min) & (na <= n_max) & (na > 0.0)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        g = gd0 * (na / ISO8608_N0) ** (-waviness)
    return np.where(inside, g, 0.0)


def _psd_integral(gd0: float, w: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Integral of gd0 (n/n0)^-w over [a, b] (cycles/m, 0 < a <= b), m^2, in closed form."""
    c = gd0 * ISO8608_N0 ** w
    if abs(w - 1.0) < 1e-12:
        return c * np.log(b / a)
    # Written as a difference of powers; the relative rounding error ~ eps * n / (b - a) stays
    # below 1e-9 for bins as narrow as 1e-6 cycles/m.
    return c * (b ** (1.0 - w) - a ** (1.0 - w)) / (1.0 - w)


def iso8608_rms(road_class: str = 'C', waviness: float = 2.0, n_min: float = ISO8608_N_MIN,
                n_max: float = ISO8608_N_MAX, gd0: float | None = None) -> float:
    """Return the analytic rms elevation (m) of the ISO 8608 PSD over [n_min, n_max] (cycles/m)."""
    p = ISO8608Params(road_class=road_class, waviness=waviness, n_min=n_min, n_max=n_max, gd0=gd0)
    return p.rms()


@dataclass(frozen=True)
class ISO8608Params:
    """Parameters of an ISO 8608:2016 random road.

    :param road_class: 'A' to 'H' (ISO 8608 class, sets Gd(n0) to the class geometric mean)
    :param length: road length, m (> 0); rounded up to a whole number of dx
    :param dx: sample spacing, m (> 0, at most 1 / (2 n_max))
    :param seed: integer >= 0 for numpy.random.default_rng, or a numpy Generator
    :param waviness: exponent w of Gd(n) = Gd(n0) (n / n0)^-w (-, > 0; ISO 8608 uses 2)
    :param n_min: lower band edge, cycles/m (> 0)
    :param n_max: upper band edge, cycles/m (> n_min)
    :param x0: chainage of the first sample, m
    :param gd0: Gd(n0) override, m^3 (> 0); None takes the class value
    """

    road_class: str = 'C'
    length: float = 1000.0
    dx: float = 0.05
    seed: object = 0
    waviness: float = 2.0
    n_min: float = ISO8608_N_MIN
    n_max: float = ISO8608_N_MAX
    x0: float = 0.0
    gd0: float | None = None

    def __post_init__(self):
        """Validate the fields (ValueError naming the field and unit)."""
        cls = str(self.road_class).strip().upper()
        if cls not in ISO8608_GD0:
            raise ValueError(f'iso8608 class must be one of A-H, got {self.road_class!r}')
        object.__setattr__(self, 'road_class', cls)
        object.__setattr__(self, 'length', _positive('iso8608 length', self.length, 'm'))
        object.__setattr__(self, 'dx', _length('iso8608 dx', self.dx))
        object.__setattr__(self, 'waviness', _positive('iso8608 waviness', self.waviness, '-'))
        if self.waviness > 10.0:
            # (n / n0)^-w overflows for large w: ISO 8608 uses 2, measured roads 1.5 to 3.5.
            raise ValueError(f'iso8608 waviness must be <= 10 (-), got {self.waviness:g}')
        object.__setattr__(self, 'n_min', _positive('iso8608 n_min', self.n_min, 'cycles/m'))
        object.__setattr__(self, 'n_max', _positive('iso8608 n_max', self.n_max, 'cycles/m'))
        object.__setattr__(self, 'x0', _finite('iso8608 x0', self.x0, 'm'))
        if abs(self.x0) > MAX_CHAINAGE:
            raise ValueError(f'iso8608 x0 must be within +-{MAX_CHAINAGE:g} m, got {self.x0:g}')
        if self.gd0 is not None:
            object.__setattr__(self, 'gd0', _positive('iso8608 gd0', self.gd0, 'm^3'))
        if self.n_min >= self.n_max:
            raise ValueError(f'iso8608 n_min ({self.n_min:g} cycles/m) must be < n_max '
                             f'({self.n_max:g} cycles/m)')
        nyquist = 0.5 / self.dx
        if self.n_max > nyquist:
            raise ValueError(
                f'iso8608 n_max ({self.n_max:g} cycles/m) is above the Nyquist frequency '
                f'1/(2 dx) = {nyquist:g} cycles/m of dx = {self.dx:g} m: use dx <= '
                f'{0.5 / self.n_max:.4g} m or a lower n_max')
        seed = self.seed
        if not isinstance(seed, np.random.Generator):
            if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) \
                    or seed < 0:
                raise ValueError(f'iso8608 seed must be an integer >= 0 or a numpy Generator, '
                                 f'got {seed!r}')
            object.__setattr__(self, 'seed', int(seed))
        # Checked here, before generate_iso8608 allocates the spectrum and the profile, and as a
        # float: length / dx may overflow to inf.
        _sample_count(f'iso8608 length {self.length:g} m / dx {self.dx:g} m',
                      self.length / self.dx + 1.0)
        n_int = math.ceil(self.length / self.dx - 1e-9)
        if n_int < 2:
            raise ValueError(f'iso8608 length ({self.length:g} m) must be at least 2 dx '
                             f'({2 * self.dx:g} m)')
        with np.errstate(all='ignore'):
            rms = self.rms()
        if not (math.isfinite(rms) and rms <= MAX_ELEVATION):
            raise ValueError(f'iso8608 gd0 ({self.gd_n0:g} m^3), waviness ({self.waviness:g}) and '
                             f'n_min ({self.n_min:g} cycles/m) give an rms elevation of {rms:g} '
                             f'm, more than {MAX_ELEVATION:g} m')

    @property
    def gd_n0(self) -> float:
        """Gd(n0) at n0 = 0.1 cycles/m, m^3."""
        return self.gd0 if self.gd0 is not None else ISO8608_GD0[self.road_class]

    @property
    def n_intervals(self) -> int:
        """Number of dx intervals, ceil(length / dx); also the FFT length."""
        return math.ceil(self.length / self.dx - 1e-9)

    def psd(self, n: ArrayLike) -> np.ndarray:
        """Return the target one-sided PSD Gd(n), m^3, at spatial frequency n (cycles/m)."""
        return iso8608_psd(n, self.gd_n0, self.waviness, self.n_min, self.n_max)

    def rms(self) -> float:
        """Return the analytic rms elevation over the band, m."""
        var = _psd_integral(self.gd_n0, self.waviness, np.float64(self.n_min),
                            np.float64(self.n_max))
        return float(math.sqrt(var))


def generate_iso8608(params: ISO8608Params) -> RoadProfile:
    """Generate the random road described by ``params`` (see :func:`iso8608`)."""
    N = params.n_intervals
    dn = 1.0 / (N * params.dx)
    k_max = N // 2
    # Bins k*dn with bin edges (k -/+ 1/2) dn intersected with the band; only those carry power.
    k_lo = max(1, int(math.floor(params.n_min / dn + 0.5)))
    k_hi = min(k_max, int(math.floor(params.n_max / dn + 0.5)))
    rng = params.seed if isinstance(params.seed, np.random.Generator) \
        else np.random.default_rng(params.seed)
    coef = np.zeros(k_max + 1, dtype=np.complex128)
    if k_hi >= k_lo:
        # Phases of bins 0..k_hi are the first k_hi + 1 draws: a wider or narrower band keeps the
        # phases of the common bins.
        phase = rng.uniform(0.0, 2.0 * math.pi, k_hi + 1)[k_lo:]
        k = np.arange(k_lo, k_hi + 1, dtype=np.float64)
        lo = np.maximum((k - 0.5) * dn, params.n_min)
        hi = np.minimum((k + 0.5) * dn, params.n_max)
        # Bin power = PSD integrated over the bin, so the road variance equals the band integral
        # exactly (a midpoint rule Gd(n_k) dn is off by a few % at the steep low end).
        var = _psd_integral(params.gd_n0, params.waviness, lo, np.maximum(hi, lo))
        # irfft: z_j = (1/N) [c_0 + 2 Re sum_k c_k e^(2 pi i k j / N)], so a cosine of amplitude
        # a_k = sqrt(2 var_k) needs c_k = N a_k / 2.
        amp = N * np.sqrt(0.5 * var)
        if N % 2 == 0 and k_hi == k_max:
            # The Nyquist bin is real and enters once: cos(pi j + phi) has variance cos(phi)^2,
            # so give it amplitude sqrt(var) and the sign of a random phase.
            amp[-1] = N * math.sqrt(var[-1]) * (1.0 if math.cos(phase[-1]) >= 0.0 else -1.0)
            phase[-1] = 0.0
        coef[k_lo:k_hi + 1] = amp * np.exp(1j * phase)
    zp = np.fft.irfft(coef, n=N)
    del coef  # 16 bytes per sample: free it before the next full-size allocation
    # One period of the periodic road plus its closing sample: the road spans [x0, x0 + N dx].
    z = np.empty(N + 1, dtype=np.float64)
    z[:N] = zp
    z[N] = zp[0]
    del zp
    return RoadProfile(params.x0, params.dx, z, source=params, _owned=True)


def iso8608(road_class: str = 'C', *, length: float = 1000.0, dx: float = 0.05, seed=0,
            waviness: float = 2.0, n_min: float = ISO8608_N_MIN, n_max: float = ISO8608_N_MAX,
            x0: float = 0.0, gd0: float | None = None) -> RoadProfile:
    """Generate an ISO 8608:2016 random road profile.

    Inverse FFT of deterministic amplitudes with uniform random phases (Agostinacchio et al. 2014;
    ISO 8608:2016 Annex): the one-sided PSD is Gd(n) = Gd(n0) (n / n0)^-w on [n_min, n_max]
    (cycles/m) and 0 outside, Gd(n0) the class geometric mean.  The result is one period of a
    periodic road: ``ceil(length / dx)`` intervals, so ``ceil(length / dx) + 1`` samples with
    z[-1] == z[0], and its variance equals the band integral of Gd(n).  O(n log n); the same seed
    gives the same bytes.

    :param road_class: 'A' to 'H'
    :param length: m
    :param dx: sample spacing, m
    :param seed: integer >= 0 or numpy Generator
    :param waviness: w (-)
    :param n_min: lower band edge, cycles/m
    :param n_max: upper band edge, cycles/m
    :param x0: first chainage, m
    :param gd0: Gd(n0) override, m^3
    """
    return generate_iso8608(ISO8608Params(road_class=road_class, length=length, dx=dx, seed=seed,
                                          waviness=waviness, n_min=n_min, n_max=n_max, x0=x0,
                                          gd0=gd0))


def iso8608_class_of(gd0: float) -> str:
    """Return the ISO 8608 class ('A'..'H') whose bounds contain Gd(n0) = gd0 (m^3)."""
    gd0 = _positive('Gd(n0)', gd0, 'm^3')
    for c, centre in ISO8608_GD0.items():
        # Class bounds are a factor 2 either side of the geometric-mean centre.
        if gd0 < 2.0 * centre:
            return c
    return 'H'


# -------------------------------------------------------------------------------------------------
# Measured profile (CSV)
# -------------------------------------------------------------------------------------------------


def read_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read and validate a measured profile: (chainage m, elevation m) columns.

    Separators: comma, semicolon, tab or spaces; an optional non-numeric header line; lines
    starting with '#' and blank lines are skipped.  Requires finite values, strictly increasing
    chainage and at least 4 points; raises ValueError naming the file, line and unit otherwise.
    """
    name = os.fspath(path)
    try:
        # Checked before opening: a FIFO would block the open, a device (/dev/zero) never ends.
        info = os.stat(name)
        if not stat.S_ISREG(info.st_mode):
            kind = 'a directory' if stat.S_ISDIR(info.st_mode) else 'not a regular file'
            raise ValueError(f"csv '{name}': {kind}, expected a text file of chainage m, "
                             'elevation m')
        if info.st_size > MAX_CSV_BYTES:
            raise ValueError(f"csv '{name}': {info.st_size} bytes, more than {MAX_CSV_BYTES}")
        with open(name, encoding='utf-8') as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise ValueError(f"csv '{name}': cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ValueError(f"csv '{name}': not a UTF-8 text file") from None
    xs, zs = [], []
    header_seen = False
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith('#'):
            continue
        fields = line.replace(';', ',').replace('\t', ',')
        parts = [p.strip() for p in (fields.split(',') if ',' in fields else fields.split())]
        if parts and parts[-1] == '':
            parts.pop()
        try:
            vals = [float(p) for p in parts[:2]]
        except ValueError:
            if not header_seen and not xs:
                header_seen = True
                continue
            raise ValueError(f"csv '{name}' line {lineno}: not numbers (chainage m, elevation m):"
                             f' {line[:60]!r}') from None
        if len(vals) < 2:
            raise ValueError(f"csv '{name}' line {lineno}: needs 2 columns (chainage m, "
                             f'elevation m), got {len(parts)}')
        if not (math.isfinite(vals[0]) and math.isfinite(vals[1])):
            raise ValueError(f"csv '{name}' line {lineno}: chainage (m) and elevation (m) must be "
                             f'finite, got {parts[0]}, {parts[1]}')
        if abs(vals[0]) > MAX_CHAINAGE or abs(vals[1]) > MAX_ELEVATION:
            raise ValueError(f"csv '{name}' line {lineno}: chainage must be within "
                             f'+-{MAX_CHAINAGE:g} m and elevation within +-{MAX_ELEVATION:g} m, '
                             f'got {parts[0]}, {parts[1]}')
        if xs and vals[0] <= xs[-1]:
            raise ValueError(f"csv '{name}' line {lineno}: chainage (m) must be strictly "
                             f'increasing, got {vals[0]:g} m after {xs[-1]:g} m')
        xs.append(vals[0])
        zs.append(vals[1])
    if len(xs) < 4:
        raise ValueError(f"csv '{name}': needs at least 4 points (chainage m, elevation m), got "
                         f'{len(xs)}')
    return np.array(xs, dtype=np.float64), np.array(zs, dtype=np.float64)


def from_csv(path: str | os.PathLike, dx: float | None = None) -> RoadProfile:
    """Load a measured profile and resample it to a uniform grid.

    Uniformly spaced data (rel. tol 1e-6) with ``dx`` None is used as is.  Otherwise the profile is
    linearly interpolated (no overshoot on measured noise) onto x[0] + k dx up to x[-1], with
    ``dx`` (m) defaulting to the median spacing.
    """
    x, z = read_csv(path)
    d = np.diff(x)
    if dx is None:
        step_ = float(np.median(d))
        span = x[-1] - x[0]
        if np.max(np.abs(x - (x[0] + span / (x.size - 1) * np.arange(x.size)))) <= \
                _UNIFORM_RTOL * step_:
            return RoadProfile(float(x[0]), span / (x.size - 1), z)
    else:
        step_ = _length(f"csv '{os.fspath(path)}' dx", dx)
    n = int(math.floor((x[-1] - x[0]) / step_ * (1.0 + 1e-12))) + 1
    if n < 2:
        raise ValueError(f"csv '{os.fspath(path)}': dx ({step_:g} m) longer than the profile "
                         f'({x[-1] - x[0]:g} m)')
    _sample_count(f"csv '{os.fspath(path)}' resampled at dx {step_:g} m", n)
    xg = x[0] + step_ * np.arange(n, dtype=np.float64)
    return RoadProfile(float(x[0]), step_, np.interp(xg, x, z))


def write_csv(road: Road, path: str | os.PathLike, x0: float | None = None,
              dx: float | None = None, n: int | None = None) -> None:
    """Write ``chainage_m,elevation_m`` rows; a RoadProfile is written on its own grid."""
    if isinstance(road, RoadProfile) and x0 is None and dx is None and n is None:
        prof = road
    else:
        if x0 is None or dx is None or n is None:
            raise ValueError('write_csv of an analytic road needs x0 (m), dx (m) and n')
        prof = sample(road, x0, dx, n)
    data = np.column_stack([prof.x, prof.z])
    np.savetxt(os.fspath(path), data, delimiter=',', fmt='%.10g',
               header='chainage_m,elevation_m', comments='')


# -------------------------------------------------------------------------------------------------
# Tyre enveloping
# -------------------------------------------------------------------------------------------------


def _footprint_length(name: str, length, profile: RoadProfile) -> float:
    # The kernel spans up to 20 footprint lengths: a footprint longer than the road would only
    # allocate a kernel of absurd size (1e9 m at dx 0.05 m: 4e11 samples).
    length = _positive(name, length, 'm')
    if length > max(profile.length, profile.dx):
        raise ValueError(f'{name} ({length:g} m) must not exceed the profile length '
                         f'({profile.length:g} m)')
    return length


def moving_average(profile: RoadProfile, length: float) -> RoadProfile:
    """Return the moving average of ``profile`` over ``length`` (m), rounded to whole samples.

    The window holds k = max(1, nint(length / dx)) samples, halves rounded up; it is centred and
    the ends are padded with the end values, as the road holds them.
    """
    if not isinstance(profile, RoadProfile):
        raise ValueError('moving_average needs a RoadProfile (sample analytic roads first)')
    length = _footprint_length('moving average length', length, profile)
    k = max(1, int(math.floor(length / profile.dx + 0.5)))
    if k == 1:
        return profile
    zs = uniform_filter1d(profile.z, size=k, mode='nearest')
    return RoadProfile(profile.x0, profile.dx, zs)


def envelope(profile: RoadProfile, length: float, kind: str = 'sinc2',
             truncate: bool = False) -> RoadProfile:
    """Return ``profile`` filtered by a tyre footprint of length ``length`` (m).

    ``kind='sinc2'``: convolution with the footprint shape of the vehicle core
    (vload_ros.core.footprint, paper eq. (1)), q(s) ~ sinc^2(2 pi s / L) with sinc(u) = sin(u) / u,
    normalized to unit area.  Untruncated, its transform is the triangle max(0, 1 - |n| L / 2)
    (n in cycles/m): wavelengths shorter than L / 2 are removed.  The kernel is cut at |s| <= 10 L
    (the 1 % tail beyond is negligible), or at the main lobe |s| <= L / 2 with ``truncate``, and
    renormalized to unit sum, so a constant or linear profile passes unchanged.  The ends are
    padded with the end values, as the road holds them.
    ``kind='average'``: moving average over L (see :func:`moving_average`).
    """
    if not isinstance(profile, RoadProfile):
        raise ValueError('envelope needs a RoadProfile (sample analytic roads first)')
    length = _footprint_length('envelope length', length, profile)
    if kind in ('average', 'moving_average', 'mean'):
        return moving_average(profile, length)
    if kind != 'sinc2':
        raise ValueError(f"envelope kind must be 'sinc2' or 'average', got {kind!r}")
    reach = 0.5 * length if truncate else 10.0 * length
    half = int(math.floor(reach / profile.dx + 1e-9))
    if half < 1:
        return profile
    s = profile.dx * np.arange(-half, half + 1, dtype=np.float64)
    kern = np.sinc(2.0 * s / length) ** 2
    kern /= kern.sum()
    zp = np.pad(profile.z, half, mode='edge')
    zf = oaconvolve(zp, kern, mode='valid')
    return RoadProfile(profile.x0, profile.dx, zf)
