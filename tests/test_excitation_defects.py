"""Local defects, wheel flats and support defects in the coupled model."""

import math

import numpy as np
import pytest

import vtgym
from vtgym.config import ConfigError, DefectConfig
from vtgym.excitation import build_profile, defect_elevation, wheel_flat_depth
from vtgym.simulation import configure_excitation

FLAT = {"excitation.spectrum": None}


def _model(sc, seed=0):
    m = vtgym.VerticalModel(sc, check_stability=False)
    configure_excitation(m, sc, seed)
    return m


def _static_P(m, x):
    X = m.static_equilibrium(x)
    P = np.zeros(4)
    m.forces(X, np.zeros(m.n_dof), x, out_P=P)
    return X, P


def _run_states(sc, positions):
    """Run a scenario and return the state X when the leading wheel reaches each position."""
    m = _model(sc)
    m.reset()
    states, forces = [], []
    for x in positions:
        n = int(round((x - m.x_lead[0]) / (m.speed[0] * m.dt)))
        m.step(n, 0)
        states.append(m.X[0].copy())
        forces.append(m.last[0, m.channels.slice("wheel_rail_force")].copy())
    return m, np.array(states), np.array(forces)


def test_cosine_dip_at_low_speed_follows_the_quasi_static_solution():
    """An 8 m, 5 mm cosine dip at 3 km/h on a rigid track (0.1 Hz, a tenth of the car
    body's bounce): car body, bogies and wheels follow the static equilibrium solved at
    each position within 2 % of the dip depth (each wheel sees the dip at its own place).
    The half vehicle is statically determinate, so the static wheel loads stay P0; the
    dynamic increment comes from the dampers (~ v) and the inertia (~ v^2): with the dampers
    off it grows like v^2 (x4 from 3 to 6 km/h, within 10 %)."""
    depth = 5e-3

    def scenario(kmh, damped=True):
        extra = (
            {}
            if damped
            else {
                "vehicle.secondary_damping_Ns_per_m": 0.0,
                "vehicle.primary_damping_Ns_per_m": 0.0,
            }
        )
        return vtgym.load_scenario(
            "default",
            track="rigid",
            speed_kmh=kmh,
            duration_s=40.0 * 3 / kmh,
            **FLAT,
            **extra,
            excitation={
                "defects": [
                    {"type": "cosine", "position_m": 5.0, "length_m": 8.0, "depth_mm": depth * 1e3}
                ]
            },
        )

    xs = np.linspace(3.0, 33.0, 21)
    m, X_dyn, P_dyn = _run_states(scenario(3.0), xs)
    X_static = np.array([_static_P(m, x)[0] for x in xs])
    lc = m.scenario.vehicle.half_bogie_spacing_m

    # vertical positions of the car body over the bogies, the bogie centres, the wheels
    def heights(X):
        return np.column_stack(
            [X[:, 0] - lc * X[:, 1], X[:, 0] + lc * X[:, 1], X[:, 2], X[:, 4], X[:, 6:10]]
        )

    assert np.ptp(heights(X_static)[:, 0]) > 0.3 * depth  # the car body does go down
    assert np.max(np.abs(heights(X_dyn) - heights(X_static))) < 0.02 * depth
    P0 = m.static_wheel_forces()
    assert np.max(np.abs(P_dyn - P0)) < 1e-3 * P0.mean()
    dP = {}
    for kmh in (3.0, 6.0):
        r = vtgym.simulate(scenario(kmh, damped=False), record_hz="physics")
        dP[kmh] = np.max(np.abs(r.wheel_rail_force - P0))
    assert dP[6.0] / dP[3.0] == pytest.approx(4.0, rel=0.10)


