"""vtgym/SpatialActiveSuspension-v0: conventions, the spatial task's reward terms and
costs, actuator subsets, curve observations, domain randomisation; the env checkers over
every registered id."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vtgym  # noqa: F401  (registers the envs)
from vtgym.config import ConfigError
from vtgym.envs import ENV_IDS, SPATIAL_ENV_ID, ActiveSuspensionEnv, ActiveSuspensionVectorEnv
from vtgym.envs.tasks import SPATIAL_TASK, nadal_limit

RIGID = {"model": "spatial", "scenario": "spatial_rigid", "episode_s": 0.2}
TERMS = [t.key for t in SPATIAL_TASK.terms]


def _rollout(env, n, policy=None, seed=0, options=None):
    """[(obs, reward, terminated, truncated, info)] of up to n steps; policy(obs) -> action."""
    obs, _ = env.reset(seed=seed, options=options)
    out = []
    for _ in range(n):
        a = (np.zeros(env.action_space.shape, np.float32) if policy is None
             else policy(obs))
        step = env.step(a)
        obs = step[0]
        out.append(step)
        if step[2] or step[3]:
            break
    return out


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_gymnasium_and_sb3_checkers_pass_for_every_registered_id(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, episode_s=0.05).unwrapped
    check_env(env, skip_render_check=True)
    checker = pytest.importorskip("stable_baselines3.common.env_checker")
    checker.check_env(gym.make(env_id, episode_s=0.05).unwrapped, warn=True)


def test_spatial_id_runs_the_spatial_model_with_its_actuators_and_sensors():
    env = gym.make(SPATIAL_ENV_ID, episode_s=0.05).unwrapped
    core = env.core
    assert core.scenario.model == "spatial" and core.scenario.track.name == "ballasted"
    assert env.action_space.shape == (6,)
    names = env.observation_names
    for n in ("carbody_lateral_acc_front", "carbody_roll_acc", "carbody_yaw_acc",
              "bogie_yaw_acc_rear", "lateral_stroke_rate_front", "stroke_front", "speed",
              "last_action_lateral_rear", "curvature_ahead_100m", "cant_ahead_0m"):
        assert n in names
    assert len(names) == env.observation_space.shape[0]
    env.reset(seed=0)
    info = env.step(np.zeros(6, np.float32))[4]
    assert set(TERMS) <= set(info)
    for k in ("derailment_coefficient", "axle_force_ratio", "flange_climb",
              "carbody_lateral_acc", "cost"):
        assert k in info


def test_vector_env_run_i_equals_the_single_env_with_seed_s_plus_i():
    n = 2
    venv = ActiveSuspensionVectorEnv(num_envs=n, **RIGID)
    obs_v, _ = venv.reset(seed=30)
    singles = [ActiveSuspensionEnv(**RIGID) for _ in range(n)]
    obs_s = [e.reset(seed=30 + i)[0] for i, e in enumerate(singles)]
    # equal up to round-off (the batch's static solve and pre-roll run in another order)
    assert np.allclose(obs_v, np.array(obs_s), rtol=1e-9, atol=1e-9)
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.uniform(-1, 1, (n, 6)).astype(np.float32)
        ov, rv, _, _, _ = venv.step(a)
        for i, e in enumerate(singles):
            os_, rs, _, _, _ = e.step(a[i])
            assert np.allclose(ov[i], os_, rtol=1e-9, atol=1e-9)
            assert rv[i] == pytest.approx(rs, rel=1e-9, abs=1e-12)


def test_reward_terms_sum_and_vanish_on_a_perfect_track():
    env = ActiveSuspensionEnv(**{**RIGID, "spectrum": None})
    steps = _rollout(env, 100)
    static_qp = steps[0][4]["reward_derailment"]
    for _, r, _, _, info in steps:
        assert r == pytest.approx(sum(info[k] for k in TERMS), rel=1e-12, abs=1e-15)
        # the centred vehicle on perfect track: no ride, no dynamic load, no axle force;
        # only the static Q/P of the tread contact (constant)
        assert r - info["reward_derailment"] == pytest.approx(0.0, abs=1e-6)
        assert info["reward_derailment"] == pytest.approx(static_qp, rel=1e-5)
        assert info["cost"] == 0.0
    qp = steps[-1][4]["derailment_coefficient"]
    assert 0 < qp < 0.02
    assert static_qp == pytest.approx(-0.1 * qp**2 / 1.79e-4, rel=1e-3)


@pytest.mark.slow
def test_passive_vehicle_scores_about_minus_one_per_step_on_the_default_scenario():
    """The spatial env's default scenario (ballasted): 2 seeds x 4 s, within 25 % (the
    normalisers are means over 8 episodes of 10 s)."""
    rewards = []
    for seed in (0, 1):
        env = gym.make(SPATIAL_ENV_ID, episode_s=4.0).unwrapped
        rewards += [s[1] for s in _rollout(env, 2000, seed=seed)]
    assert np.mean(rewards) == pytest.approx(-1.0, rel=0.25)


def test_lateral_skyhook_action_lowers_the_lateral_ride_term():
    """u = -c v_lat from the env's own velocity estimates (obs), lateral actuators only."""
    kw = {**RIGID, "episode_s": 3.0, "actuators": ("lateral",), "velocity_estimates": True,
          "actuator": "ideal"}
    env = ActiveSuspensionEnv(**kw)
    names = env.observation_names
    front = names.index("carbody_lateral_vel_est_front")
    rear = names.index("carbody_lateral_vel_est_rear")
    scale = env.core.obs_layout.velocity_scale[0]

    def skyhook(obs):
        v = np.array([obs[front], obs[rear]]) * scale  # m/s, right +
        return np.clip(-1.0e5 * v / env.core.force_limit, -1, 1).astype(np.float32)

    def ride(policy):
        return np.mean([s[4]["reward_ride_lateral"] for s in _rollout(env, 1500, policy, 5)])

    passive, active = ride(None), ride(skyhook)
    assert active > 0.8 * passive  # a smaller (less negative) penalty
    assert env.core.model.actuator_force[0, 2:].tolist() == [0.0] * 4  # vertical passive


