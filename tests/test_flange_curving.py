"""Steady curving in flange contact on the elastic track (issue 33).

The creep forces had been computed without the rail's own velocity: circulatory on the
rail (they depend on the normal load and on the rail's roll, and nothing damped the rail
through them), and in flange contact the inner rail's highest torsion mode (680 Hz) grew
at +1.8 1/s (linearised at the state of the 250 km/h run on R 2000 m / 100 mm: the
physics, not the step). With the rail's velocity in, creep damps the rail's point mass at
a flange at ~1.2e4 1/s, beyond Zhai's explicit step (lambda dt = 1.2); the contacts'
tangential flexibility (a first-order creep relaxation, kernels._relax_creep, its length
~ the patch's semi-axis) bounds what the step sees, so the run is stepped without ringing:
the tests run the issue's case to its end, converge in dt at a_u = 2 for four creep laws,
find no growing mode of the physics and a step map of radius 1 at the flange state, and
check the divergence diagnosis.
"""

from __future__ import annotations

import numpy as np
import pytest

import vtgym
from vtgym import load_scenario
from vtgym.curves import cant_angle_at, curvature_at, track_plane_lateral_acceleration
from vtgym.physics import make_model


def curve_case(speed_kmh=250.0, track="ballasted", law="she", circular_m=800.0, **extra):
    over = {"model": "spatial", "track": track, "excitation.spectrum": None,
            "excitation.defects": [], "speed_kmh": speed_kmh, "contact.creep_law": law,
            "curve.radius_m": 2000.0, "curve.cant_mm": 100.0, "curve.start_m": 20.0,
            "curve.transition_in_m": 100.0, "curve.circular_m": circular_m,
            "curve.transition_out_m": 100.0}
    over.update(extra)
    return load_scenario("curve").replace(**over)


def steady_figures(cfg, r, last_s):
    """(balance error, wheel loads' step-rate content / std, first difference / std,
    mean P, mean Q, std P, std Q) over the last ``last_s`` of a run."""
    sel = r.t > r.t[-1] - last_s
    P = r.wheel_rail_force[sel].reshape(sel.sum(), -1)
    Q = r.lateral_wheel_rail_force[sel].reshape(sel.sum(), -1)
    v = cfg.speed_kmh / 3.6
    x = np.array([r.x_lead[sel][-1]])
    a_u = float(track_plane_lateral_acceleration(v, float(curvature_at(cfg.curve, x)[0]),
                                                 float(cant_angle_at(cfg.curve, x)[0])))
    vc = cfg.vehicle
    mass = vc.carbody_mass_kg + 2 * vc.bogie_mass_kg + 4 * vc.wheelset_mass_kg
    H = r.axle_lateral_force[sel].sum(axis=1)
    balance = (H.mean() + mass * a_u) / (mass * abs(a_u))
    std = P.std(axis=0)
    d1 = np.sqrt(np.mean(np.diff(P, axis=0) ** 2, axis=0))
    d2 = np.sqrt(np.mean(np.diff(P, 2, axis=0) ** 2, axis=0)) / 4.0
    return (balance, float(np.max(d2 / std)), float(np.max(d1 / std)), P.mean(axis=0),
            Q.mean(axis=0), std, Q.std(axis=0))




@pytest.mark.slow
@pytest.mark.parametrize("track", ["ballasted", "slab"])
def test_the_issue_case_runs_to_its_end_and_balances(track):
    """The issue's 250 km/h case (a_u 1.76 m/s^2, flange contact at -10 mm): it diverged
    at 8.35 s (ballasted) and 9.45 s (slab); now it runs its 12 s, the lateral forces on
    the circle add up to M a_u within 1 % and the wheel loads hold no step-rate content
    (second difference / 4 below 2 % of their standard deviation)."""
    cfg = curve_case(track=track)
    r = vtgym.simulate(cfg, duration=12.0, seed=1, record_hz="physics")
    assert r.t[-1] == pytest.approx(12.0, abs=2e-4)
    # the circle from ~2.2 s (the trailing wheelset on it) to 12 s; the last 6 s
    balance, d2, d1, *_ = steady_figures(cfg, r, 6.0)
    assert abs(balance) < 0.01
    assert d2 < 0.02
    # the first difference holds the sleeper passing (69 m/s / 0.6 m: 2 pi f dt = 7 %
    # of its amplitude) as well: bounded, not the old 43 % chatter
    assert d1 < 0.1