def test_defect_shapes():
    x = np.linspace(-5, 25, 30001)
    R = 0.45

    def z(**kw):
        return defect_elevation(DefectConfig(**kw), x, R)

    h = z(type="harmonic", position_m=0.0, length_m=10.0, wavelength_m=2.5, amplitude_mm=1.5)
    assert h.max() == pytest.approx(1.5e-3, rel=1e-4) and h[x > 10.01].max() == 0.0
    w = z(
        type="weld",
        position_m=10.0,
        length_m=2.0,
        depth_mm=0.3,
        short_length_m=0.1,
        short_depth_mm=0.2,
    )
    assert w.min() == pytest.approx(-0.5e-3, rel=1e-3) and x[np.argmin(w)] == pytest.approx(10.0)
    ramp = z(type="settlement", shape="ramp", position_m=0.0, length_m=10.0, depth_mm=3.0)
    assert ramp[-1] == pytest.approx(-3e-3) and ramp[np.searchsorted(x, 5.0)] == pytest.approx(
        -1.5e-3, rel=1e-3
    )
    dj = z(type="dipped_joint", position_m=10.0, total_angle_rad=0.01, half_length_m=2.0)
    assert dj.min() == pytest.approx(-0.01 / 2 * 2.0)
    up = z(type="step", position_m=10.0, height_mm=2.0)
    # the wheel centre starts rising sqrt(2 R h) before the corner
    assert x[np.argmax(up > 0)] == pytest.approx(10.0 - math.sqrt(2 * R * 2e-3), abs=2e-3)


def test_profiles_and_defects_add_up(tmp_path):
    exc = vtgym.load_scenario(
        "default",
        **{
            "excitation.defects": [
                {"type": "cosine", "position_m": 50.0, "length_m": 4.0, "depth_mm": 1.0}
            ]
        },
    ).excitation
    x = np.linspace(-30, 200, 23001)
    measured = (np.array([0.0, 100.0, 200.0]), np.array([0.0, 1e-3, 0.0]))
    total = build_profile(exc, x, 0.45, measured, seed=3)
    random_only = build_profile(
        exc.__class__(spectrum="china_hsr", spectrum_band_m=(2, 200)), x, 0.45, None, seed=3
    )
    meas_only = build_profile(exc.__class__(), x, 0.45, measured)
    dip = defect_elevation(exc.defects[0], x, 0.45)
    assert np.allclose(total, random_only + meas_only + dip, atol=1e-15)
    assert np.all(total[x < 0] == 0.0)  # flat before the start (ramped in)


def test_wheel_flat_impacts_repeat_every_revolution():
    """A new 50 mm flat on wheel 1 at 100 km/h: an impact every 2 pi R / v, wherever the
    wheel is. The rear bogie's wheels feel nothing; wheel 2, 2.4 m behind on the same rail,
    feels the rail's vibration (about a quarter of the impact: the same in a model with 3x
    the rail modes at a fifth of the step, so it is the rail's, not the truncation's)."""
    R = 0.4575
    assert wheel_flat_depth(0.05, R) == pytest.approx(0.05**2 / (8 * R), rel=0.01)  # 0.68 mm
    v = 100 / 3.6
    r = vtgym.simulate(
        "default",
        duration=0.8,
        speed_kmh=100.0,
        overrides={
            **FLAT,
            "excitation.defects": [
                {"type": "wheel_flat", "wheel": 1, "length_m": 0.05, "first_impact_m": 3.0}
            ],
        },
        record_hz="physics",
    )
    P0 = r.static_wheel_force.mean()
    P = r.wheel_rail_force
    hit = P[:, 0] > 1.5 * P0
    rising = np.nonzero(hit[1:] & ~hit[:-1])[0] + 1
    starts = [rising[0]]
    for i in rising[1:]:  # the wheel may bounce once after landing: one impact per 20 ms
        if r.t[i] - r.t[starts[-1]] > 0.02:
            starts.append(i)
    starts = np.array(starts)
    assert len(starts) >= 6
    period = np.diff(r.t[starts])
    assert np.allclose(period, 2 * math.pi * R / v, rtol=0.01)
    # impacts where the flat's middle meets the rail: 3.025 m + k 2 pi R of running
    phase = (r.x_lead[starts] - 3.025) % (2 * math.pi * R)
    assert np.all(np.minimum(phase, 2 * math.pi * R - phase) < 0.03)
    # (the rear bogie sees +10 % in the ring against +1.5 % on a long fixed track and +3 %
    # in a ring with 3x the modes: an impact's high-frequency content, beyond the modes
    # kept, leaks round the ring's global modes; 2 % of the impact increment)
    assert P[:, 2:].max() < 1.15 * P0
    assert P[:, 1].max() - P0 < 0.5 * (P[:, 0].max() - P0)
    assert (P[:, 0] == 0).any()  # the wheel drops into the flat and unloads first


