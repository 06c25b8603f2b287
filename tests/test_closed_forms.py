"""Closed forms the contact and comfort code must meet, written here from their sources
(issue 34): Hertz's sphere on a plane for the compiled penetration solver, and EN 12299's
mean comfort index N_MV on sinusoids, with the weightings' magnitudes from ISO 2631-1's
formulas and tabulated values."""

import math

import numpy as np
import pytest

from vtgym.contact.hertz import Material, hertz_contact, hertz_penetration_nb, hertz_table
from vtgym.metrics import comfort_nmv, weighting_response


def test_the_compiled_penetration_solver_is_hertz_for_a_sphere_on_a_plane():
    """Sphere of radius R on a plane (A = B = 1 / 2R): N = 4/3 E* sqrt(R) delta^1.5,
    a = b = sqrt(R delta), p0 = 3 N / (2 pi a^2) (Johnson, Contact Mechanics, 4.2)."""
    mat = Material()
    es = mat.plane_modulus_pa
    out = np.zeros(5)
    for R, delta in ((0.46, 5e-5), (0.46, 1e-4), (0.30, 2e-4)):
        n = hertz_penetration_nb(0.5 / R, 0.5 / R, delta, es, hertz_table(), out)
        expected = 4.0 / 3.0 * es * math.sqrt(R) * delta**1.5
        assert n == pytest.approx(expected, rel=1e-6)
        assert out[0] == pytest.approx(math.sqrt(R * delta), rel=1e-6)
        assert out[1] == pytest.approx(math.sqrt(R * delta), rel=1e-6)
        assert out[3] == pytest.approx(4.0 / 3.0 * es * math.sqrt(R), rel=1e-6)
        assert out[4] == pytest.approx(3 * n / (2 * math.pi * R * delta), rel=1e-6)


@pytest.mark.parametrize("ratio", [0.2, 1.0, 5.0, 40.0])
def test_the_compiled_solver_inverts_the_exact_hertz_contact(ratio):
    """For an elliptic contact (A / B from 0.2 to 40): the penetration solver's load, given
    to the exact (scipy) solution, gives back the penetration and the semi-axes (the
    compiled solver interpolates the table of the elliptic integrals: 1e-4)."""
    mat = Material()
    A, B = 2.0 * ratio / (1 + ratio), 2.0 / (1 + ratio)  # A + B = 2 1/m
    out = np.zeros(5)
    delta = 8e-5
    n = hertz_penetration_nb(A, B, delta, mat.plane_modulus_pa, hertz_table(), out)
    exact = hertz_contact(A, B, n, mat)
    assert exact.penetration_m == pytest.approx(delta, rel=1e-4)
    assert out[0] == pytest.approx(exact.a_m, rel=1e-4)
    assert out[1] == pytest.approx(exact.b_m, rel=1e-4)
    assert out[4] == pytest.approx(exact.max_pressure_pa, rel=1e-4)


def _iso_weighting(f, f1, f2, f3, f4, q4, f5=None, q5=None, f6=None, q6=None, k=1.0):
    """|W(f)| by ISO 2631-1 Annex A: band limiting (Butterworth high pass f1, low pass
    f2), acceleration-velocity transition (f3, f4, Q4) and upward step (f5, Q5, f6, Q6)."""
    s = 2j * math.pi * np.asarray(f, float)
    w = [2 * math.pi * x if x else None for x in (f1, f2, f3, f4, f5, f6)]
    q1 = 1 / math.sqrt(2)
    h = s**2 / (s**2 + w[0] * s / q1 + w[0] ** 2)
    h = h * w[1] ** 2 / (s**2 + w[1] * s / q1 + w[1] ** 2)
    h = h * (s + w[2]) * w[3] ** 2 / ((s**2 + w[3] * s / q4 + w[3] ** 2) * w[2])
    if f5:
        h = h * (s**2 + w[4] * s / q5 + w[4] ** 2) / (s**2 + w[5] * s / q6 + w[5] ** 2)
    return k * np.abs(h)


WD = dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63)
WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91)
# EN 12299's Wb (the Q values and K as metrics.md has them)
WB = dict(f1=0.4, f2=100.0, f3=16.0, f4=16.0, q4=0.63, f5=2.5, q5=0.8, f6=4.0, q6=0.8,
          k=1.024)


def test_the_weightings_meet_iso_2631_1s_formulas_and_table():
    f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0])
    for name, par in (("Wd", WD), ("Wk", WK), ("Wb", WB)):
        assert np.abs(weighting_response(name, f)) == pytest.approx(
            _iso_weighting(f, **par), rel=1e-9)
    # ISO 2631-1 Table 3 (weighting factors x 1000)
    assert 1000 * _iso_weighting([0.5, 1.0, 2.0, 4.0], **WD) == pytest.approx(
        [853, 1011, 890, 512], abs=1.0)
    assert 1000 * _iso_weighting([1.0, 4.0, 8.0], **WK) == pytest.approx(
        [482, 967, 1036], abs=1.5)


def test_nmv_of_sinusoids_is_the_hand_computed_value():
    """Three sinusoids of whole periods in each 5 s window, 5 min at 400 Hz: every window's
    weighted RMS is A |W(f)| / sqrt(2), so N_MV = 6 sqrt(sum (A |W(f)| / sqrt 2)^2)."""
    fs = 400.0
    t = np.arange(int(300 * fs)) / fs
    waves = ((0.20, 1.0, WD), (0.10, 2.0, WD), (0.30, 4.0, WB))
    ax, ay, az = (amp * np.sin(2 * math.pi * f * t) for amp, f, _ in waves)
    expected = 6 * math.sqrt(sum((amp * _iso_weighting([f], **par)[0] / math.sqrt(2)) ** 2
                                 for amp, f, par in waves))
    assert comfort_nmv(ax, ay, az, fs) == pytest.approx(expected, rel=2e-3)
    assert expected == pytest.approx(1.5, abs=0.4)  # comfortable (EN 12299: 1 to 2)
    assert comfort_nmv(ax[: int(299 * fs)], ay, az, fs) is None  # under 5 min: none
