"""Classical controllers of the spatial model (agents/lateral.py, agents/lqg_lateral.py):
their algebra, parameter checks, model checks, the LQG design, and closed loops on the
spatial model (rigid track, 300 km/h; a curve)."""

import math

import numpy as np
import pytest

import vtgym
from vtgym.agents import LaggedActuator
from vtgym.agents.lateral import (
    LateralSkyhookController,
    ModalSkyhookController,
    SpatialCombinedController,
    SpatialVerticalSkyhookController,
    StrokeCentring,
)
from vtgym.agents.lqg_lateral import LateralLQGController, least_damped
from vtgym.agents.registry import load_controller_specs, make_controller
from vtgym.agents.tune_spatial import (
    CURVE_OVERRIDES,
    CURVE_STROKE_MARGIN_M,
    case_figures,
    curve_scenario,
)
from vtgym.config import ConfigError, load_scenario, load_yaml, preset_dir
from vtgym.simulation import check_controller_model

SPATIAL_NAMES = ("lateral_skyhook", "modal_skyhook", "spatial_vertical_skyhook",
                 "modal_skyhook_vertical", "lqg_lateral")
SEED = 7  # neither a tuning (1001-1003) nor a benchmark (20260001...) seed
RATE = 200.0


def _measurement(rng):
    """A random spatial measurement dict (the keys the controllers read)."""
    return {"t": 0.0, "speed": 83.3,
            "carbody_lateral_acc": rng.normal(0, 0.1, 3),
            "carbody_lateral_vel": rng.normal(0, 0.01, 2),
            "carbody_acc": rng.normal(0, 0.1, 3), "carbody_vel": rng.normal(0, 0.01, 2),
            "bogie_lateral_acc": rng.normal(0, 1.0, 2),
            "carbody_lateral_accelerometer": rng.normal(0, 0.1, 3),
            "bogie_lateral_accelerometer": rng.normal(0, 1.0, 2),
            "line_lateral_acc": np.zeros(5),
            "secondary_lateral_stroke": rng.normal(0, 1e-3, 2),
            "secondary_lateral_stroke_rate": rng.normal(0, 1e-2, 2),
            "last_action": np.zeros(6), "channels": np.zeros(200)}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("spatial_rigid", overrides={"duration_s": 4.0,
                                                     "control.control_rate_hz": RATE})


@pytest.fixture(scope="module")
def specs():
    return load_controller_specs()


def _run(sc, ctl):
    c = None if ctl is None else LaggedActuator(ctl, sc.control.actuator_force_limit_N, RATE)
    return vtgym.simulate(sc, controller=c, seed=SEED)


@pytest.fixture(scope="module")
def passive(scenario):
    return _run(scenario, None)


# ------------------------------------------------------------------ algebra
@pytest.mark.parametrize("velocity", ["accelerometer", "estimated", "privileged"])
def test_modal_skyhook_with_equal_gains_is_the_lateral_skyhook(velocity):
    rng = np.random.default_rng(0)
    c = 3.7e5
    modal = ModalSkyhookController(c, c, velocity=velocity, control_rate_hz=RATE)
    sky = LateralSkyhookController(c, velocity=velocity, control_rate_hz=RATE)
    for _ in range(200):
        m = _measurement(rng)
        np.testing.assert_allclose(modal(m), sky(m), rtol=1e-12, atol=1e-9)


def test_modal_skyhook_damps_sway_and_yaw_with_their_own_gains():
    m = _measurement(np.random.default_rng(1))
    m["carbody_lateral_vel"] = np.array([0.01, 0.01])  # pure sway
    assert np.allclose(ModalSkyhookController(0.0, 1e6, velocity="privileged")(m), 0.0)
    u = ModalSkyhookController(1e6, 0.0, velocity="privileged")(m)
    assert np.allclose(u[:2], [-1e4, -1e4]) and np.allclose(u[2:], 0.0)
    m["carbody_lateral_vel"] = np.array([0.01, -0.01])  # pure yaw
    assert np.allclose(ModalSkyhookController(1e6, 0.0, velocity="privileged")(m), 0.0)
    u = ModalSkyhookController(0.0, 2e5, velocity="privileged")(m)
    assert np.allclose(u[:2], [-2e3, 2e3])


