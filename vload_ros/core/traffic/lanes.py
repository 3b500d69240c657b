"""
Lanes on the road: travel direction, entry and exit, and the road as a vehicle sees it.

A vehicle integrates in its own travel frame, exactly as a single vehicle on the Stepper: the
front tyre at travel chainage ``s = start + v t``, the other tyres behind it at ``s + offset``.
In a lane of direction +1 the travel chainage is the road chainage; in a lane of direction -1
it is its negative, and the vehicle drives on the mirrored road ``z_m(s) = z(-s)``,
``dz_m/ds = -z'(-s)`` (``MirroredRoad``), so the models, which only move forward, need no
change. For now every lane reads the one road profile (two-track roads come later): each step
looks up every tyre on the road at once (``TrafficSim``; ``road_inputs`` at a vehicle's
entry), the place a lane's own track would replace.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .description import Lane, TrafficDescription
from ..road import Road


class MirroredRoad(Road):
    """The road ``base`` seen driving toward decreasing chainage: ``z_m(s) = z(-s)``."""

    def __init__(self, base) -> None:
        self.base = base

    @property
    def x_start(self) -> float:
        """First travel chainage, m: minus the road's last."""
        return -float(self.base.x_end)

    @property
    def x_end(self) -> float:
        """Last travel chainage, m: minus the road's first."""
        return -float(self.base.x_start)

    def elevation(self, x):
        """Elevation (m) at travel chainage x (m), i.e. at road chainage -x."""
        if isinstance(x, float):
            return self.base.elevation(-x)
        return self.base.elevation(np.negative(np.asarray(x, dtype=float)))

    def slope(self, x):
        """Slope dz_m/ds (-) at travel chainage x (m): minus the road's slope at -x."""
        if isinstance(x, float):
            return -self.base.slope(-x)
        return np.negative(self.base.slope(np.negative(np.asarray(x, dtype=float))))

    def elevation_slope(self, x):
        """Return (elevation (m), slope (-)) at travel chainage x (m) from one lookup at -x."""
        z, s = self.base.elevation_slope(-x)
        return z, -s


@dataclasses.dataclass(frozen=True, eq=False)
class LaneTrack:
    """A lane resolved on a road: entry and exit as travel chainages (m), the road driven."""

    lane: Lane
    index: int
    road: object
    entry: float
    exit_x: float

    @property
    def direction(self) -> int:
        """+1 or -1."""
        return self.lane.direction


def lane_tracks(desc: TrafficDescription, road) -> tuple[LaneTrack, ...]:
    """Resolve every lane of ``desc`` on ``road`` (entry/exit default: the road's ends)."""
    tracks = []
    for index, lane in enumerate(desc.lanes):
        start, end = float(road.x_start), float(road.x_end)
        if lane.direction < 0:
            start, end = end, start
        entry = start if lane.entry_x is None else lane.entry_x
        exit_ = end if lane.exit_x is None else lane.exit_x
        if not (math.isfinite(entry) and math.isfinite(exit_)):
            raise ValueError(f'traffic lanes[{lane.name}]: the road has no finite ends '
                             f'({road.x_start:g} .. {road.x_end:g} m): give entry_x and exit_x '
                             '(m)')
        if (exit_ - entry) * lane.direction <= 0.0:
            raise ValueError(f'traffic lanes[{lane.name}].exit_x must lie after entry_x in the '
                             f'direction of travel, got {entry:g} -> {exit_:g} m')
        sign = float(lane.direction)
        seen = road if lane.direction > 0 else MirroredRoad(road)
        tracks.append(LaneTrack(lane, index, seen, sign * entry, sign * exit_))
    return tuple(tracks)


def road_inputs(road, travel_x: np.ndarray, sign: np.ndarray, speed: np.ndarray,
                out: np.ndarray) -> np.ndarray:
    """
    Road input [y, y'] of every tyre in one lookup; returns the road chainages (m).

    ``travel_x`` (N, w) travel chainages, ``sign`` (N, 1) the lane directions (+-1.0),
    ``speed`` (N, 1) m/s; ``out`` (N, 2w) receives [y (m), y' (m/s)] per tyre (``road_input``).
    """
    x = np.multiply(travel_x, sign)
    road_input(*road.elevation_slope(x), sign, speed, out)
    return x


def road_input(z: np.ndarray, slope: np.ndarray, sign: np.ndarray, speed: np.ndarray,
               out: np.ndarray) -> None:
    """
    Write [y, y'] per tyre into ``out`` (N, 2w) from the road's elevation and slope (N, w).

    The numbers a Stepper on the lane's road (``LaneTrack.road``) computes: ``y' = v dz_m/ds``
    with ``dz_m/ds = sign z'(sign s)``, negations being exact.
    """
    w = z.shape[1]
    out[:, :w] = z
    input_rate(slope, speed * sign, out[:, w:])


def input_rate(slope: np.ndarray, velocity: np.ndarray, out: np.ndarray | None = None):
    """
    Return the road input rate y' (m/s) of tyres at road ``slope`` (-), ``velocity`` v sign.

    ``y' = v dz_m/ds = (v sign) z'(sign s)``: the road's slope at the road chainage times the
    signed speed (m/s) of the vehicle along the road's chainage.
    """
    return np.multiply(slope, velocity, out=out)