def test_the_linear_law_is_refused_a_step_that_rings_in_flange_curving():
    """The unsaturated linear law on ballasted track in a curve at the default 1e-4 s
    rings at 1/(2 dt) in flange contact, which the static check cannot see: refused
    before the run, naming numerics.dt_s, its range and the way out; accepted at 8e-5 s,
    on slab track and with a saturating law."""
    from vtgym.physics.base import UnstableTimeStepError

    with pytest.raises(UnstableTimeStepError,
                       match=r"numerics.dt_s = 0.0001 s .*linear creep law.*"
                             r"0 < dt_s <= 8e-05 s.*saturating"):
        make_model(curve_case(law="linear"), n_envs=1, distance_m=10.0)
    for cfg in (curve_case(law="linear", **{"numerics.dt_s": 8e-5}),
                curve_case(law="linear", track="slab"), curve_case(law="she")):
        make_model(cfg, n_envs=1, distance_m=10.0)  # no refusal


@pytest.mark.slow
@pytest.mark.parametrize("law, dt", [("she", 1e-4), ("linear", 5e-5), ("fastsim", 1e-4),
                                     ("polach", 1e-4)])
def test_dt_and_half_dt_agree_in_flange_contact(law, dt):
    """At a_u = 2 m/s^2 (262 km/h on R 2000 m / 100 mm, ballasted): dt and dt/2 agree
    within 1 % on the wheels' mean loads and lateral forces and within 5 % on their
    standard deviations over the last 2 s. The unsaturated linear law at 5e-5 s: at the
    default 1e-4 s its tread contacts' relaxed creep forces ring at 1/(2 dt) in flange
    curving (step map at 3.0 s of the 207 km/h case: radius 1.058 at 5 kHz; issue 33)."""
    out = []
    for step in (dt, dt / 2):
        cfg = curve_case(speed_kmh=262.3, law=law, circular_m=400.0,
                         **{"numerics.dt_s": step})
        r = vtgym.simulate(cfg, duration=5.5, seed=1, record_hz="physics")
        out.append(steady_figures(cfg, r, 2.0))
    a, b = out
    scale = np.abs(a[3]).max()
    assert np.abs(a[3] - b[3]).max() < 0.01 * scale
    assert np.abs(a[4] - b[4]).max() < 0.01 * scale
    sd = max(np.abs(a[5]).max(), np.abs(a[6]).max())
    assert np.abs(a[5] - b[5]).max() < 0.05 * sd
    assert np.abs(a[6] - b[6]).max() < 0.05 * sd
    assert a[1] < 0.02 and b[1] < 0.02


@pytest.mark.slow
def test_no_track_mode_grows_at_the_flange_contact_state():
    """Linearised at the state 5 s into the issue's run (flange contact on the outer rail,
    wheelsets at ~-10 mm), no oscillatory mode of the coupled system has a positive real
    part (was: the inner rail's torsion mode at 680 Hz, +1.78 1/s, and its lateral mode at
    582 Hz, +0.61 1/s: circulatory creep forces on an undamped rail; now 582 Hz at -10.6
    1/s), and the compiled step linearised there (its 3,193 states) has no eigenvalue that
    rings or grows: the creep damping of the rail, ~1.2e4 1/s at the flange (lambda dt =
    1.2 for steady creep forces), acts through the contact's relaxation."""
    cfg = curve_case()
    m = make_model(cfg, n_envs=1, distance_m=cfg.speed_m_per_s * 6.0)
    m.set_excitation(cfg, 1, None, random=False)
    m.reset()
    m.step(50000)
    assert np.all(m.last[0, m.channels.slice("wheelset_lateral_disp")] < -0.008)  # flange
    info = m.state_stability(m.X[0].copy(), m.V[0].copy(), float(m.x_lead[0]))
    assert info["physical"]["growth_1_per_s"] < 0.0, info
    # the step itself, relaxed creep forces included (measured: radius 1.0000217, a slow
    # real drift of the spins at +0.22 1/s; no vibration above 20 Hz grows)
    step = m.step_map_stability(0)
    assert step["oscillatory"]["radius"] < 1.0, step
    assert step["growth_1_per_s"] < 5.0, step  # at most a slow drift
    assert step["n_creep_states"] > 0