def test_vertical_skyhook_splits_each_bogie_force_left_right_and_combined_adds():
    m = _measurement(np.random.default_rng(2))
    m["carbody_vel"] = np.array([0.01, -0.02])
    m["carbody_lateral_vel"] = np.array([0.003, 0.001])
    vert = SpatialVerticalSkyhookController(1e6, velocity="privileged")
    u = vert(m)
    np.testing.assert_allclose(u, [0, 0, -5e3, -5e3, 1e4, 1e4])
    modal = ModalSkyhookController(2e5, 1e6, velocity="privileged")
    both = SpatialCombinedController(2e5, 1e6, 1e6, velocity="privileged")
    np.testing.assert_allclose(both(m), modal(m) + vert(m))
    lim = SpatialCombinedController(2e5, 1e6, 1e6, velocity="privileged", force_limit_N=6e3)
    assert np.max(np.abs(lim(m))) == pytest.approx(6e3)


# ------------------------------------------------------------------ parameter checks
@pytest.mark.parametrize("cls, kw, name", [
    (LateralSkyhookController, {"c_sky_Ns_per_m": -1.0}, "c_sky_Ns_per_m"),
    (LateralSkyhookController, {"c_sky_Ns_per_m": math.nan}, "c_sky_Ns_per_m"),
    (ModalSkyhookController, {"c_sway_Ns_per_m": math.nan}, "c_sway_Ns_per_m"),
    (ModalSkyhookController, {"c_yaw_Ns_per_m": -5.0}, "c_yaw_Ns_per_m"),
    (ModalSkyhookController, {"highpass_hz": 0.0}, "highpass_hz"),
    (ModalSkyhookController, {"velocity": "magic"}, "velocity"),
    (SpatialVerticalSkyhookController, {"c_sky_Ns_per_m": -1.0}, "c_sky_Ns_per_m"),
    (SpatialVerticalSkyhookController, {"control_rate_hz": math.nan}, "control_rate_hz"),
    (SpatialCombinedController, {"c_sky_vertical_Ns_per_m": math.nan}, "c_sky_vertical_Ns_per_m"),
    (SpatialCombinedController, {"c_yaw_Ns_per_m": -1.0}, "c_yaw_Ns_per_m"),
    (SpatialCombinedController, {"lateral_highpass_hz": -0.2}, "lateral_highpass_hz"),
    (SpatialCombinedController, {"vertical_highpass_hz": math.nan}, "vertical_highpass_hz"),
])
def test_bad_gains_are_refused_naming_the_parameter(cls, kw, name):
    with pytest.raises(ValueError, match=name):
        cls(**kw)


@pytest.mark.parametrize("kw, name", [
    ({"r_force": -1.0}, "r_force"), ({"r_force": math.nan}, "r_force"),
    ({"r_force": 0.0}, "r_force"), ({"q_roll": math.nan}, "q_roll"),
    ({"q_velocity": -1.0}, "q_velocity"), ({"q_stroke": math.inf}, "q_stroke"),
    ({"force_ref_N": 0.0}, "force_ref_N"), ({"sensors": ["magic"]}, "sensors"),
])
def test_lqg_bad_weights_are_refused_naming_the_parameter(scenario, kw, name):
    with pytest.raises(ValueError, match=name):
        LateralLQGController.from_scenario(scenario, **kw)


def test_spatial_controllers_are_refused_on_the_vertical_model(scenario):
    for ctl in (LateralSkyhookController(), ModalSkyhookController(),
                SpatialVerticalSkyhookController(), SpatialCombinedController()):
        with pytest.raises(ConfigError, match="spatial"):
            check_controller_model(ctl, "vertical")
        with pytest.raises(ConfigError, match="spatial"):
            check_controller_model(LaggedActuator(ctl, 1e4, RATE), "vertical")
        check_controller_model(ctl, "spatial")
    with pytest.raises(ConfigError, match="spatial"):
        vtgym.simulate("default", duration=0.01, controller=LateralSkyhookController())
    with pytest.raises(ConfigError, match="spatial"):  # the LQG's design needs it too
        LateralLQGController.from_scenario(load_scenario("default"))