def _deflection_over(sc, x_support):
    m = _model(sc)
    X, P = _static_P(m, x_support)
    return m.rail_deflection_under_wheels(X, x_support, P)[0]


SUPPORT_X = 30.3  # sleeper 50 sits at (50 + 1/2) * 0.6 m


def test_hanging_sleeper_raises_the_rail_deflection_above_it():
    """Statically: with the gap open, a hanging sleeper carries nothing, the same as a
    missing fastener there (two different mechanisms in the kernel); with a tiny gap the
    ballast takes over again. Dynamically: the rail deflects more over it."""

    def sc(defects):
        return vtgym.load_scenario("default", **FLAT, **{"excitation.support_defects": defects})

    intact = _deflection_over(sc([]), SUPPORT_X)
    hanging = _deflection_over(
        sc([{"type": "hanging_sleeper", "position_m": 30.0, "gap_mm": 2.0}]), SUPPORT_X
    )
    failed = _deflection_over(sc([{"type": "failed_fastener", "position_m": 30.0}]), SUPPORT_X)
    tiny_gap = _deflection_over(
        sc([{"type": "hanging_sleeper", "position_m": 30.0, "gap_mm": 0.01}]), SUPPORT_X
    )
    assert hanging > 1.15 * intact
    assert hanging == pytest.approx(failed, rel=1e-6)
    assert intact < tiny_gap < intact + 0.02e-3
    run = vtgym.simulate(
        sc([{"type": "hanging_sleeper", "position_m": 30.0, "gap_mm": 2.0}]),
        duration=1.0,
        speed_kmh=120.0,
        record_hz="physics",
    )
    ref = vtgym.simulate(sc([]), duration=1.0, speed_kmh=120.0, record_hz="physics")
    near = np.abs(run.x_lead - SUPPORT_X) < 0.3
    assert run.rail_disp[near, 0].min() < ref.rail_disp[near, 0].min() - 0.1e-3


def test_stiffness_transition_against_the_winkler_beam():
    """Static deflection far into the stiff side of a x4 foundation transition, relative to
    the soft side, as Hetenyi's w ~ k^(-3/4) predicts from the series seat stiffness
    (within 6 %: the ballast shear and the discrete supports)."""
    sc = vtgym.load_scenario(
        "default",
        **FLAT,
        **{
            "excitation.support_defects": [
                {
                    "type": "transition",
                    "position_m": 40.0,
                    "length_m": 10.0,
                    "foundation_factor": 4.0,
                }
            ]
        },
    )
    soft = _deflection_over(sc, 30.3)
    stiff = _deflection_over(sc, 80.1)
    t = sc.track

    def seat(f):
        return 1 / (
            1 / t.pad_stiffness_N_per_m
            + 1 / (f * t.ballast_stiffness_N_per_m)
            + 1 / (f * t.subgrade_stiffness_N_per_m)
        )

    predicted = (seat(1.0) / seat(4.0)) ** 0.75
    assert stiff / soft == pytest.approx(predicted, rel=0.06)