def test_a_step_beyond_the_limit_is_blamed_on_the_step_from_the_start():
    """A spatial run at dt 1.25e-4 s (limit 1.10e-4 s; the check switched off) is
    non-finite after its pre-roll already: the error says so, names the first DOFs and
    the step (was: 'state became non-finite at t = 0.05 s; check numerics.dt_s ... and the
    excitation')."""
    cfg = load_scenario("spatial").replace(**{"numerics.dt_s": 1.25e-4})
    model = make_model(cfg, n_envs=1, distance_m=cfg.speed_m_per_s * 1.0,
                       check_stability=False)
    with pytest.raises(vtgym.SimulationDivergedError) as err:
        vtgym.simulate(cfg, duration=1.0, seed=0, model=model, record_hz="physics")
    info = err.value.diagnosis
    assert info["cause"] == "start" and info["n_nonfinite"] > 0
    msg = str(err.value)
    assert "pre-roll" in msg and "numerics.dt_s = 0.000125 s" in msg
    assert info["nonfinite"][0] in msg


def test_a_wheelset_thrown_off_its_table_is_named_with_its_wheels():
    """Replayed from a state whose leading wheelset moves at 3 m/s laterally, the
    divergence is found step by step: the wheelset's lateral DOF first, the wheels that
    left the contact table, the physics (not the step) blamed."""
    from vtgym.simulation import diagnose_divergence, divergence_message

    cfg = load_scenario("spatial").replace(**{"excitation.spectrum": None})
    model = make_model(cfg, n_envs=1, distance_m=cfg.speed_m_per_s * 1.0)
    model.set_excitation(cfg, 0, None, random=False)
    model.reset()
    snap = model.get_state(0)
    j = model.dof_names.index("wheelset1_y")
    snap["V"][j] = 3.0
    info = diagnose_divergence(model, snap, 200)
    assert info["cause"] == "contact"
    assert "wheelset1_y" in info["nonfinite"]
    assert set(info["wheels_off_table"]) & {"1L", "1R"}
    msg = divergence_message(model, info, info["t"])
    assert "left the contact table" in msg and "not the step" in msg
    assert 0.0 < info["t"] < 0.02


@pytest.mark.slow
def test_no_track_mode_grows_in_the_hunting_analysis():
    """The same flutter at the centred running state: S1002 at gauge 1432 mm on ballasted
    track (the issue's 'linear critical none: unstable already at 150 km/h') had the rails'
    680 Hz torsion modes at +0.248 and +0.158 1/s at 200 km/h; with the rail's velocity in
    the creepages every track mode is damped and the least damped modes are the vehicle's."""
    from vtgym.hunting import _build_model, hunting_scenario, linear_modes

    cfg = hunting_scenario("hunting", {"track": "ballasted",
                                       "track.spatial.track_gauge_m": 1.432})
    modes = linear_modes(_build_model(cfg), 200.0)
    track = [md for md in modes if md.kind == "track"]
    assert track and max(md.eigenvalue.real for md in track) < 0.0
    assert modes[0].kind != "track"


def test_creep_relaxation_follows_the_first_order_law_with_mindlins_length():
    """The contact's relaxed creep forces against the analytic solution of
    tau dF/dt + F = F_ss for F_ss held over a step: F = F_ss (1 - exp(-V dt / L)) from
    rest, L = C_ii a (2 - nu) / 8 for a circle of radius a (Mindlin's tangential
    stiffness 8 G a / (2 - nu) against Kalker's creep coefficient G a^2 C_ii; Kalker's
    published C11 = 4.12, C22 = 3.67 at a/b = 1, nu = 0.25: L_x = 0.90 a, L_y = 0.80 a),
    and held to Coulomb's mu N where a falling load would leave it above."""
    from vtgym.contact.creep import KALKER_TABLE
    from vtgym.physics.spatial.kernels import _relax_creep

    a, nu, v, dt = 4e-3, 0.25, 70.0, 1e-4
    lx, ly = 4.12 * a * (2 - nu) / 8, 3.67 * a * (2 - nu) / 8
    steady = np.array([-3.0e3, 2.0e3, 5.0])
    cf = steady.copy()
    _relax_creep(cf, np.zeros(3), dt, v, a, a, nu, KALKER_TABLE, 0.3, 1e5)
    expected = steady * (1 - np.exp(-v * dt / np.array([lx, ly, ly])))
    np.testing.assert_allclose(cf, expected, rtol=1e-3)
    # from a force above the friction limit the relaxed one is held to mu N
    cf = np.array([0.0, 100.0, 0.0])  # a short step: the force has barely relaxed
    _relax_creep(cf, np.array([0.0, 5.0e4, 0.0]), 1e-6, v, a, a, nu, KALKER_TABLE, 0.3, 1e5)
    assert np.hypot(cf[0], cf[1]) == pytest.approx(0.3 * 1e5)
