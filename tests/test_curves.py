"""Curves: alignment geometry (tangent, clothoid, circle), cant, the quasi-static balance,
the kernel tables, and the configuration."""

import math
from dataclasses import fields

import numpy as np
import pytest

import vtgym
from vtgym import curves as C
from vtgym.config import GRAVITY_M_PER_S2 as G
from vtgym.config import ConfigError, CurveConfig, ScenarioConfig


def _curve(**kw):
    base = dict(radius_m=7000.0, cant_mm=175.0, start_m=100.0, transition_in_m=590.0,
                circular_m=800.0, transition_out_m=490.0, direction="right")
    base.update(kw)
    cfg = CurveConfig(**base)
    cfg.validate()
    return cfg


def test_curvature_is_continuous_linear_in_transitions_and_one_over_r_on_the_circle():
    c = _curve()
    s0, s1, s2, s3 = C.curve_stations(c)
    assert (s0, s1, s2, s3) == (100.0, 690.0, 1490.0, 1980.0)
    R = c.radius_m
    # C0 at every station: the jump across +-1 um is only the slope times 2 um
    for s in (s0, s1, s2, s3):
        k = C.curvature_at(c, np.array([s - 1e-6, s, s + 1e-6]))
        assert np.max(np.abs(np.diff(k))) < 1e-8 / R, s
    # linear in the transitions
    xi = np.linspace(s0, s1, 101)
    assert np.max(np.abs(C.curvature_at(c, xi) - (xi - s0) / (590.0 * R))) < 1e-15
    xo = np.linspace(s2, s3, 77)
    assert np.max(np.abs(C.curvature_at(c, xo) - (1 - (xo - s2) / 490.0) / R)) < 1e-15
    # 1/R on the circle, 0 on tangent track
    assert np.all(C.curvature_at(c, np.linspace(s1, s2, 50)) == pytest.approx(1 / R, rel=1e-15))
    assert not np.any(C.curvature_at(c, np.array([-1e3, 0.0, s0, s3, s3 + 1, 1e5])))
    # a left curve is the mirror image (negative: its centre towards -y)
    left = _curve(direction="left")
    x = np.linspace(0, 2500, 1001)
    assert np.array_equal(C.curvature_at(left, x), -C.curvature_at(c, x))
    assert np.array_equal(C.cant_angle_at(left, x), -C.cant_angle_at(c, x))
    # slopes: d kappa/dx = 1/(R L) in, -1/(R L) out, 0 elsewhere; finite differences agree
    rate = C.curvature_rate_at(c, np.array([50.0, 300.0, 1000.0, 1700.0, 2100.0]))
    assert rate == pytest.approx([0, 1 / (R * 590), 0, -1 / (R * 490), 0], rel=1e-12)
    xm = np.array([300.0, 1700.0])
    fd = (C.curvature_at(c, xm + 0.5) - C.curvature_at(c, xm - 0.5)) / 1.0
    assert fd == pytest.approx(C.curvature_rate_at(c, xm), rel=1e-9)


def test_zero_length_transitions_give_a_curvature_step():
    c = _curve(transition_in_m=0.0, transition_out_m=0.0)
    k = C.curvature_at(c, np.array([99.999, 100.0, 899.999, 900.0]))
    assert k == pytest.approx([0, 1 / 7000, 1 / 7000, 0])


def test_cant_angle_follows_the_cant():
    c = _curve()
    s0, s1, s2, s3 = C.curve_stations(c)
    b = c.half_spacing_m
    assert b == 0.75  # (1435 + 65) mm / 2: cant is measured over 1500 mm
    x = np.linspace(0, 2200, 4401)
    h = C.cant_mm_at(c, x)
    phi = C.cant_angle_at(c, x)
    assert np.max(np.abs(2 * b * np.sin(phi) * 1e3 - h)) < 1e-10
    assert C.cant_angle_at(c, 1000.0) == pytest.approx(math.asin(0.175 / 1.5), rel=1e-14)
    assert math.asin(0.175 / 1.5) == pytest.approx(0.116933, abs=1e-6)  # by hand
    # cant linear in the transitions, 175 mm on the circle, 0 outside
    xi = np.linspace(s0, s1, 31)
    assert C.cant_mm_at(c, xi) == pytest.approx(175.0 * (xi - s0) / 590.0, abs=1e-12)
    assert C.cant_mm_at(c, 1200.0) == 175.0 and C.cant_mm_at(c, 2000.0) == 0.0
    # right curve: the outer (left) rail is higher, positive roll, the sign of curvature
    assert np.all(np.sign(phi) == np.sign(C.curvature_at(c, x)))
    # the cant-angle rate is the derivative of the cant angle
    xm = np.array([200.0, 600.0, 1600.0, 1900.0])
    fd = (C.cant_angle_at(c, xm + 0.01) - C.cant_angle_at(c, xm - 0.01)) / 0.02
    assert fd == pytest.approx(C.cant_angle_rate_at(c, xm), rel=1e-6)
    # the gauge sets b when no spacing is given
    assert CurveConfig(radius_m=1000.0, gauge_mm=1000.0).half_spacing_m == pytest.approx(0.5325)