# ------------------------------------------------------------------ registry and records
def test_registry_builds_the_spatial_controllers_for_the_scenario(scenario, specs):
    classes = {"lateral_skyhook": LateralSkyhookController,
               "modal_skyhook": ModalSkyhookController,
               "spatial_vertical_skyhook": SpatialVerticalSkyhookController,
               "modal_skyhook_vertical": SpatialCombinedController,
               "lqg_lateral": LateralLQGController}
    for name in SPATIAL_NAMES:
        ctl = make_controller(name, specs[name], scenario)
        assert isinstance(ctl, classes[name]) and ctl.name == name
        assert ctl.models == ("spatial",)
        assert ctl.control_rate_hz == RATE
        assert ctl.limit == scenario.control.actuator_force_limit_N
        assert np.asarray(ctl(_measurement(np.random.default_rng(3)))).shape == (6,)


def test_controllers_yaml_holds_the_gains_the_sweep_chose(specs):
    """Each tuned family ships the sweep's choice; the combined controller is the chosen
    modal and vertical skyhooks composed (the record's one candidate), kept where the
    record finds it just outside the constraints (dP/P +5.1 % against +5 %)."""
    from vtgym.agents.tune_spatial import combined_spec

    record = load_yaml((preset_dir("agents") / "spatial_sweeps.yaml").read_text())
    for name in ("lateral_skyhook", "modal_skyhook", "spatial_vertical_skyhook",
                 "lqg_lateral"):
        spec = {k: v for k, v in specs[name].items() if k != "description"}
        assert spec == record["chosen"][name], name
    combined = {k: v for k, v in specs["modal_skyhook_vertical"].items() if k != "description"}
    assert combined == combined_spec(record["chosen"])
    entry = record["families"]["modal_skyhook_vertical"]["candidates"][0]
    assert entry["spec"] == combined
    assert entry["summary"]["wheel_load_reduction_change_worst"] < 0.06


def test_tuning_refuses_the_benchmark_seeds():
    from vtgym.agents.tune_spatial import main

    with pytest.raises(SystemExit, match="benchmark"):
        main(["--seeds", "1001,20260001"])


# ------------------------------------------------------------------ LQG design
@pytest.fixture(scope="module")
def lqg(scenario, specs):
    return make_controller("lqg_lateral", specs["lqg_lateral"], scenario)


def test_lqg_design_model_reproduces_the_full_linearisation(lqg):
    """The reduced lateral model's modes are the full model's lateral ones (state_matrix
    of the whole 35-DOF vehicle, classified by vtgym.hunting)."""
    from vtgym.agents.lqg_lateral import design_scenario
    from vtgym.hunting import linear_modes
    from vtgym.physics import make_model

    cfg = design_scenario(load_scenario("spatial_rigid"))
    m = make_model(cfg, n_envs=1, distance_m=100.0, check_stability=False)
    m.set_excitation(cfg, seed=0)
    lam = lqg.model.plant_eigenvalues()
    full = [md for md in linear_modes(m, cfg.speed_kmh)
            if md.kind in ("carbody", "running_gear") and md.oscillatory]
    assert len(full) >= 10
    for md in full:
        err = np.min(np.abs(lam - md.eigenvalue)) / abs(md.eigenvalue)
        assert err < 0.05, (md.kind, md.frequency_hz)
    # the least-damped ones (car-body sway 0.59 Hz, wheelset 29.9 Hz) to 0.1 %
    for md in sorted(full, key=lambda x: x.damping_ratio)[:3]:
        assert np.min(np.abs(lam - md.eigenvalue)) / abs(md.eigenvalue) < 1e-3


def test_lqg_input_matrix_is_the_actuator_geometry(lqg, scenario):
    """Unit actuator force (after the lag): car body pushed right, the bogie left."""
    mdl = lqg.model
    names = mdl.state_names
    a_front = mdl.A[:, names.index("force_lateral_front")]
    mc, mt = scenario.vehicle.carbody_mass_kg, scenario.vehicle.bogie_mass_kg
    assert a_front[names.index("v:carbody_y")] == pytest.approx(1.0 / mc, rel=1e-6)
    assert a_front[names.index("v:bogie1_y")] == pytest.approx(-1.0 / mt, rel=1e-6)
    assert a_front[names.index("v:bogie2_y")] == pytest.approx(0.0, abs=1e-12)
    assert a_front[names.index("v:carbody_yaw")] > 0  # the front actuator turns the nose right
    assert a_front[names.index("v:carbody_roll")] != 0  # it acts below the centre of gravity


