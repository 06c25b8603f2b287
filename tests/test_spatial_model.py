"""The spatial model (rigid track): vehicle kinematics, creep signs, the kinematic wavelength,
vertical dynamics against the vertical model, quasi-static curving against equilibrium."""

import math

import numpy as np
import pytest

import vtgym
from vtgym.config import SpatialVehicleConfig, load_scenario
from vtgym.curves import track_plane_lateral_acceleration
from vtgym.physics import make_model
from vtgym.physics.spatial.vehicle import (
    N_VEHICLE_DOF,
    ROLL,
    WHEELSET1,
    YAW,
    Y,
    Z,
    assemble_vehicle,
    dof,
)

FLAT = {"excitation.spectrum": None}


def _model(overrides=None, duration=1.0, **kw):
    cfg = load_scenario("spatial_rigid", duration_s=duration, **(overrides or {}))
    m = make_model(cfg, **kw)
    m.set_excitation(cfg, seed=3)
    return cfg, m


def test_vehicle_kinematics_rigid_body_motions_strain_nothing():
    """Every element row of G is a relative displacement: the whole vehicle moving as one
    rigid body (lateral, vertical, roll about any axis, yaw) and the wheelsets' spins strain
    no element; pitch does (there is no longitudinal DOF at constant speed)."""
    v = vtgym.load_vehicle("hs_passenger")
    a = assemble_vehicle(v, 9.81)
    assert np.allclose(a.K, a.K.T, atol=1e-6 * np.abs(a.K).max())
    w = np.linalg.eigvalsh(a.K)
    assert w.min() > -1e-6 * w.max()
    # rigid motions: heights of the body CGs enter roll, positions yaw
    q = np.zeros((4, N_VEHICLE_DOF))
    for b in range(7):
        q[0, dof(b, Y)] = 1.0
        q[1, dof(b, Z)] = 1.0
        q[2, dof(b, ROLL)] = 1.0
        q[2, dof(b, Y)] = a.body_z[b]  # roll about the rail-top line: y = -phi * (-h) ...
        q[3, dof(b, YAW)] = 1.0
        q[3, dof(b, Y)] = a.body_x[b]
    assert np.abs(a.G @ q.T).max() < 1e-12
    assert np.sum(w < 1e-6 * w.max()) == 8  # 4 rigid motions + 4 wheelset spins


def test_centred_wheelset_on_perfect_track_has_no_creep_and_stays_centred():
    """No irregularity, tangent track: the wheelsets stay centred, every wheel rolls at its
    rolling radius (no longitudinal slip: the open peer's spin-sign trap gives 100 %), the
    lateral forces of the two wheels cancel (H = 0)."""
    cfg, m = _model(FLAT, duration=0.5)
    m.reset()
    rec = m.step(5000, 10)[0]
    L = m.channels
    assert np.abs(L.extract(rec, "wheelset_lateral_disp")).max() < 1e-7
    assert np.abs(L.extract(rec, "axle_lateral_force")).max() < 1.0
    P = L.extract(rec, "wheel_rail_force")
    assert np.allclose(P, m.assembly.wheel_load_N, rtol=1e-4)
    # no slip: each wheel spins at V / r at its contact's rolling radius (centred: slightly
    # off the nominal r0, since LMA touches 6 mm from the taping line), not at V / r0
    st = m.wheelset_geometry.solve(0.0)
    r_contact = st.main("right").rolling_radius_m
    v = cfg.speed_m_per_s
    spin_rate = m.V[0, [dof(WHEELSET1 + i, 3) for i in range(4)]]  # perturbation about +y
    assert np.allclose(-spin_rate, v / r_contact - v / cfg.vehicle.wheel_radius_m, rtol=1e-3)