def test_heading_is_the_integral_of_curvature():
    c = _curve()
    x = np.linspace(0.0, 2500.0, 250_001)
    k = C.curvature_at(c, x)
    num = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(x))])
    assert np.max(np.abs(C.heading_at(c, x) - num)) < 1e-9
    assert C.heading_at(c, 1e4) == pytest.approx((590 / 2 + 800 + 490 / 2) / 7000, rel=1e-14)


def test_equilibrium_speed_and_cant_deficiency_by_hand():
    # R = 7000 m, 175 mm, 350 km/h: h_eq = 1500 v^2 / (g R) = 206.47 mm, deficiency 31.47 mm
    v = 350 / 3.6
    hand = 1500.0 * v**2 / (9.81 * 7000.0) - 175.0
    assert hand == pytest.approx(31.469, abs=1e-3)
    assert C.cant_deficiency_mm(v, 7000.0, 175.0) == pytest.approx(hand, rel=1e-12)
    # the 11.8 V^2/R rule of thumb (V in km/h) within 0.1 mm
    assert C.cant_deficiency_mm(v, 7000.0, 175.0) == pytest.approx(
        11.8 * 350**2 / 7000 - 175, abs=0.1)
    # a_u = g h_d / (2b) = 0.2058 m/s^2 at 350 km/h; cant excess at 300 km/h: -0.1524 m/s^2
    assert C.unbalanced_lateral_acceleration(v, 7000.0, 175.0) == pytest.approx(
        9.81 * hand * 1e-3 / 1.5, rel=1e-12)
    assert C.unbalanced_lateral_acceleration(v, 7000.0, 175.0) == pytest.approx(0.2058, abs=1e-4)
    assert C.unbalanced_lateral_acceleration(300 / 3.6, 7000.0, 175.0) == pytest.approx(
        (300 / 3.6) ** 2 / 7000 - 9.81 * 0.175 / 1.5, rel=1e-12)
    assert C.cant_deficiency_mm(300 / 3.6, 7000.0, 175.0) == pytest.approx(-23.31, abs=0.01)
    # equilibrium speed sqrt(g R h / 2b) = 322.2 km/h, where a_u vanishes (both forms)
    veq = C.equilibrium_speed(7000.0, 175.0)
    assert veq * 3.6 == pytest.approx(322.23, abs=0.01)
    assert abs(C.unbalanced_lateral_acceleration(veq, 7000.0, 175.0)) < 1e-12
    assert abs(C.cant_deficiency_mm(veq, 7000.0, 175.0)) < 1e-9
    veq_x = C.equilibrium_speed(7000.0, 175.0, exact=True)
    assert abs(C.unbalanced_lateral_acceleration(veq_x, 7000.0, 175.0, exact=True)) < 1e-12
    assert veq_x > veq  # tan > sin
    # the force: m a_u
    assert C.quasi_static_lateral_force(4.8e4, v, 7000.0, 175.0) == pytest.approx(
        4.8e4 * 0.20581, rel=1e-4)


def test_track_plane_force_balance_closes_in_the_fixed_frame():
    """F_y = m a_u along the track plane and N = m (g cos + v^2 kappa sin) normal to it,
    rotated back to the horizontal/vertical frame, give exactly the centripetal force and
    carry the weight (y towards the right rail, z down, phi > 0: right rail lower)."""
    m = 4.5e4
    for direction in ("right", "left"):
        c = _curve(direction=direction)
        for kmh in (200.0, 322.0, 350.0):
            v = kmh / 3.6
            x = 1000.0  # on the circle
            kappa, phi = C.curvature_at(c, x), C.cant_angle_at(c, x)
            Fy = m * C.quasi_static_lateral_acceleration_at(c, x, v)
            N = m * C.track_plane_normal_acceleration(v, kappa, phi)
            # track-plane axes: e_y = (cos, sin), e_up = (sin, -cos) in (y, z_down)
            horizontal = Fy * np.cos(phi) + N * np.sin(phi)
            vertical = Fy * np.sin(phi) - N * np.cos(phi) + m * G
            assert horizontal == pytest.approx(m * v**2 * kappa, rel=1e-12, abs=1e-9)
            assert abs(vertical) < 1e-9 * m * G
            # the unsigned form: towards the curve centre
            sign = 1.0 if direction == "right" else -1.0
            assert sign * Fy == pytest.approx(C.quasi_static_lateral_force(
                m, v, 7000.0, 175.0, exact=True), rel=1e-12)
    # small-angle form within (1 - cos phi) v^2/R of the exact one
    v = 350 / 3.6
    diff = (C.unbalanced_lateral_acceleration(v, 7000.0, 175.0)
            - C.unbalanced_lateral_acceleration(v, 7000.0, 175.0, exact=True))
    assert diff == pytest.approx((1 - math.cos(math.asin(0.175 / 1.5))) * v**2 / 7000, rel=1e-9)