def test_lqg_closed_loop_is_stable_and_at_least_as_damped(lqg):
    assert np.max(np.abs(np.linalg.eigvals(lqg.closed_loop_matrix()))) < 1.0
    d = lqg.damping_ratios()
    ol, cl = d["open_loop"], d["closed_loop"]
    assert d["speed_kmh"] == pytest.approx(300.0)
    # the least-damped mode (a 30 Hz wheelset mode the secondary actuator cannot reach)
    # stays where it was, to numerical noise; the car body's modes are damped more
    assert cl["damping_ratio"] >= ol["damping_ratio"] - 1e-4
    assert cl["by_group"]["carbody"]["damping_ratio"] > ol["by_group"]["carbody"]["damping_ratio"]
    assert ol["by_group"]["carbody"]["frequency_hz"] == pytest.approx(0.59, abs=0.02)


def test_lqg_on_the_vehicles_accelerometers_models_their_tilt_and_estimates_a_bias(
        scenario, specs):
    """accelerometers="vehicle" (issue 33): the design model's accelerometer rows read the
    gravity tilt -g phi of the body's roll (the rest as the track-relative rows), and the
    filter carries one random-walk bias per accelerometer (a curve's quasi-static part),
    which the LQR does not feed back; the loop stays stable."""
    from vtgym.config import GRAVITY_M_PER_S2

    veh = make_controller("lqg_lateral", {**specs["lqg_lateral"], "accelerometers": "vehicle"},
                          scenario)
    rel = make_controller("lqg_lateral",
                          {**specs["lqg_lateral"], "accelerometers": "track_relative"}, scenario)
    names = veh.model.state_names
    rows = veh.model.SENSOR_NAMES
    d = veh.model.Cy - rel.model.Cy
    for sensor, body in (("carbody_lateral_acc_front", "carbody"),
                         ("carbody_lateral_acc_rear", "carbody"),
                         ("bogie_lateral_acc_front", "bogie1"),
                         ("bogie_lateral_acc_rear", "bogie2")):
        row = d[rows.index(sensor)]
        j = names.index(f"x:{body}_roll")
        assert row[j] == pytest.approx(-GRAVITY_M_PER_S2)
        assert np.abs(np.delete(row, j)).max() < 1e-9
    assert veh.n_bias == 4 and rel.n_bias == 0
    assert np.all(veh.K_est[:, -4:] == 0.0)
    assert np.max(np.abs(np.linalg.eigvals(veh.closed_loop_matrix()))) < 1.0
    with pytest.raises(ValueError, match="accelerometers = 'raw'; allowed"):
        make_controller("lqg_lateral", {**specs["lqg_lateral"], "accelerometers": "raw"},
                        scenario)


def test_least_damped_picks_the_oscillatory_mode():
    lam = np.array([-0.1 + 0.0j, -1.0 + 10.0j, -1.0 - 10.0j, -0.5 + 50.0j, -3.0 + 1.0j])
    d = least_damped(lam, ["a", "b", "b", "c", "a"])
    assert d["damping_ratio"] == pytest.approx(0.5 / abs(-0.5 + 50j))
    assert d["by_group"]["b"]["frequency_hz"] == pytest.approx(10 / (2 * math.pi))
    assert d["by_group"]["a"] is None  # neither of its eigenvalues oscillates above 0.5 Hz


# ------------------------------------------------------------------ closed loops
def _wd3(r):
    return case_figures(r)["aw_Wd_lateral_3pt"]


def _wb3(r):
    return case_figures(r)["aw_Wb_vertical_3pt"]


def _safety_within_limits(r):
    m = r.metrics()
    for key in ("derailment_coefficient", "wheelset_lateral_force"):
        assert m[key].passed, (key, m[key].value, m[key].limit)
    assert m["derailment_coefficient"].limit == pytest.approx(0.8)


