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


def test_the_line_data_carry_the_accelerometers_kinematic_part():
    """SpatialModel.line_lateral_acceleration (a_u from the curve's data and the speed,
    the frame's yaw acceleration times the lever above each bogie): subtracted from what
    the accelerometers read it leaves, beside the track-relative acceleration, only the
    gravity tilt of each body's roll on its track frame, -g_n phi (a transition, rigid
    track, 1 s in)."""
    import vtgym  # noqa: F401
    from vtgym import load_scenario
    from vtgym.physics import make_model
    from vtgym.physics.spatial.vehicle import CARBODY, ROLL, dof

    cfg = load_scenario("curve").replace(**{
        "model": "spatial", "track": "rigid", "excitation.spectrum": None,
        "speed_kmh": 250.0, "curve.radius_m": 2000.0, "curve.cant_mm": 100.0,
        "curve.start_m": 10.0, "curve.transition_in_m": 150.0})
    model = make_model(cfg, n_envs=1, distance_m=120.0)
    model.set_excitation(cfg, 0, None, random=False)
    model.reset()
    model.step(int(1.0 / model.dt))
    m = model.measurement(0)
    line = m["line_lateral_acc"]
    assert 0.1 < line[0] < 1.5  # in the transition: a real quasi-static part
    assert line[1] != line[2]  # the front ahead of the rear on the ramp
    tilt = m["carbody_lateral_accelerometer"] - m["carbody_lateral_acc"] - line[:3]
    phi = model.X[0, dof(CARBODY, ROLL)]
    assert np.allclose(tilt, -9.81 * phi, rtol=0.02, atol=1e-6)