def test_support_and_flat_defects_are_validated():
    with pytest.raises(ConfigError, match="gap_mm is required"):
        vtgym.load_scenario(
            "default",
            **{"excitation.support_defects": [{"type": "hanging_sleeper", "position_m": 3.0}]},
        )
    with pytest.raises(ConfigError, match="wheel = 5"):
        vtgym.load_scenario(
            "default",
            **{
                "excitation.defects": [
                    {"type": "wheel_flat", "wheel": 5, "length_m": 0.05, "first_impact_m": 0.0}
                ]
            },
        )
    with pytest.raises(ConfigError, match="shape = 'zigzag'"):
        vtgym.load_scenario(
            "default",
            **{
                "excitation.support_defects": [
                    {"type": "transition", "position_m": 3.0, "length_m": 5.0, "shape": "zigzag"}
                ]
            },
        )
    with pytest.raises(ConfigError, match="does not apply to a cosine defect"):
        vtgym.load_scenario(
            "default",
            **{
                "excitation.defects": [
                    {
                        "type": "cosine",
                        "position_m": 3.0,
                        "length_m": 5.0,
                        "depth_mm": 1.0,
                        "wheel": 2,
                    }
                ]
            },
        )
    with pytest.raises(ConfigError, match="spectrum_class"):
        vtgym.load_scenario("default", **{"excitation.spectrum": "fra"})
    with pytest.raises(ConfigError, match="ballasted track only"):
        vtgym.simulate(
            "default",
            duration=0.1,
            overrides={
                "track": "slab",
                "excitation.support_defects": [
                    {"type": "hanging_sleeper", "position_m": 3.0, "gap_mm": 1.0}
                ],
            },
        )


def test_a_profile_shorter_than_the_run_is_refused_unless_extended():
    """A measured profile ending before the grid does names both lengths; with
    ``extend_profile`` its last value is held to the end."""
    from vtgym.config import ExcitationConfig
    from vtgym.excitation import ProfileTooShortError

    x = np.linspace(-30.0, 120.0, 15001)
    measured = (np.array([0.0, 50.0, 80.0]), np.array([0.0, 1e-3, 2e-3]))
    with pytest.raises(ProfileTooShortError, match=r"covers 0\.00 to 80\.00 m.*up to 120\.00 m"):
        build_profile(ExcitationConfig(ramp_length_m=0.0), x, 0.45, measured)
    z = build_profile(ExcitationConfig(ramp_length_m=0.0, extend_profile=True), x, 0.45, measured)
    assert np.all(z[x >= 80.0] == pytest.approx(2e-3))
    # a profile reaching the grid's end (within a grid step) is fine without the flag
    full = (np.array([0.0, 119.995]), np.array([0.0, 1e-3]))
    build_profile(ExcitationConfig(), x, 0.45, full)


def test_extend_profile_is_a_config_override():
    sc = vtgym.load_scenario("default", **{"excitation.extend_profile": True})
    assert sc.excitation.extend_profile is True
    assert vtgym.load_scenario("default").excitation.extend_profile is False


@pytest.mark.parametrize("ramp_m", [0.0, 10.0])
def test_random_profile_is_not_evaluated_behind_the_start_and_is_unchanged(ramp_m):
    """The ramped random profile and rail geometry on a grid that starts behind the start
    (as every model's does) equal the whole grid's harmonic sums times the ramp-in window,
    bit for bit: ahead of the start the sums are a function of absolute position, behind it
    (where the window is 0) they are left out and the result is exactly 0."""
    from vtgym.config import ExcitationConfig
    from vtgym.excitation import (
        RAIL_GEOMETRY_KEYS,
        build_rail_geometry,
        ramp_in,
        random_rail_geometry,
        random_rail_profile,
    )

    exc = ExcitationConfig(spectrum="china_hsr", ramp_length_m=ramp_m,
                           spatial_components=("vertical", "alignment", "cross_level", "gauge"))
    x = -38.0 + 0.01 * np.arange(9000)  # 38 m behind the start, 52 m ahead
    ramp = ramp_in(x, ramp_m)
    xr, zr = random_rail_profile(exc, float(x[0]), float(x[-1]), 7)
    np.testing.assert_array_equal(build_profile(exc, x, 0.45, seed=7),
                                  np.interp(x, xr, zr) * ramp)
    whole = random_rail_geometry(exc, x, 7)
    got = build_rail_geometry(exc, x, 0.45, 7)
    for k in RAIL_GEOMETRY_KEYS:
        np.testing.assert_array_equal(got[k], 0.0 + whole[k] * ramp)
    assert np.all(got["left_vertical_m"][x < 0] == 0.0) and np.any(got["gauge_m"] != 0.0)
    behind = x[x <= 0] if ramp_m > 0 else x[x < 0]  # nothing behind it at all: all zero
    assert np.all(build_profile(exc, behind, 0.45, seed=7) == 0.0)