@pytest.mark.parametrize("name", ["lateral_skyhook", "modal_skyhook", "lqg_lateral"])
def test_lateral_controllers_lower_the_lateral_ride_index(scenario, passive, specs, name):
    r = _run(scenario, make_controller(name, specs[name], scenario))
    assert _wd3(r) < 0.6 * _wd3(passive)
    assert _wb3(r) == pytest.approx(_wb3(passive), rel=0.02)  # vertical untouched
    assert np.all(r.actuator_force[:, 2:] == 0.0)
    _safety_within_limits(r)


def test_vertical_skyhook_on_the_spatial_model_lowers_the_vertical_ride_index(
        scenario, passive, specs):
    name = "spatial_vertical_skyhook"
    r = _run(scenario, make_controller(name, specs[name], scenario))
    assert _wb3(r) < 0.6 * _wb3(passive)
    assert _wd3(r) == pytest.approx(_wd3(passive), rel=0.02)
    assert np.all(r.actuator_force[:, :2] == 0.0)
    _safety_within_limits(r)


def test_combined_controller_lowers_both(scenario, passive, specs):
    name = "modal_skyhook_vertical"
    r = _run(scenario, make_controller(name, specs[name], scenario))
    assert _wd3(r) < 0.6 * _wd3(passive)
    assert _wb3(r) < 0.6 * _wb3(passive)
    _safety_within_limits(r)


def test_lateral_velocity_estimate_tracks_the_true_one(scenario):
    # the track-relative channel: the vehicle's accelerometer adds, leaky-integrated, the
    # tilt -g phi of the car body's roll (relative error 0.61 against the true velocity
    # on this run), which the skyhook's ride figures do not feel (spatial_v1)
    ctl = LateralSkyhookController(1e5, velocity="estimated", control_rate_hz=RATE,
                                   highpass_hz=0.2)
    est, true = [], []

    def probe(m):
        u = ctl(m)
        est.append(ctl.v_est.copy())
        true.append(m["carbody_lateral_vel"].copy())
        return u

    vtgym.simulate(scenario.replace(duration_s=3.0), controller=probe, seed=SEED)
    est, true = np.array(est)[200:], np.array(true)[200:]  # after the first second
    err = np.sqrt(np.mean((est - true) ** 2)) / np.sqrt(np.mean(true**2))
    assert err < 0.3


# ------------------------------------------------------------------ curve
@pytest.fixture(scope="module")
def curve():
    """The spatial_v1 benchmark's curve case (R 5500 m, 88 mm cant deficiency at
    350 km/h) on rigid track, as the tuning's curve constraint."""
    sc = curve_scenario()
    assert sc.model == "spatial" and sc.curve is not None and CURVE_OVERRIDES["track"] == "rigid"
    return sc, _run(sc, None)


def _circle_mean_stroke(r):
    return float(np.mean(r.secondary_lateral_stroke[r.t > r.t[-1] - 2.0]))


@pytest.mark.parametrize("name", ["lateral_skyhook", "modal_skyhook"])
def test_skyhook_does_not_fight_quasi_static_curving(curve, specs, name):
    """On the vehicle's accelerometers, less the line data's a_u and its tilt: on the
    circle the skyhook's own force (the actuators' less the centring loop's at the stroke
    reached) stays small (measured 2.1 / -0.1 to -0.6 kN; on the track-relative channel
    1.2-1.9 kN), the stroke off the stops and within passive's + 5 mm."""
    sc, passive_curve = curve
    ctl = make_controller(name, specs[name], sc)
    assert ctl.velocity == "accelerometer" and ctl.tilt_per_a_u == pytest.approx(0.19, abs=0.02)
    r = _run(sc, ctl)
    s_p = np.max(np.abs(passive_curve.secondary_lateral_stroke))
    s_c = np.max(np.abs(r.secondary_lateral_stroke))
    assert s_p > 0.015  # a real curving load: the passive stroke is well off centre
    assert s_c < 0.04  # off the bump stops
    assert s_c <= s_p + CURVE_STROKE_MARGIN_M  # stroke use close to passive's
    circle = r.t > r.t[-1] - 2.0
    stroke = r.secondary_lateral_stroke[circle].mean(axis=0)
    force = r.actuator_force[circle][:, :2].mean(axis=0)
    own = force - ctl.centring({"secondary_lateral_stroke": stroke})
    assert np.abs(own).max() < 0.25 * sc.control.actuator_force_limit_N
    assert abs(stroke).max() < abs(_circle_mean_stroke(passive_curve)) - 3e-3
    assert _wd3(r) < 0.6 * _wd3(passive_curve)


