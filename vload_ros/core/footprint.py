"""sinc^2 tyre footprint, paper eqs. (1) and (2), scaled to carry exactly the tyre force.

1-D (load per unit length, N/m), x relative to the contact centre::

    q(x) = p0 sinc^2(2 pi x / L),          sinc(u) = sin(u) / u

Over the whole line the integral is p0 L / 2, so p0 = 2 F / L. Truncated to the main lobe
(|x| <= L / 2) the integral is p0 L Si(2 pi) / pi (Si the sine integral), so p0 = pi F / (L Si(2 pi)).

2-D (pressure, Pa), y lateral::

    p(x, y) = p0 sinc^2(2 pi x / Lx) sinc^2(2 pi y / Ly)

Over the plane the integral is p0 Lx Ly / 4, so p0 = 4 F / (Lx Ly); truncated to the main lobe
(|x| <= Lx / 2, |y| <= Ly / 2), p0 = F pi^2 / (Lx Ly Si(2 pi)^2).

The paper's p0 is an amplitude; here it is always derived from the force F (N), as its errata ask.
"""
from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
from scipy.special import sici

_SI_2PI = float(sici(2.0 * math.pi)[0])
MAIN_LOBE_FRACTION = 2.0 * _SI_2PI / math.pi
"""Share of the untruncated 1-D footprint's load inside its main lobe (about 0.903)."""


def _sinc2(u: np.ndarray) -> np.ndarray:
    # numpy's sinc is sin(pi t) / (pi t): sinc(u / pi) = sin(u) / u.
    return np.sinc(u / math.pi) ** 2


def _check_length(name: str, value: float) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f'{name} must be a number in (0, 10] m, got {value!r}')
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range
        value = math.inf
    if not (math.isfinite(value) and 1e-6 <= value <= 10.0):
        # The floor keeps p0 = 2 F / L (and 4 F / (Lx Ly)) finite for any tyre force.
        raise ValueError(f'{name} must be in [1e-06, 10] m, got {value!r}')
    return value


def _check_truncate(value) -> bool:
    # A string such as 'false' would be truthy: only real booleans are accepted.
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f'footprint truncate must be a bool, got {value!r}')
    return bool(value)


@dataclasses.dataclass(frozen=True)
class Footprint1D:
    """Line load of one tyre: ``length`` L (m) of load transfer; ``truncate`` to the main lobe."""

    length: float
    truncate: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, 'length', _check_length('footprint length (m)', self.length))
        object.__setattr__(self, 'truncate', _check_truncate(self.truncate))

    def p0(self, force: float) -> float:
        """Peak line load (N/m) so that the footprint carries ``force`` (N)."""
        if self.truncate:
            return math.pi * force / (self.length * _SI_2PI)
        return 2.0 * force / self.length

    @property
    def half_extent(self) -> float:
        """Half length of the support (m): L/2 for the main lobe, else where it is drawn (2 L)."""
        return self.length / 2.0 if self.truncate else 2.0 * self.length

    def load(self, x, force: float) -> np.ndarray:
        """Line load (N/m) at offsets ``x`` (m) from the contact centre for tyre force (N)."""
        x = np.asarray(x, dtype=float)
        q = self.p0(force) * _sinc2(2.0 * math.pi * x / self.length)
        if self.truncate:
            q = np.where(np.abs(x) <= self.length / 2.0, q, 0.0)
        return q


@dataclasses.dataclass(frozen=True)
class Footprint2D:
    """Contact pressure of one tyre: ``length`` Lx and ``width`` Ly (m); optional truncation."""

    length: float
    width: float
    truncate: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, 'length', _check_length('footprint length (m)', self.length))
        object.__setattr__(self, 'width', _check_length('footprint width (m)', self.width))
        object.__setattr__(self, 'truncate', _check_truncate(self.truncate))

    def p0(self, force: float) -> float:
        """Peak pressure (Pa) so that the footprint carries ``force`` (N)."""
        if self.truncate:
            return force * math.pi ** 2 / (self.length * self.width * _SI_2PI ** 2)
        return 4.0 * force / (self.length * self.width)

    def pressure(self, x, y, force: float) -> np.ndarray:
        """Pressure (Pa) at offsets ``x`` (along), ``y`` (across) in m, for tyre force (N)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        p = (self.p0(force) * _sinc2(2.0 * math.pi * x / self.length)
             * _sinc2(2.0 * math.pi * y / self.width))
        if self.truncate:
            inside = (np.abs(x) <= self.length / 2.0) & (np.abs(y) <= self.width / 2.0)
            p = np.where(inside, p, 0.0)
        return p
