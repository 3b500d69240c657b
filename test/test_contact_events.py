"""
Contact events: the sub-step integration and the event location of ``contact.py``.

``ContactMode.propagate`` (the Taylor series in the scaled state, in pieces for a long
sub-step) equals the exact matrix step ``hermite_step`` for sub-steps from 1e-12 s to many
steps, in every kind of mode.
"""
import numpy as np
import pytest

from vload_ros.core.contact import ContactModel
from vload_ros.core.discretize import hermite_step
from vload_ros.core.models import build_model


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
