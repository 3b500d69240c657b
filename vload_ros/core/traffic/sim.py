"""
TrafficSim: every vehicle of a traffic description on one road, one step at a time.

The driver a node calls once per step (and the batch's ``group`` engine): vehicles enter at
their entry step in their quasi-static state, every vehicle advances in one padded group
(``GroupStepper``), and a vehicle leaves after the step at which its last tyre is still at or
before the lane's exit. After construction and after every ``step``:
``loads()`` holds every tyre on the road at the current step, ``entered`` / ``left`` the
vehicles that entered at this step and those whose last sample was the previous one.
"""
from __future__ import annotations

import dataclasses
from typing import Iterable, Iterator

import numpy as np

from .description import TrafficDescription
from .fleet import VehicleFactory, VehicleInstance
from .group import GroupStepper
from .lanes import lane_tracks
from ..models import build_model


@dataclasses.dataclass
class StepLoads:
    """
    The tyre loads of one step, one entry per tyre on the road, ordered by vehicle, wheel.

    ``t`` (s); arrays: ``vehicle`` (id), ``wheel`` (index), ``x`` (road chainage, m), ``y``
    (lateral position, m), ``z`` (road elevation under the tyre, m), ``force`` (N, compression
    positive, 0 in the air), ``contact``.
    """

    t: float
    vehicle: np.ndarray
    wheel: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    force: np.ndarray
    contact: np.ndarray

    @property
    def size(self) -> int:
        """Tyres on the road."""
        return int(self.force.size)


class TrafficSim:
    """
    All vehicles of ``desc`` on ``road`` (its chainage frame), advanced in steps of ``dt``.

    ``vehicles`` (optional): the vehicles to drive, in order of entry (default: the
    description's own, endless with Poisson streams). ``unilateral`` as for the Stepper. Every
    vehicle is in one ``GroupStepper`` (``group``) whose capacity is the largest structure of
    the description's classes.
    """

    def __init__(self, desc: TrafficDescription, road, dt: float, unilateral: bool = True,
                 vehicles: Iterable[VehicleInstance] | None = None) -> None:
        self.desc, self.road, self.dt = desc, road, float(dt)
        self.unilateral = bool(unilateral)
        self.tracks = lane_tracks(desc, road)
        self._source: Iterator[VehicleInstance] = iter(
            VehicleFactory(desc, self.tracks, self.dt) if vehicles is None else vehicles)
        models = [build_model(c.model, c.nominal_params()) for c in desc.classes]
        self.group = GroupStepper(max(m.n_dof for m in models), max(m.n_wheels for m in models),
                                  road, self.dt, self.unilateral)
        self.step_count = 0
        self.entered: list[VehicleInstance] = []
        self.left: list[VehicleInstance] = []
        self.entered_total = self.left_total = 0
        self._layout = None
        self._next = next(self._source, None)
        self._admit()

    @property
    def t(self) -> float:
        """Time of the current step, s."""
        return self.step_count * self.dt

    @property
    def size(self) -> int:
        """Vehicles on the road."""
        return self.group.size

    @property
    def tyres(self) -> int:
        """Tyres on the road."""
        return self.group.tyres

    @property
    def lift_off_events(self) -> int:
        """Lift-offs of every vehicle so far, as the Steppers locate them."""
        return self.group.lift_off_events

    def _admit(self) -> None:
        while self._next is not None and self._next.entry_step <= self.step_count:
            v = self._next
            self.group.add(v)
            self.entered.append(v)
            self.entered_total += 1
            self._next = next(self._source, None)

    def step(self) -> None:
        """Advance one step: vehicles past their exit leave, the others step, new ones enter."""
        self.entered, self.left = [], []
        group = self.group
        if group.size:
            done = group.finished()
            if done.any():
                self.left = group.remove(~done)
            if group.size:
                # One road lookup for every tyre.
                group.advance(*self.road.elevation_slope(group.chainages()))
        self.left_total += len(self.left)
        self.step_count += 1
        self._admit()

    def run(self, steps: int) -> Iterator[None]:
        """
        Advance ``steps`` steps, one per iteration; after each, the outputs are as after ``step``.

        The numbers of ``step`` called ``steps`` times. Consecutive steps in which no vehicle
        enters or leaves share one road lookup (lockstep takes several steps per clock message).
        """
        steps = int(steps)
        while steps > 0:
            k = self._steady_steps(steps)
            if k <= 1:
                self.step()
                steps -= 1
                yield
                continue
            group = self.group
            z, slope = self.road.elevation_slope(group.chainages_ahead(k))
            for m in range(k):
                self.entered, self.left = [], []
                group.advance_ahead(m, z, slope)
                self.step_count += 1
                if m == k - 1:
                    self._admit()       # no vehicle enters before the last of them
                steps -= 1
                yield

    def _steady_steps(self, steps: int) -> int:
        """Return how many of the next ``steps`` steps keep the vehicles on the road as is."""
        if not self.group.size:
            return 0
        k = min(steps, self.group.steps_to_exit())
        if self._next is not None:
            # A vehicle entering after step m of them joins the steps after it.
            k = min(k, self._next.entry_step - self.step_count)
        return k

    def vehicles(self) -> list[VehicleInstance]:
        """Return the vehicles on the road, by id."""
        return list(self.group.vehicles)

    def _tyre_layout(self) -> tuple:
        """(vehicle, wheel, y) of the tyres on the road, kept while none enters or leaves."""
        g = self.group
        if self._layout is None or self._layout[0] != g.version:
            index = g.tyre_index
            self._layout = (g.version, np.repeat(g.ids, g.real.sum(axis=1)),
                            index % g.n_wheels, g.y.take(index))
        return self._layout[1:]

    def loads(self) -> StepLoads:
        """
        Every tyre on the road at the current step (see ``StepLoads``).

        ``vehicle``, ``wheel`` and ``y`` are kept between steps while no vehicle enters or
        leaves: do not modify them.
        """
        g = self.group
        vehicle, wheel, y = self._tyre_layout()
        index = g.tyre_index
        return StepLoads(self.t, vehicle, wheel, g.x.take(index), y, g.tyre_z(),
                         g.force.take(index), g.contact.take(index))
