"""Periodic continuation of a road: what a vehicle drives on with ``end_of_road: wrap``."""
from __future__ import annotations

import math

import numpy as np


class PeriodicRoad:
    """The road ``base`` repeated with period ``base.x_end - base.x_start`` (m).

    Chainage x is mapped to ``x_start + (x - x_start) mod period`` before evaluation, so a tyre
    before the start sees the end of the previous lap. ISO 8608 roads are generated as one period
    (their last sample equals the first), so their continuation is seamless; other roads may have
    a step where the end meets the start.
    """

    def __init__(self, base) -> None:
        period = float(base.x_end) - float(base.x_start)
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f'a periodic road needs a finite extent, got {period!r} m')
        self.base = base
        self.period = period
        self.x_start = -math.inf
        self.x_end = math.inf
        self._x0 = float(base.x_start)
        # (elevation, slope) at one chainage from one lookup, where the base road offers it
        # (the Stepper's per-step path looks for elevation_slope1).
        self._base_elevation_slope1 = getattr(base, 'elevation_slope1', None)
        if self._base_elevation_slope1 is not None:
            self.elevation_slope1 = self._elevation_slope1

    def _wrap(self, x):
        if isinstance(x, float):
            return self._x0 + (x - self._x0) % self.period
        return self._x0 + np.mod(np.asarray(x, dtype=float) - self._x0, self.period)

    def elevation(self, x):
        """Elevation (m) at chainage x (m) of the periodic road."""
        return self.base.elevation(self._wrap(x))

    def slope(self, x):
        """Slope dz/dx (-) at chainage x (m) of the periodic road."""
        return self.base.slope(self._wrap(x))

    def _elevation_slope1(self, x: float) -> tuple[float, float]:
        return self._base_elevation_slope1(self._wrap(float(x)))
