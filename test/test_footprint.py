"""Footprint integrates to the tyre force (numerical quadrature, independent of the scaling)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from vload_ros.core.footprint import MAIN_LOBE_FRACTION, Footprint1D, Footprint2D


def integral_whole_line(fp, force):
    """Integral over the whole line: quadrature up to a, plus the oscillatory tail by QAWF."""
    length = fp.length
    a = 20.0 * length
    core, _ = quad(lambda x: fp.load(x, force), -a, a, limit=2000, epsabs=0, epsrel=1e-13,
                   points=[k * length / 2 for k in range(-40, 41)])
    # Tail of q(x) = p0 sin^2(b x) / (b x)^2 = p0 (1 - cos 2bx) / (2 b^2 x^2) beyond a, both sides.
    p0, b = fp.p0(force), 2 * math.pi / length
    smooth = p0 / (2 * b ** 2 * a)
    osc, _ = quad(lambda x: p0 / (2 * b ** 2 * x ** 2), a, np.inf, weight='cos', wvar=2 * b,
                  epsabs=1e-13 * force)
    return core + 2 * (smooth - osc)


@pytest.mark.parametrize('length', [0.05, 0.2, 0.45])
@pytest.mark.parametrize('force', [1.0, 4321.5])
def test_1d_integrates_to_force(length, force):
    fp = Footprint1D(length)
    assert integral_whole_line(fp, force) == pytest.approx(force, rel=1e-9)


@pytest.mark.parametrize('length', [0.05, 0.2])
def test_1d_truncated_integrates_to_force(length):
    fp = Footprint1D(length, truncate=True)
    total, _ = quad(lambda x: fp.load(x, 1000.0), -length / 2, length / 2, epsabs=0,
                    epsrel=1e-13)
    assert total == pytest.approx(1000.0, rel=1e-9)
    assert fp.load(0.51 * length, 1000.0) == 0.0
    assert MAIN_LOBE_FRACTION == pytest.approx(0.9028, abs=1e-4)


def test_2d_integrates_to_force():
    fp = Footprint2D(0.2, 0.3)
    # Separable: the 2-D integral is the product of two 1-D integrals of unit line loads.
    fx = Footprint1D(0.2)
    fy = Footprint1D(0.3)
    ix = integral_whole_line(fx, 1.0) / fx.p0(1.0)
    iy = integral_whole_line(fy, 1.0) / fy.p0(1.0)
    assert fp.p0(5000.0) * ix * iy == pytest.approx(5000.0, rel=1e-9)
    # And the pressure really is that product.
    x, y = 0.037, -0.081
    assert fp.pressure(x, y, 5000.0) == pytest.approx(
        fp.p0(5000.0) * fx.load(x, 1.0) / fx.p0(1.0) * fy.load(y, 1.0) / fy.p0(1.0), rel=1e-14)


def test_2d_truncated_integrates_to_force():
    from scipy.integrate import dblquad
    fp = Footprint2D(0.2, 0.3, truncate=True)
    total, _ = dblquad(lambda y, x: fp.pressure(x, y, 2500.0), -0.1, 0.1, -0.15, 0.15,
                       epsabs=0, epsrel=1e-12)
    assert total == pytest.approx(2500.0, rel=1e-9)


def test_bad_lengths_name_the_field():
    for bad in (0.0, -1.0, float('nan'), 11.0):
        with pytest.raises(ValueError, match='footprint length'):
            Footprint1D(bad)
    with pytest.raises(ValueError, match='footprint width'):
        Footprint2D(0.2, 0.0)