def test_actuator_subsets_and_their_errors():
    env = ActiveSuspensionEnv(**{**RIGID, "actuators": ("vertical",)})
    assert env.action_space.shape == (4,)
    assert env.core.actuator_names == ["vertical_left_front", "vertical_right_front",
                                       "vertical_left_rear", "vertical_right_rear"]
    env.reset(seed=0)
    env.step(np.ones(4, np.float32))
    f = env.core.model.actuator_force[0]
    assert f[0] == f[1] == 0.0 and np.all(f[2:] > 0)
    one = ActiveSuspensionEnv(**{**RIGID, "actuators": "lateral_front"})
    assert one.action_space.shape == (1,)
    with pytest.raises(ConfigError, match="actuators: 'yaw' names no actuator.*groups"):
        ActiveSuspensionEnv(**{**RIGID, "actuators": ("yaw",)})


def test_weights_of_another_task_are_refused_naming_the_field():
    with pytest.raises(ConfigError, match="w_ride has no reward term on the spatial task"):
        ActiveSuspensionEnv(**{**RIGID, "w_ride": 1.0})
    with pytest.raises(ConfigError, match="w_ride_lateral has no reward term on the vertical"):
        gym.make("vtgym/VerticalActiveSuspension-v0", w_ride_lateral=1.0)
    with pytest.raises(ConfigError, match="w_derailment = -1"):
        ActiveSuspensionEnv(**{**RIGID, "w_derailment": -1.0})
    with pytest.raises(ConfigError, match="curve_radius_range_m needs a scenario with a curve"):
        ActiveSuspensionEnv(**{**RIGID, "curve_radius_range_m": (3000.0, 5000.0)})


def test_costs_and_flange_climb_termination():
    """Q/P above a (deliberately low) limit flags the cost; Q/P above Nadal's limit for
    longer than max_flange_climb_s terminates: with a 17.3 degree "flange" Nadal's limit is
    0.010 at mu 0.3, which the wheels on random track exceed (the static Q/P is 0.005)."""
    assert nadal_limit(70.0, 0.3) == pytest.approx(1.342, abs=1e-3)
    assert nadal_limit(17.3, 0.3) == pytest.approx(0.010, abs=1e-3)
    env = ActiveSuspensionEnv(**{**RIGID, "episode_s": 1.0, "derailment_limit": 0.01})
    steps = _rollout(env, 500, seed=2)
    assert any(s[4]["cost"] == 1.0 for s in steps) and not steps[-1][2]
    assert max(s[4]["derailment_coefficient"] for s in steps) > 0.01
    env = ActiveSuspensionEnv(**{**RIGID, "episode_s": 1.0, "flange_angle_deg": 17.3,
                                 "max_flange_climb_s": 0.004})
    steps = _rollout(env, 500, seed=2)
    assert steps[-1][2] and not steps[-1][3] and steps[-1][4]["flange_climb"]


