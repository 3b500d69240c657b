"""
Contact events: the sub-step integration and the event location of ``contact.py``.

``ContactMode.propagate`` (the Taylor series in the scaled state, in pieces for a long
sub-step) equals the exact matrix step ``hermite_step`` for sub-steps from 1e-12 s to many
steps, in every kind of mode; a located switch is bracketed within the event tolerance.
"""
import numpy as np
import pytest

from vload_ros.core.contact import ContactMode, ContactModel, EVENT_TOL
from vload_ros.core.discretize import hermite_step
from vload_ros.core.models import build_model
from vload_ros.core.road import iso8608
from vload_ros.core.stepper import Stepper

DT = 1e-3


@pytest.mark.parametrize('kind', ['qcm', 'hcm4', 'full_car', 'articulated'])
def test_propagate_equals_the_matrix_step_for_short_and_long_sub_steps(kind):
    cm = ContactModel(build_model(kind))
    rng = np.random.default_rng(3)
    for mode in (0, 1, cm.n_modes - 1):
        m = cm.mode(mode)
        n2, w2 = m.A.shape[0], m.B.shape[1]
        for h in (1e-12, 1e-7, 3e-4, 1e-3, 2.5e-3, 7e-3, 0.05):
            s0 = rng.normal(size=n2)
            u0, u1 = 1e-2 * rng.normal(size=w2), 1e-2 * rng.normal(size=w2)
            phi, gamma, gamma_f = hermite_step(m.A, m.B, h, m.f)
            exact = phi @ s0 + gamma @ np.concatenate([u0, u1]) + gamma_f
            got = m.propagate(h, s0, u0, u1)
            assert np.abs(got - exact).max() <= 1e-14 * np.abs(exact).max(), (mode, h)


def test_located_switches_are_bracketed_within_the_tolerance_in_few_trials(monkeypatch):
    """
    Check every first switch of a step of a full car on a rough road against its guard.

    A tol after the located time the tyre has switched, 2 tol before it not yet (the sub-step
    from the step's start integrated again, with the Stepper's own road input); a located
    switch takes few exact sub-steps (the cubic estimate of the switch and two closing trials).
    """
    model = build_model('full_car')
    road = iso8608('D', length=120.0, dx=0.05, seed=11)
    speed = 25.0
    st = Stepper(model, road, speed, DT, initial_state='quasi_static')
    cm = st.contact_model
    offsets = [float(a) for a in model.wheel_offsets]
    w = model.n_wheels
    calls = []
    propagate = ContactMode.propagate
    monkeypatch.setattr(ContactMode, 'propagate',
                        lambda self, *a: calls.append(1) or propagate(self, *a))
    checked = 0
    for _ in range(4000):
        s0, mode, t0, front = st.state.copy(), st.mode, st.t, st.front_x()
        seen = len(st.events)
        st.step()
        if len(st.events) == seen:
            continue
        first = list(st.events)[seen]

        def road_at(tau):
            u = np.empty(2 * w)
            for j, off in enumerate(offsets):
                y, slope = road.elevation_slope(front + speed * tau + off)
                u[j], u[w + j] = y, speed * slope
            return u

        u0 = road_at(0.0)
        tau_e = first.t - t0
        for tau, switches in ((tau_e + EVENT_TOL, True), (tau_e - 2 * EVENT_TOL, False)):
            u = road_at(tau)
            _, switched = cm.distances(mode, cm.mode(mode).propagate(tau, s0, u0, u), u)
            assert (first.wheel in switched) == switches, (first, tau)
        checked += 1
    events = st.lift_offs.sum() + st.landings.sum()
    assert checked > 50
    # Exact sub-steps per event: the trials and the rest of the step after it.
    assert len(calls) - 2 * checked <= 5 * events