def test_creep_forces_have_the_right_signs():
    """From the static centred state: a lateral velocity is opposed; a yaw angle (nose to
    the right) rolling forward pushes the wheelset to the right; a lateral shift to the
    right of a conical-type profile yaws the wheelset back to the left (steering)."""
    cfg, m = _model(FLAT)
    X0 = m.static_equilibrium(0.0)
    zero = np.zeros(m.n_dof)
    F0 = m.forces(X0, zero, 0.0)
    w = WHEELSET1
    V = zero.copy()
    V[dof(w, Y)] = 0.01
    assert m.forces(X0, V, 0.0)[dof(w, Y)] - F0[dof(w, Y)] < -100.0
    X = X0.copy()
    X[dof(w, YAW)] = 1e-4
    assert m.forces(X, zero, 0.0)[dof(w, Y)] - F0[dof(w, Y)] > 100.0
    # shifted 2 mm right with the rigid-contact roll and rise of that shift (both wheels
    # loaded alike): the larger right rolling radius steers the wheelset back (yaw left)
    st = m.wheelset_geometry.solve(2e-3)
    X = X0.copy()
    X[dof(w, Y)] = 2e-3
    X[dof(w, ROLL)] = st.roll_rad
    X[dof(w, Z)] -= st.rise_m
    assert st.delta_r_m > 0
    assert m.forces(X, zero, 0.0)[dof(w, YAW)] - F0[dof(w, YAW)] < -10.0