def test_curve_observations_and_radius_randomisation():
    kw = {"model": "spatial", "scenario": "curve", "track": "rigid", "episode_s": 0.02,
          "curve_radius_range_m": (5000.0, 9000.0), "overrides": {"curve.start_m": 0.0,
                                                                  "curve.transition_in_m": 50.0}}
    env = ActiveSuspensionEnv(**kw)
    names = env.observation_names
    k200 = names.index("curvature_ahead_200m")
    c200 = names.index("cant_ahead_200m")
    radii = set()
    for s in range(4):
        obs, _ = env.reset(seed=s)
        r = env.core._curves[0].radius_m
        radii.add(round(r))
        assert 5000 <= r <= 9000
        # 200 m ahead the car is in the circle: kappa = 1/R (scaled by R = 5000 m -> 1)
        assert obs[k200] == pytest.approx(5000.0 / r, rel=1e-5)
        assert obs[c200] > 0.5
    assert len(radii) == 4
    obs, _ = env.reset(seed=0, options={"curve_radius_m": 7000.0})
    assert obs[k200] == pytest.approx(5000.0 / 7000.0, rel=1e-5)


def test_observation_options_and_rendering_on_the_spatial_model():
    env = gym.make(SPATIAL_ENV_ID, scenario="spatial_rigid", episode_s=0.1,
                   render_mode="rgb_array", privileged_obs=True, preview_m=20.0,
                   preview_points=5, obs_noise=0.1, obs_delay_steps=2, velocity_estimates=True)
    n = 18 + 1 + 6 + 4 + 6  # sensors, speed, last actions, velocity estimates, curve preview
    # privileged: 31 positions (not the four spin angles, which grow as the wheels roll)
    # and 35 rates
    assert env.observation_space.shape == (n + 31 + 35 + 5,)
    assert len(env.unwrapped.observation_names) == n + 31 + 35 + 5
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        obs, *_ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs))
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.std() > 0
    env.close()


def test_vehicle_and_conicity_randomisation_on_the_spatial_model():
    """vehicle_ranges draws per-run vehicle parameters (the static loads follow) and
    contact_choices per-run wheel/rail pairs; reset options set them exactly."""
    kw = {**RIGID, "vehicle_ranges": {"carbody_mass_kg": (30000.0, 42000.0),
                                      "yaw_damper_damping_Ns_per_m": (1e5, 1.3e6)},
          "contact_choices": ({}, {"wheel_profile": "S1002", "back_to_back_m": 1.360})}
    env = ActiveSuspensionEnv(**kw)
    core = env.core
    loads, variants = [], set()
    for s in range(8):
        env.reset(seed=s)
        loads.append(core.P0[0].sum())
        variants.add(int(core._contact[0]))
        mass = core.model.vehicle_config(0).carbody_mass_kg
        assert 30000 <= mass <= 42000
    assert len(set(np.round(loads))) == 8 and variants == {0, 1}
    m = core.model
    assert m.contact_variant_conicity(1) > 2 * m.contact_variant_conicity(0)
    env.reset(seed=0, options={"contact": 1, "vehicle": {"carbody_mass_kg": 40000.0}})
    assert core._contact[0] == 1 and m.vehicle_config(0).carbody_mass_kg == 40000.0
    with pytest.raises(ValueError, match=r"contact \(an index into contact_choices\) = 5 "
                                         r"must be in \[0, 1\]"):
        env.reset(options={"contact": 5})
    with pytest.raises(ConfigError, match="vehicle_ranges: 'flux' cannot be randomised"):
        ActiveSuspensionEnv(**{**RIGID, "vehicle_ranges": {"flux": (1.0, 2.0)}})


def test_task_signals_agree_with_vtgym_metrics_on_the_same_run():
    """The env's streaming scoring against the offline indices of vtgym.metrics on the same
    profile: the Wd-weighted lateral ride (streaming biquads against a whole-record filter),
    max Q/P (the channel against Q/P from the lateral and vertical forces) and H against
    Prud'homme's limit (per wheelset static load against the mean)."""
    from vtgym.metrics import weighted_rms

    env = ActiveSuspensionEnv(**{**RIGID, "episode_s": 2.0, "w_ride_lateral": 1.0,
                                 "ride_lateral_reference": 1.0})
    env.reset(seed=0, options={"profile_seed": 11})
    steps = [env.step(np.zeros(6, np.float32))[4] for _ in range(env.core.episode_steps)]
    r = vtgym.simulate(env.core.scenario, seed=11, record_hz="physics")
    a = r.arrays
    fs = 1.0 / float(np.median(np.diff(a["t"])))
    lat = a["carbody_lateral_acc"]
    aw2 = np.mean([weighted_rms(lat[:, j], fs, "Wd") ** 2 for j in range(3)])
    ride = -np.mean([s["reward_ride_lateral"] for s in steps])
    assert ride == pytest.approx(aw2, rel=1e-6)
    m = r.metrics()
    assert max(s["derailment_coefficient"] for s in steps) == pytest.approx(
        m["derailment_coefficient"].value, rel=1e-9)
    h = m["wheelset_lateral_force"]
    assert max(s["axle_force_ratio"] for s in steps) == pytest.approx(h.value / h.limit,
                                                                      rel=1e-3)
