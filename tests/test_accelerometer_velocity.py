"""The velocity estimate from an accelerometer that reads a curve's quasi-static part
(issue 33): :class:`vtgym.control.HighPassIntegrator`, v / a = s / (s + w)^2, checked
against its analytic responses: nothing from a constant reading, r / w^2 from a ramp, and
at f >> f_hp the velocity's amplitude with a phase lead of 2 atan(f_hp / f)."""

import math

import numpy as np
import pytest

from vtgym.control import HighPassIntegrator

F_HP, DT = 0.5, 1.0 / 2000.0
W = 2 * math.pi * F_HP


def _run(acc):
    est = HighPassIntegrator(F_HP, DT, n=1)
    return np.array([est(np.array([a]))[0] for a in acc])


def test_a_constant_reading_gives_no_velocity():
    v = _run(np.full(int(20 / DT), 0.57))  # a_u on the circle, from the first sample
    assert np.abs(v).max() < 1e-12


def test_a_ramp_gives_r_over_w_squared_and_its_end_decays():
    r, t_ramp = 0.094, 12.0  # spatial_v1's transition: 0.574 m/s^2 over 6.1 s
    t = np.arange(int((t_ramp + 15) / DT)) * DT
    acc = r * np.minimum(t, t_ramp)
    v = _run(acc)
    assert v[int(t_ramp / DT) - 1] == pytest.approx(r / W**2, rel=0.01)
    assert abs(v[-1]) < 1e-3 * r / W**2


@pytest.mark.parametrize("f", [2.0, 5.0])
def test_above_the_corner_it_is_the_velocity_with_the_two_stages_lead(f):
    t = np.arange(int(30 / DT)) * DT
    acc = np.cos(2 * math.pi * f * t)
    v = _run(acc)[t > 20]
    ts = t[t > 20]
    # fit v = A cos(2 pi f t) + B sin(2 pi f t)
    M = np.column_stack([np.cos(2 * math.pi * f * ts), np.sin(2 * math.pi * f * ts)])
    (a, b), *_ = np.linalg.lstsq(M, v, rcond=None)
    w = 2 * math.pi * f
    H = 1j * w / (1j * w + W) ** 2  # v / a
    assert math.hypot(a, b) == pytest.approx(abs(H), rel=0.01)
    # the true velocity sin(w t) / w: its phase -90 deg; the estimate leads it by 2 atan
    lead = math.atan2(-b, a) + math.pi / 2
    assert lead == pytest.approx(2 * math.atan(F_HP / f), abs=0.01)