def test_the_centring_loop_alone_meets_the_quasi_static_balance(curve):
    """Per bogie, the secondary's k_s (two sides) and the centring spring beyond the onset
    carry the curving load that passive's k_s s_p carries: s = (k_s s_p + k_c onset) /
    (k_s + k_c) = 25.0 mm on the circle (a skyhook of zero gain: the loop alone)."""
    sc, passive_curve = curve
    ctl = LateralSkyhookController.from_scenario(sc, c_sky_Ns_per_m=0.0)
    r = _run(sc, ctl)
    onset = StrokeCentring.onset_for(sc)
    circle = abs(_circle_mean_stroke(r))
    passive_circle = abs(_circle_mean_stroke(passive_curve))
    k_s = 2 * sc.vehicle.spatial.secondary_lateral_stiffness_N_per_m
    k_c = 2.0e6
    expected = (k_s * passive_circle + k_c * onset) / (k_s + k_c)
    assert onset < circle < passive_circle - 3e-3
    assert circle == pytest.approx(expected, abs=1e-3)


def test_centring_gives_nothing_within_its_onset_and_a_spring_beyond():
    """The centring loop: zero force within the onset (tangent track: the controllers as
    without it), -k (|s| - onset) sign(s) beyond, per bogie."""
    c = StrokeCentring(0.024, 2.0e6)
    f = c({"secondary_lateral_stroke": np.array([0.0239, -0.030])})
    assert f[0] == 0.0
    assert f[1] == pytest.approx(2.0e6 * 0.006)
    with pytest.raises(ValueError, match="centring_onset_m"):
        StrokeCentring(0.0, 1e6)
    with pytest.raises(ValueError, match="centring_stiffness_N_per_m"):
        StrokeCentring(0.02, -1.0)


def test_lqg_in_the_curve_stays_off_the_bump_stops(curve, specs):
    sc, passive_curve = curve
    r = _run(sc, make_controller("lqg_lateral", specs["lqg_lateral"], sc))
    assert np.max(np.abs(r.secondary_lateral_stroke)) < 0.04
    assert _wd3(r) < 0.6 * _wd3(passive_curve)


def test_the_design_models_quasi_static_curving_is_the_simulated_one(curve):
    """The lateral design model with a curve's a_u as an input (the frames' load -m a_u
    on each body): its steady state per unit a_u, times the circle's a_u, is the passive
    vehicle's simulated lateral stroke on the circle and the tilt of its car body's roll
    in what the accelerometers read beyond the line data (measured: 31.8 mm against
    31.9 mm; 0.19 a_u against 0.115 m/s^2 at a_u 0.56 on ballasted track)."""
    from vtgym.agents.lqg_lateral import LateralDesignModel

    sc, passive_curve = curve
    mdl = LateralDesignModel.from_scenario(sc, accelerometer_tilt=True)
    xq = mdl.quasi_static()
    rows = mdl.SENSOR_NAMES
    r = passive_curve
    circle = r.t > r.t[-1] - 2.0
    c = sc.curve
    v = sc.speed_kmh / 3.6
    theta = math.asin(c.cant_mm * 1e-3 / (2 * c.half_spacing_m))
    a_u = v * v / c.radius_m * math.cos(theta) - 9.81 * math.sin(theta)
    stroke = mdl.Cy[rows.index("lateral_stroke_front")] @ xq * a_u
    assert stroke == pytest.approx(np.mean(r.secondary_lateral_stroke[circle]), rel=0.03)
    i = rows.index("carbody_lateral_acc_front")
    tilt = (mdl.Cy[i] @ xq + mdl.Dya[i]) * a_u
    measured = np.mean((r.carbody_lateral_accelerometer - r.carbody_lateral_acc)[circle, 1]) - a_u
    assert tilt == pytest.approx(measured, rel=0.1)
