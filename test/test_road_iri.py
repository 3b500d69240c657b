"""IRI by the Golden Car at 80 km/h against its analytic frequency response."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from vload_ros.core import road as R
from vload_ros.core.iri import IRI_SPEED, golden_car_model, iri

V = 80.0 / 3.6
# Golden Car per unit sprung mass (ASTM E1926): k_s/m_s, c_s/m_s, k_t/m_s, m_u/m_s.
KS, CS, KT, MU = 63.3, 6.0, 653.0, 0.15
M = np.diag([1.0, MU])
C = np.array([[CS, -CS], [-CS, CS]])
K = np.array([[KS, -KS], [-KS, KS + KT]])


def suspension_slope_gain(wavelength):
    """|x_s' - x_u'| / v per metre of elevation amplitude at ``wavelength`` (m), complex-exact."""
    w = 2.0 * math.pi * V / wavelength
    x = np.linalg.solve(K - w * w * M + 1j * w * C, np.array([0.0, KT]))
    return abs(1j * w * (x[0] - x[1])) / V


def moving_average_gain(wavelength, dx, base=0.25):
    k = max(1, math.floor(base / dx + 0.5))  # ASTM nint
    return abs(math.sin(math.pi * k * dx / wavelength) / (k * math.sin(math.pi * dx / wavelength)))


def test_the_preset_is_the_golden_car():
    m = golden_car_model()
    p = m.params
    assert p.k_s / p.m_s == pytest.approx(KS) and p.c_s / p.m_s == pytest.approx(CS)
    assert p.k_u / p.m_s == pytest.approx(KT) and p.m_u / p.m_s == pytest.approx(MU)
    assert p.c_u == 0.0
    assert IRI_SPEED == pytest.approx(22.2222222, rel=1e-8)


@pytest.mark.parametrize('wavelength', [0.5, 1.0, 2.4, 5.0, 10.0, 20.0])
def test_sinusoid_matches_the_analytic_frequency_response(wavelength):
    amplitude, dx = 0.001, 0.025
    profile = R.sample(R.harmonic(amplitude, wavelength, -math.pi / 2), 0.0, dx, 160001)
    # Mean of |sin| is 2 / pi; the 250 mm moving average scales the amplitude.
    expected = (1000.0 * (2.0 / math.pi) * suspension_slope_gain(wavelength) * amplitude
                * moving_average_gain(wavelength, dx))
    assert iri(profile) == pytest.approx(expected, rel=0.01)


def test_flat_constant_and_constant_slope_roads_give_zero():
    assert iri(R.flat(), 0.0, 200.0) == 0.0
    x = 0.05 * np.arange(4001)
    assert iri(R.RoadProfile(0.0, 0.05, np.full(x.size, 0.7))) == pytest.approx(0.0, abs=1e-12)
    # ASTM E1926 initialisation: the car starts riding on the initial slope, no transient.
    assert iri(R.RoadProfile(0.0, 0.05, 0.02 * x - 1.0)) == pytest.approx(0.0, abs=1e-9)


def test_linear_in_the_profile_and_smoothing_matters():
    p = R.iso8608('C', length=500.0, dx=0.05, seed=8)
    p2 = R.RoadProfile(p.x0, p.dx, 2.0 * p.z)
    assert iri(p2) == pytest.approx(2.0 * iri(p), rel=1e-9)
    short = R.sample(R.harmonic(0.001, 0.3), 0.0, 0.01, 50001)
    # 0.3 m waves are mostly removed by the 250 mm average (gain ~0.17).
    assert iri(short, smoothing=None) > 4.0 * iri(short)


def test_iso_class_c_matches_the_random_vibration_expectation():
    params = R.ISO8608Params('C', length=10000.0, dx=0.05, seed=21)
    p = R.generate_iso8608(params)

    def integrand(n):
        lam = 1.0 / n
        return (suspension_slope_gain(lam) * moving_average_gain(lam, 0.05)) ** 2 * params.psd(n)

    var = quad(integrand, params.n_min, params.n_max, limit=400, points=[0.05, 0.1, 0.4, 1.0])[0]
    # Gaussian: E|u| = sqrt(2 / pi) sigma_u.
    expected = 1000.0 * math.sqrt(2.0 / math.pi * var)
    assert 8.0 < expected < 9.5  # the class C centre is a "fair" road, IRI of about 8.7 m/km
    assert iri(p) == pytest.approx(expected, rel=0.05)


def test_analytic_roads_need_an_extent_and_subranges_work():
    with pytest.raises(ValueError, match='x_start'):
        iri(R.harmonic(0.001, 5.0))
    with pytest.raises(ValueError, match='x_end > x_start'):
        iri(R.flat(), 10.0, 5.0)
    p = R.iso8608('B', length=400.0, dx=0.05, seed=1)
    whole = iri(p)
    first, second = iri(p, 0.0, 200.0), iri(p, 200.0, 400.0)
    assert min(first, second) < whole < max(first, second) or first == pytest.approx(second)