def test_free_wheelset_on_conical_wheels_follows_the_klingel_wavelength():
    """Conical wheels (tan gamma = 0.05) on the 60N head (1:40), wheelsets nearly free
    (primary lateral and longitudinal springs 1 kN/m, no yaw damper), 36 km/h: a 1 mm lateral
    offset oscillates with Klingel's kinematic wavelength 2 pi sqrt(r0 e / lambda_e), with
    the pair's equivalent conicity lambda_e (0.0523: the rigid wheelset's roll adds 4.5 %
    to tan gamma) and contact half-spacing e from vtgym.contact. The model is 1.6 % longer:
    the wheelset's roll rate r0 dphi/dy (dphi/dy = -0.069 rad/m here) enters the lateral
    creepage, which Klingel's planar derivation leaves out; it is speed independent."""
    from vtgym.contact import wheelset_conicity

    over = dict(FLAT, speed_kmh=36.0, **{
        "vehicle.spatial.wheel_profile": "cone:0.05",
        "vehicle.spatial.primary_lateral_stiffness_N_per_m": 1e3,
        "vehicle.spatial.primary_longitudinal_stiffness_N_per_m": 1e3,
        "vehicle.spatial.yaw_damper_damping_Ns_per_m": 0.0})
    cfg, m = _model(over, duration=6.0, check_stability=False)
    m.reset()
    m.X[0, dof(WHEELSET1, Y)] += 1e-3
    rec = m.step(60000, 10)[0]
    x = m.channels.extract(rec, "x_lead")
    y = m.channels.extract(rec, "wheelset_lateral_disp")[:, 0]
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    xc = x[up] - y[up] * (x[up + 1] - x[up]) / (y[up + 1] - y[up])
    assert len(xc) >= 2
    wavelength = np.mean(np.diff(xc))
    conicity, e, klingel = wheelset_conicity(m.wheelset_geometry, 1e-3)
    assert conicity == pytest.approx(0.0523, abs=5e-4)
    assert klingel == pytest.approx(2 * math.pi * math.sqrt(cfg.vehicle.wheel_radius_m * e
                                                            / conicity), rel=1e-6)
    assert wavelength == pytest.approx(klingel, rel=0.02)
    # the amplitude is kept: a kinematic oscillation, neither damped nor growing
    assert np.abs(y[-len(y) // 4:]).max() == pytest.approx(1e-3, rel=0.05)


@pytest.mark.parametrize("track", ["rigid", "ballasted", "slab"])
def test_vertical_dynamics_match_the_vertical_model(track):
    """Identical left/right vertical profiles, no lateral input, tangent track: the wheel
    loads and the car-body vertical acceleration agree with the vertical model within 3 %
    (RMS of the dynamic part, and peaks) on rigid, ballasted and slab track -- the contact
    laws differ (Hertz from the profiles' curvatures vs Zhai's empirical G), and the spatial
    track couples both rails through the sleepers or slabs."""
    over = {"excitation.spatial_components": ["vertical"], "duration_s": 3.0, "track": track}
    cfg = load_scenario("spatial_rigid", **over)
    sp = vtgym.simulate(cfg, seed=5, record_hz="physics")
    vcfg = cfg.replace(model="vertical")
    vert = vtgym.simulate(vcfg, seed=5, record_hz="physics")
    skip = len(sp.t) // 6
    a_sp, a_v = sp.carbody_acc[skip:], vert.carbody_acc[skip:]
    assert np.sqrt(np.mean(a_sp**2)) == pytest.approx(np.sqrt(np.mean(a_v**2)), rel=0.03)
    P_sp = sp.wheel_rail_force[skip:].mean(axis=2)  # (n, 4): the two wheels' mean
    P_v = vert.wheel_rail_force[skip:]
    d_sp, d_v = P_sp - P_sp.mean(axis=0), P_v - P_v.mean(axis=0)
    assert np.sqrt(np.mean(d_sp**2)) == pytest.approx(np.sqrt(np.mean(d_v**2)), rel=0.03)
    assert np.abs(P_sp).max() == pytest.approx(np.abs(P_v).max(), rel=0.03)


@pytest.mark.parametrize("speed_kmh", [250.0, 322.2, 350.0])
def test_quasi_static_curving_balances_the_unbalanced_centrifugal_force(speed_kmh):
    """On the circular part of a curve with cant, the lateral wheel-rail forces of all
    wheels add up to the vehicle's mass times the unbalanced lateral acceleration in the
    track plane, a_u = v^2 kappa cos(theta) - g sin(theta); at the equilibrium speed
    (322.2 km/h for R 7000 m, 175 mm) they add up to zero."""
    base = load_scenario("curve", track="rigid", model="spatial", speed_kmh=speed_kmh,
                         **{"excitation.spectrum": None, "excitation.defects": []})
    c = base.curve
    v = speed_kmh / 3.6
    # start the run 60 m before the circle, run 3 s into it
    start = c.start_m + c.transition_in_m - 60.0
    cfg = base.replace(**{"curve.start_m": c.start_m - start, "duration_s": 3.0})
    r = vtgym.simulate(cfg, seed=0, record_hz="physics")
    H = r.axle_lateral_force.sum(axis=1)  # on the rails
    x = r.x_lead
    circle = (x > 60.0 + 2 * cfg.vehicle.half_bogie_spacing_m + 40.0)
    assert circle.sum() > 100
    from vtgym.curves import cant_angle_at, curvature_at

    kappa = float(curvature_at(cfg.curve, np.array([x[circle][-1]]))[0])
    theta = float(cant_angle_at(cfg.curve, np.array([x[circle][-1]]))[0])
    a_u = float(track_plane_lateral_acceleration(v, kappa, theta))
    v_cfg = cfg.vehicle
    mass = v_cfg.carbody_mass_kg + 2 * v_cfg.bogie_mass_kg + 4 * v_cfg.wheelset_mass_kg
    expected = -mass * a_u  # the wheels push the rails outward when a_u > 0
    got = float(np.mean(H[circle][-len(H) // 3:]))  # the last second: car-body sway averaged out
    # measured here: 250 km/h 20.74 vs 20.99 kN, 322.2 km/h 0.43 vs 0.36 kN, 350 km/h
    # -8.85 vs -8.96 kN (the car body's residual sway: +-0.4 kN)
    assert got == pytest.approx(expected, abs=150.0 + 0.03 * abs(expected))


def test_spatial_parameters_are_required_and_named():
    with pytest.raises(vtgym.ConfigError, match="spatial"):
        make_model(load_scenario("spatial_rigid", vehicle="freight_loaded"))
    with pytest.raises(vtgym.ConfigError, match="track_window"):
        make_model(load_scenario("spatial_rigid", track="ballasted",
                                 **{"numerics.track_window": "fixed"}))


def test_schema_roundtrip_keeps_the_spatial_section():
    cfg = load_scenario("spatial_rigid")
    assert isinstance(cfg.vehicle.spatial, SpatialVehicleConfig)
    assert cfg.replace(speed_kmh=200).vehicle.spatial == cfg.vehicle.spatial


def test_an_unstable_time_step_is_refused_on_the_elastic_track():
    """The explicit step's limit is checked on the assembled spatial model (every mode's
    damping included) as for the vertical one: about 1.1e-4 s on ballasted track."""
    with pytest.raises(vtgym.UnstableTimeStepError, match="numerics.dt_s"):
        make_model(load_scenario("spatial_rigid", track="ballasted",
                                 **{"numerics.dt_s": 2.5e-4}))


def test_tracking_window_length_does_not_change_the_forces():
    """A 20 m and a 40 m clearance ring give the same dynamic wheel loads and lateral forces
    (within 2 % of their RMS): the window is long enough."""
    out = []
    for clearance in (20.0, 40.0):
        cfg = load_scenario("spatial_rigid", track="ballasted", duration_s=1.0,
                            **{"numerics.window_clearance_m": clearance})
        r = vtgym.simulate(cfg, seed=2, record_hz="physics")
        out.append((r.wheel_rail_force, r.lateral_wheel_rail_force))
    (p1, q1), (p2, q2) = out
    d1, d2 = p1 - p1.mean(axis=0), p2 - p2.mean(axis=0)
    assert np.sqrt(np.mean((d1 - d2) ** 2)) < 0.02 * np.sqrt(np.mean(d1**2))
    assert np.sqrt(np.mean((q1 - q2) ** 2)) < 0.02 * np.sqrt(np.mean(q1**2))


def test_yaw_damper_with_series_stiffness_is_a_maxwell_element():
    """With a series stiffness the yaw damper's force lags its stroke rate: under a steady
    yaw rate of a bogie the force relaxes to the damper law's value with time constant
    c / k_s (the explicit update against the exact exponential)."""
    from vtgym.physics.spatial import kernels as K

    cfg, m = _model(FLAT)
    veh = m._vehicle
    ks, c = veh.params[K.P_YAW_KS], veh.params[K.P_YAW_C]
    assert ks > 0 and c > 0  # hs_passenger: a series stiffness is given
    V = np.zeros(m.n_dof)
    V[dof(1, YAW)] = 1e-3  # front bogie yawing at 1 mrad/s
    row = veh.yaw_damper_rows[1]
    v_e = float(row @ V[:N_VEHICLE_DOF])
    f = np.zeros(4)
    dt = 1e-4
    tau = c / ks
    n = int(round(tau / dt))
    for _ in range(n):
        K.update_yaw_dampers(V, veh, f, dt, np.zeros(N_VEHICLE_DOF))  # tangent: no frames
    f_law = float(K._yaw_damper_law(v_e, c, veh.params[K.P_YAW_FSAT]))
    # linear range here (|f| well below saturation): f(tau) = f_law (1 - e^-1)
    assert abs(f_law) < 0.2 * veh.params[K.P_YAW_FSAT]
    assert f[1] == pytest.approx(f_law * (1 - math.exp(-1.0)), rel=5e-3)  # 0.2 % here


def test_wheel_flats_are_refused_by_name_on_the_spatial_model():
    flat = [{"type": "wheel_flat", "wheel": 1, "length_m": 0.05, "first_impact_m": 5.0}]
    cfg = load_scenario("spatial", duration_s=0.5, **{"excitation.defects": flat})
    m = make_model(cfg, check_stability=False)
    with pytest.raises(vtgym.ConfigError, match="wheel_flat"):
        m.set_excitation(cfg, seed=0)


@pytest.mark.parametrize("defect", [
    {"type": "stiffness_zone", "position_m": 0.0, "length_m": 30.0, "pad_factor": 0.25,
     "foundation_factor": 0.5},
    {"type": "hanging_sleeper", "position_m": 0.3, "gap_mm": 1.0},
])
def test_support_defects_deflect_the_rails_as_in_the_vertical_model(defect):
    """Symmetric vertical loading of both rails: the static rail deflection under the wheels
    over a support defect (a soft zone; a hanging sleeper under the leading wheelset) equals
    the vertical model's (its vertical family is the vertical track) within 2 %."""
    over = {"excitation.spectrum": None, "excitation.support_defects": [defect]}
    out = {}
    for model in ("spatial", "vertical"):
        cfg = load_scenario("spatial", model=model, duration_s=0.1, **over)
        m = make_model(cfg, check_stability=False)
        m.set_excitation(cfg, seed=0)
        X = m.static_equilibrium(0.0)
        m.forces(X, np.zeros(m.n_dof), 0.0)
        if model == "spatial":
            out[model] = m._rail_state[:, :, 9].mean(axis=1)  # elastic, down +
        else:
            P = m.static_wheel_forces(0.0)
            out[model] = m.rail_deflection_under_wheels(X, 0.0, P)
    intact = load_scenario("spatial", duration_s=0.1, **{"excitation.spectrum": None})
    m0 = make_model(intact, check_stability=False)
    m0.set_excitation(intact, seed=0)
    X0 = m0.static_equilibrium(0.0)
    m0.forces(X0, np.zeros(m0.n_dof), 0.0)
    w_intact = m0._rail_state[:, :, 9].mean(axis=1)
    assert out["spatial"][0] > 1.05 * w_intact[0]  # the defect softens the support
    assert out["spatial"] == pytest.approx(out["vertical"], rel=0.02)


@pytest.mark.parametrize("dt", [1e-4, 5e-5])
def test_energy_is_conserved_without_damping_and_creep(dt):
    """Rigid track, no irregularity, every damper off and frictionless contact: after a
    car-body bounce and roll perturbation, kinetic + suspension + gravity + Hertz energy
    stays within 2e-3 of the perturbation's energy (measured 3e-4) on conical wheels. On the
    measured LMA profile the table's bilinear gap is not exactly the potential of the
    interpolated contact normal: 2.6 % at both steps (a table resolution effect, noted)."""
    WHEEL = "cone:0.05"
    over = dict(FLAT, **{"contact.creep_law": "none", "vehicle.spatial.wheel_profile": WHEEL,
                         "vehicle.primary_damping_Ns_per_m": 0.0,
                         "vehicle.secondary_damping_Ns_per_m": 0.0,
                         "vehicle.spatial.secondary_lateral_damping_Ns_per_m": 0.0,
                         "vehicle.spatial.yaw_damper_damping_Ns_per_m": 0.0,
                         "numerics.dt_s": dt})
    cfg, m = _model(over, duration=1.0, check_stability=False)
    m.reset()
    a = m.assembly
    K_ = a.K
    W = a.weight_N

    def energy():
        X, V = m.X[0], m.V[0]
        m.accelerations(X, V, float(m.x_lead[0]))
        P, approach = m._out_wheel[..., 0], m._out_wheel[..., 2]
        hertz = 0.4 * float(np.sum(P * np.maximum(approach, 0.0)))
        return (0.5 * float(V @ (m.mass * V)) + 0.5 * float(X @ K_ @ X) - float(W @ X)
                + hertz)

    E_static = energy()
    m.X[0, dof(0, Z)] += 5e-3
    m.X[0, dof(0, ROLL)] += 2e-3
    m.first[0] = True
    m.A[0] = m.accelerations(m.X[0], m.V[0], float(m.x_lead[0]))
    E0 = energy()
    drift = []
    for _ in range(20):
        m.step(int(round(0.05 / dt)))
        drift.append(energy() - E0)
    excursion = E0 - E_static
    assert excursion > 10.0  # J
    assert np.max(np.abs(drift)) < 2e-3 * excursion


def test_a_wheelset_off_the_contact_table_stops_the_run_as_diverged():
    """A wheelset pushed 30 mm sideways (beyond the table's +-15 mm: flange climbing) makes
    the state non-finite, which simulate() reports as divergence, instead of running on with
    a clamped, fictitious contact."""
    cfg, m = _model(FLAT, duration=0.1, check_stability=False)
    m.reset()
    m.X[0, dof(WHEELSET1, Y)] = 0.03
    m.step(10)
    assert not np.all(np.isfinite(m.X[0]))


@pytest.mark.slow
def test_more_rail_modes_change_nothing_that_matters():
    """Twice the rail modes (shortest half-wavelength 0.3 m instead of one sleeper spacing,
    789 -> 1197 DOF, at a quarter of the step as stability demands): the dynamic wheel loads
    agree within 2 % of their RMS (measured 1 %), the car-body lateral acceleration within
    1 % (measured 0.71 %) and the lateral forces within 2.5 % (measured 1.8 %: with the
    rail's velocity in the creepages the creep damps the rail, whose point mobility at the
    contact the truncation sets; both below 0.5 % while the rail's velocity was left out)."""
    out = {}
    for hw, dt in ((None, 1e-4), (0.3, 2.5e-5)):
        cfg = load_scenario("spatial", duration_s=0.5, **{
            "numerics.rail_shortest_half_wavelength_m": hw, "numerics.dt_s": dt})
        r = vtgym.simulate(cfg, seed=2, record_hz="physics")
        k = int(round(1e-4 / dt))
        out[hw] = (r.wheel_rail_force[k - 1::k], r.lateral_wheel_rail_force[k - 1::k],
                   r.carbody_lateral_acc[k - 1::k])
    (p1, q1, a1), (p2, q2, a2) = out[None], out[0.3]
    n = min(len(p1), len(p2))
    d1, d2 = p1[:n] - p1[:n].mean(axis=0), p2[:n] - p2[:n].mean(axis=0)
    assert np.sqrt(np.mean((d1 - d2) ** 2)) < 0.02 * np.sqrt(np.mean(d1**2))
    assert np.sqrt(np.mean((q1[:n] - q2[:n]) ** 2)) < 0.025 * np.sqrt(np.mean(q1[:n] ** 2))
    assert np.sqrt(np.mean((a1[:n] - a2[:n]) ** 2)) < 0.01 * np.sqrt(np.mean(a1[:n] ** 2))


def test_zero_friction_is_refused_with_the_allowed_range():
    with pytest.raises(vtgym.ConfigError, match=r"contact.friction_coefficient = 0.*\(0, 1\]"):
        load_scenario("spatial_rigid", **{"contact.friction_coefficient": 0.0})


def test_a_second_model_reuses_the_pairs_tables_and_runs_the_same(tmp_path):
    """The wheel-rail pair's geometry and contact table and the track's residual
    flexibility are built once per process: a second model of the scenario shares the
    pair (the same WheelsetOnTrack), holds its own copy of the table for its kernels, and
    runs bit for bit as the first; a profile given as a file is read again once edited."""
    from vtgym.physics.spatial import model as spatial_model
    from vtgym.physics.spatial.track import RESIDUAL_TABLES

    sc = load_scenario("spatial_rigid")
    first, second = make_model(sc, n_envs=1), make_model(sc, n_envs=1)
    assert first.wheelset_geometry is second.wheelset_geometry
    a, b = first._batch_contact.values, second._batch_contact.values
    assert np.array_equal(a, b, equal_nan=True) and not np.shares_memory(a, b)
    runs = []
    for m in (first, second):
        m.set_excitation(sc, seed=3)
        m.reset()
        runs.append(m.step(200, 10))
    assert np.array_equal(runs[0], runs[1], equal_nan=True)
    assert make_model(load_scenario("spatial"), n_envs=1).track.residual_flexibility.size
    assert len(RESIDUAL_TABLES) >= 1  # the elastic track's, kept
    # a profile file: stamped by size and time, so an edit is a new key
    profile = tmp_path / "wheel.txt"
    profile.write_text("1 2\n")
    stamp = spatial_model._file_stamp(str(profile))
    profile.write_text("1 2\n3 4\n")
    assert spatial_model._file_stamp(str(profile)) != stamp
    assert spatial_model._file_stamp("LMA") is None