def test_curve_tables_on_the_grid_and_the_kernel_interpolation():
    c = _curve()
    grid = -40.0 + 0.01 * np.arange(250_000)
    t = C.curve_tables(c, grid)
    assert set(C.CURVE_TABLE_COLUMNS) <= set(t)
    for k in C.CURVE_TABLE_COLUMNS:
        assert t[k].shape == grid.shape and t[k].dtype == np.float64 and t[k].flags.c_contiguous
    assert np.array_equal(t["curvature_1_per_m"], C.curvature_at(c, grid))
    assert np.array_equal(t["cant_angle_rad"], C.cant_angle_at(c, grid))
    assert np.max(np.abs(t["design_cross_level_m"] - C.cant_mm_at(c, grid) * 1e-3)) < 1e-15
    stacked = C.stack_curve_tables(t)
    assert stacked.shape == (len(C.CURVE_TABLE_COLUMNS), grid.size)
    assert np.array_equal(stacked[2], t["cant_angle_rad"])
    row = t["curvature_1_per_m"]
    for xq in (-100.0, 123.456, 690.0, 1234.5678, 2459.99, 1e4):
        assert C.interp_uniform(row, grid[0], 0.01, xq) == pytest.approx(
            np.interp(xq, grid, row), rel=1e-9, abs=1e-18)
    # no curve: zeros
    z = C.curve_tables(None, grid)
    assert not any(np.any(z[k]) for k in C.CURVE_TABLE_COLUMNS)


def test_curve_config_validation_and_scenario_field():
    assert "curve" in {f.name for f in fields(ScenarioConfig)}
    assert vtgym.load_scenario("default").curve is None
    with pytest.raises(ConfigError, match=r"curve\.direction = 'up'"):
        vtgym.load_scenario("default", overrides={"curve": {"radius_m": 7000,
                                                             "direction": "up"}})
    with pytest.raises(ConfigError, match=r"curve\.radius_m = 5.0 is outside"):
        vtgym.load_scenario("default", overrides={"curve": {"radius_m": 5.0}})
    with pytest.raises(ConfigError, match=r"missing parameter\(s\) curve\.radius_m"):
        vtgym.load_scenario("default", overrides={"curve": {"cant_mm": 100.0}})
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) curve\.superelevation"):
        vtgym.load_scenario("default", overrides={"curve": {"radius_m": 1e3,
                                                             "superelevation": 1}})
    # (on the spatial model: the vertical one refuses a curve, issue 26)
    sc = vtgym.load_scenario("default", overrides={"curve": {"radius_m": 5000.0},
                                                   "curve.cant_mm": 120.0, "model": "spatial"})
    assert sc.curve == CurveConfig(radius_m=5000.0, cant_mm=120.0)
    assert vtgym.load_scenario(sc.to_dict()) == sc


def test_curve_preset_enters_the_circle_within_its_run():
    sc = vtgym.load_scenario("curve")
    c = sc.curve
    assert (c.radius_m, c.cant_mm, c.direction) == (7000.0, 175.0, "right")
    assert sc.model == "spatial" and sc.vehicle.name == "hs_passenger"
    s0, s1, s2, _ = C.curve_stations(c)
    run = sc.speed_m_per_s * sc.duration_s
    assert s0 > sc.excitation.ramp_length_m  # starts on tangent track
    assert s1 + 2 * sc.speed_m_per_s < run < s2  # at least 2 s on the circle, ends there
    # the quasi-static state documented in the preset
    assert C.cant_deficiency_mm(sc.speed_m_per_s, c.radius_m, c.cant_mm) == pytest.approx(
        -23.3, abs=0.05)
    assert C.quasi_static_lateral_acceleration_at(c, 0.5 * (s1 + run), sc.speed_m_per_s) \
        == pytest.approx(-0.159, abs=1e-3)
    assert vtgym.load_scenario(sc.to_dict()) == sc
    # the vertical model has no track alignment: refused, naming the model that has one
    # (issue 26: it used to run the preset on tangent track without a word)
    with pytest.raises(ConfigError, match=r"curve: the vertical model.*model=spatial"):
        vtgym.load_scenario("curve", model="vertical")
