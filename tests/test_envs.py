"""The Gymnasium environments: checkers, determinism, batch = single, rewards, SB3."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vtgym  # noqa: F401  (registers the id)
from vtgym.envs import (
    ENV_ID,
    ActiveSuspensionEnv,
    ActiveSuspensionVectorEnv,
    VerticalActiveSuspensionEnv,
    VerticalActiveSuspensionVectorEnv,
)

SHORT = {"episode_s": 0.4}


def _rollout(env, n, policy=None, seed=0):
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(n):
        a = np.zeros(2, np.float32) if policy is None else policy(obs)
        obs, r, term, trunc, info = env.step(a)
        out.append((obs.copy(), r, term, trunc, info))
        if term or trunc:
            break
    return out


def test_gymnasium_checker_passes_without_warnings():
    env = gym.make(ENV_ID, **SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.dtype == np.float32 and env.action_space.shape == (2,)


def test_sb3_checker_passes():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(VerticalActiveSuspensionEnv(**SHORT), warn=True)


def test_gym_make_kwargs_reach_the_scenario():
    env = gym.make(ENV_ID, vehicle="crh_type", track="slab", speed_kmh=250.0,
                   spectrum="fra", spectrum_class=6, control_dt_s=0.005, episode_s=1.0,
                   defects=[{"type": "cosine", "position_m": 5.0, "length_m": 2.0,
                             "depth_mm": 1.0}])
    core = env.unwrapped.core
    sc = core.scenario
    assert sc.vehicle.name == "crh_type" and sc.track.type == "slab"
    assert sc.speed_kmh == 250.0 and sc.excitation.spectrum == "fra"
    assert sc.excitation.spectrum_class == 6 and len(sc.excitation.defects) == 1
    assert core.n_sub == 50 and core.episode_steps == 200
    with pytest.raises(vtgym.ConfigError, match="unknown env option"):
        gym.make(ENV_ID, vehicel="crh_type")
    with pytest.raises(vtgym.ConfigError, match="whole multiple"):
        gym.make(ENV_ID, control_dt_s=0.00125 + 1e-5)


def test_determinism_per_seed():
    a = _rollout(VerticalActiveSuspensionEnv(**SHORT), 100, seed=7)
    b = _rollout(VerticalActiveSuspensionEnv(**SHORT), 100, seed=7)
    c = _rollout(VerticalActiveSuspensionEnv(**SHORT), 100, seed=8)
    assert all(np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b, strict=True))
    assert not np.allclose([x[1] for x in a], [x[1] for x in c])


def test_batch_env_i_equals_the_single_env():
    n = 3
    # same-step: an ended run's last observation in final_obs, the reset one in obs
    venv = VerticalActiveSuspensionVectorEnv(num_envs=n, autoreset_mode="same_step", **SHORT)
    obs_v, _ = venv.reset(seed=10)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (150, n, 2)).astype(np.float32)
    singles = [VerticalActiveSuspensionEnv(**SHORT) for _ in range(n)]
    obs_s = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    assert np.array_equal(obs_v, np.array(obs_s))
    for k in range(150):
        ov, rv, tv, trv, iv = venv.step(actions[k])
        for i, e in enumerate(singles):
            os_, rs, ts, trs, is_ = e.step(actions[k, i])
            if trs:
                assert trv[i] and np.allclose(iv["final_obs"][i], os_, rtol=1e-9, atol=1e-9)
                os_ = e.reset()[0] if False else os_  # compared before the autoreset
            else:
                assert np.allclose(ov[i], os_, rtol=1e-9, atol=1e-9)
            assert rv[i] == pytest.approx(rs, rel=1e-9, abs=1e-12)
            # the batch's info dict (views of its rows, flags from the compiled step's
            # booleans) holds run i's single-env info (from its row as Python values)
            batch_info = iv["final_info"] if trv[i] else iv
            for key, value in is_.items():
                if isinstance(value, bool):
                    assert batch_info[key].dtype == np.bool_ and batch_info[key][i] == value
                else:
                    assert np.allclose(batch_info[key][i], value, rtol=1e-9, atol=1e-9), key
        assert venv.core.n_done == int(np.count_nonzero(tv | trv))


def test_reward_terms_on_a_perfect_track_with_zero_action():
    env = VerticalActiveSuspensionEnv(spectrum=None, track="rigid", episode_s=0.2)
    steps = _rollout(env, 100)
    for _, r, _, _, info in steps:
        assert r == pytest.approx(0.0, abs=1e-9)
        for k in ("reward_ride", "reward_wheel_load", "reward_effort", "reward_stroke"):
            assert info[k] == pytest.approx(0.0, abs=1e-9)
        assert info["cost"] == 0.0


def test_reward_terms_sum_and_passive_normalisation():
    """Passive vehicle on the default scenario: about -1 per step (within 15 % over 4 s of
    4 seeds); the four weighted terms sum to the reward."""
    rewards = []
    for seed in range(4):
        env = VerticalActiveSuspensionEnv(episode_s=4.0)
        for _, r, _, _, info in _rollout(env, 2000, seed=seed):
            parts = sum(info[k] for k in ("reward_ride", "reward_wheel_load", "reward_effort",
                                          "reward_stroke"))
            assert r == pytest.approx(parts, rel=1e-12)
            rewards.append(r)
    assert np.mean(rewards) == pytest.approx(-1.0, rel=0.15)


def test_skyhook_like_action_lowers_the_ride_term():
    """A skyhook action from the privileged car-body velocity, against passive, same seed."""
    def ride(policy):
        env = VerticalActiveSuspensionEnv(episode_s=3.0, privileged_obs=True, actuator="ideal")
        return np.mean([i["reward_ride"] for *_, i in _rollout(env, 1500, policy, seed=3)])

    def skyhook(obs):
        # privileged: displacements (12..21) then rates (22..31); up +, pitch nose up +
        zc_dot, beta_dot = obs[22] / 20.0, obs[23] / 20.0
        v_front = zc_dot + 9.0 * beta_dot
        v_rear = zc_dot - 9.0 * beta_dot
        return np.clip(-1e5 * np.array([v_front, v_rear]) / 1e4, -1, 1).astype(np.float32)

    passive, active = ride(None), ride(skyhook)
    # rewards are negative: a smaller ride penalty (measured: 15 % smaller)
    assert active > 0.9 * passive


def test_truncation_and_termination_are_kept_apart():
    env = VerticalActiveSuspensionEnv(episode_s=0.1)
    steps = _rollout(env, 1000)
    assert len(steps) == 50 and steps[-1][3] and not steps[-1][2]
    # a huge step down throws the wheel off the rail: terminated, not truncated
    env = VerticalActiveSuspensionEnv(episode_s=2.0, spectrum=None, max_airborne_s=0.002,
                                      defects=[{"type": "step", "position_m": 5.0,
                                                "height_mm": -8.0}])
    steps = _rollout(env, 1000)
    assert steps[-1][2] and not steps[-1][3] and steps[-1][4]["cost"] == 1.0
    assert len(steps) < 1000


def test_observation_options():
    env = VerticalActiveSuspensionEnv(privileged_obs=True, preview_m=20.0, preview_points=5,
                                      obs_noise=0.1, obs_delay_steps=2, **SHORT)
    assert env.observation_space.shape == (12 + 20 + 5,)
    assert len(env.observation_names) == 37
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
    # delay: the observation after a step is the one from two steps before
    noiseless = VerticalActiveSuspensionEnv(obs_delay_steps=2, **SHORT)
    plain = VerticalActiveSuspensionEnv(**SHORT)
    d = _rollout(noiseless, 10)
    p = _rollout(plain, 10)
    assert np.array_equal(d[5][0], p[3][0])


def test_reset_options_and_speed_range():
    env = VerticalActiveSuspensionEnv(speed_range_kmh=(150.0, 300.0), **SHORT)
    speeds = {round(float(env.reset(seed=s)[0][9]) * 360, 3) for s in range(5)}
    assert len(speeds) == 5 and all(150 <= v <= 300 for v in speeds)
    obs, _ = env.reset(seed=0, options={"speed_kmh": 200.0, "profile_seed": 42})
    assert obs[9] == pytest.approx(200 / 3.6 / 100)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"speed": 1})


def test_pickling_round_trip():
    env = VerticalActiveSuspensionEnv(**SHORT)
    env.reset(seed=1)
    for _ in range(10):
        env.step(np.zeros(2, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(np.full(2, 0.3, np.float32))
    b = clone.step(np.full(2, 0.3, np.float32))
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]


def test_make_vec_uses_the_native_vector_env_and_autoresets_same_step():
    venv = gym.make_vec(ENV_ID, num_envs=2, episode_s=0.02, autoreset_mode="same_step")
    assert isinstance(venv, ActiveSuspensionVectorEnv)
    assert venv.unwrapped.core.scenario.model == "vertical"
    venv.reset(seed=0)
    for _ in range(9):
        obs, r, term, trunc, info = venv.step(np.zeros((2, 2), np.float32))
    obs, r, term, trunc, info = venv.step(np.zeros((2, 2), np.float32))
    assert trunc.all() and info["_final_obs"].all()
    assert venv.core.steps.tolist() == [0, 0]  # reset in the same step


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["SAC", "PPO"])
def test_sb3_algorithms_run_on_the_adapter(algo):
    sb3 = pytest.importorskip("stable_baselines3")

    from vtgym.envs.sb3 import VerticalSuspensionSB3VecEnv

    venv = VerticalSuspensionSB3VecEnv(num_envs=4, seed=0, episode_s=0.1)
    kw = {"learning_starts": 50, "batch_size": 32} if algo == "SAC" else {"n_steps": 64,
                                                                          "batch_size": 64}
    model = getattr(sb3, algo)("MlpPolicy", venv, seed=0, device="cpu", **kw)
    model.learn(total_timesteps=400)
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 2) and np.all(np.abs(action) <= 1)


def test_domain_randomisation_and_exact_values():
    env = VerticalActiveSuspensionEnv(spectrum="fra", spectrum_class_choices=(5, 6),
                                      speed_kmh=120.0,
                                      vehicle_ranges={"carbody_mass_kg": (30000.0, 40000.0)},
                                      **SHORT)
    masses, loads = set(), set()
    for s in range(4):
        env.reset(seed=s)
        masses.add(round(env.core.model.veh[0, 0] * 2, 3))
        loads.add(round(env.core.P0[0, 0], 3))
    assert len(masses) == 4 and all(30000 <= m <= 40000 for m in masses)
    assert len(loads) == 4  # the static wheel load follows the drawn mass
    env.reset(seed=0, options={"vehicle": {"carbody_mass_kg": 36000.0}, "spectrum_class": 6})
    assert env.core.model.veh[0, 0] == 18000.0
    assert env.core.P0[0, 0] == pytest.approx((36000 + 6000 + 5600) * 9.81 / 8)
    with pytest.raises(vtgym.ConfigError, match="cannot be randomised"):
        VerticalActiveSuspensionEnv(vehicle_ranges={"half_wheelbase_m": (1.0, 1.2)})
    # a rougher class gives a rougher ride (FRA 5 vs 6 at 120 km/h, same phases)
    ride = {}
    for cls in (6, 5):
        env.reset(seed=1, options={"spectrum_class": cls, "profile_seed": 5})
        ride[cls] = np.mean([env.step(np.zeros(2, np.float32))[4]["reward_ride"]
                             for _ in range(150)])
    assert ride[5] < ride[6]


def test_get_and_set_state_replay_the_future():
    env = VerticalActiveSuspensionEnv(obs_delay_steps=1, **SHORT)
    env.reset(seed=3)
    for _ in range(20):
        env.step(np.full(2, 0.2, np.float32))
    snap = env.get_state()
    a = [env.step(np.full(2, -0.4, np.float32)) for _ in range(30)]
    env.set_state(snap)
    b = [env.step(np.full(2, -0.4, np.float32)) for _ in range(30)]
    assert all(np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b, strict=True))


def test_render_rgb_array_side_view_and_traces():
    env = VerticalActiveSuspensionEnv(render_mode="rgb_array", **SHORT)
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(2, np.float32))
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    assert img.std() > 10  # something is drawn
    env.close()


def test_residual_env_with_zero_action_is_the_skyhook_controller():
    """base_skyhook_Ns_per_m: the action adds to -c v_est; with a zero action the forces are
    those of agents.SkyhookController (the same estimator; it also integrates the t = 0
    sample, a difference of under a newton)."""
    from vtgym.agents import ControllerPolicy, SkyhookController

    kw = dict(scenario="default", speed_kmh=300.0, control_dt_s=0.005, episode_s=1.0)
    residual = VerticalActiveSuspensionEnv(**kw, base_skyhook_Ns_per_m=3.2e6)
    plain = VerticalActiveSuspensionEnv(**kw)
    sc = plain.unwrapped.core.scenario
    pol = ControllerPolicy(SkyhookController.from_scenario(sc, c_sky_Ns_per_m=3.2e6,
                                                           control_rate_hz=200.0))
    for e in (residual, plain):
        e.reset(seed=0, options={"profile_seed": 5})
    pol.reset()
    f1, f2, done = [], [], False
    while not done:
        _, _, _, trunc, i1 = residual.step(np.zeros(2))
        _, _, _, _, i2 = plain.step(pol(plain))
        f1.append(np.asarray(i1["actuator_force"]).ravel())
        f2.append(np.asarray(i2["actuator_force"]).ravel())
        done = trunc
    f1, f2 = np.array(f1), np.array(f2)
    assert np.abs(f1).max() > 1e3  # the skyhook works hard
    assert np.max(np.abs(f1 - f2)) < 5.0
    with pytest.raises(Exception, match="base_skyhook_Ns_per_m"):
        VerticalActiveSuspensionEnv(base_skyhook_Ns_per_m=-1.0)


def test_residual_on_a_base_controller_with_zero_action_is_that_controller():
    """base_controller='lqg' (the shipped spec), zero residual: the env's actuator forces
    equal vtgym.simulate's with the same LQG behind the same lagged actuator."""
    import vtgym
    from vtgym.agents import LaggedActuator
    from vtgym.agents.registry import load_controller_specs, make_controller

    env = VerticalActiveSuspensionEnv(base_controller="lqg", control_dt_s=0.005, episode_s=0.5)
    env.reset(seed=0, options={"profile_seed": 5})
    forces = [env.step(np.zeros(2, np.float32))[4]["actuator_force"] for _ in range(100)]
    sc = env.core.scenario
    ctl = make_controller("lqg", load_controller_specs()["lqg"], sc)
    r = vtgym.simulate(sc, controller=LaggedActuator(ctl, env.core.force_limit, 200.0), seed=5)
    n = int(round(0.005 / np.median(np.diff(r.arrays["t"]))))
    sim = r.actuator_force[n - 1::n][:100]
    assert np.max(np.abs(sim)) > 500.0  # the LQG is working
    assert np.max(np.abs(np.array(forces) - sim)) < 1e-6
    with pytest.raises(vtgym.ConfigError, match="base_controller = .nope. is not in the"):
        VerticalActiveSuspensionEnv(base_controller="nope")
    with pytest.raises(vtgym.ConfigError, match="two residual bases"):
        VerticalActiveSuspensionEnv(base_controller="lqg", base_skyhook_Ns_per_m=1e5)


def test_spectrum_choices_draw_a_spectrum_per_reset():
    env = VerticalActiveSuspensionEnv(spectrum_choices=("china_hsr", "german_low"),
                                      episode_s=0.05)
    drawn = set()
    for s in range(6):
        env.reset(seed=s)
        drawn.add(env.unwrapped.core.run_spectrum[0])
    assert drawn == {"china_hsr", "german_low"}
    rough = []
    for name in ("china_hsr", "german_low"):
        env.reset(seed=0, options={"spectrum": name, "profile_seed": 3})
        rough.append(np.std(env.unwrapped.core.model.profile_ahead([0], np.linspace(0, 50, 200))))
    assert rough[1] > 2 * rough[0]  # German low interference: about 3.6x the RMS at 2-120 m
    with pytest.raises(vtgym.ConfigError, match="spectrum_choices"):
        VerticalActiveSuspensionEnv(spectrum_choices=("nope",))


def test_references_by_spectrum_rescale_that_spectrums_terms_only():
    kw = {"spectrum_choices": ("china_hsr", "german_low"), "episode_s": 0.1}
    plain = VerticalActiveSuspensionEnv(**kw)
    scaled = VerticalActiveSuspensionEnv(
        references_by_spectrum={"german_low": {"ride_reference": 2.0e-3}}, **kw)
    for name, factor in (("china_hsr", 1.0), ("german_low", 0.5)):  # 1e-3 -> 2e-3: half
        opts = {"spectrum": name, "profile_seed": 4}
        plain.reset(seed=0, options=opts)
        scaled.reset(seed=0, options=opts)
        for _ in range(20):
            a = plain.step(np.zeros(2, np.float32))[4]
            b = scaled.step(np.zeros(2, np.float32))[4]
        assert b["reward_ride"] == pytest.approx(factor * a["reward_ride"], rel=1e-12)
        assert b["reward_wheel_load"] == pytest.approx(a["reward_wheel_load"], rel=1e-12)
    with pytest.raises(vtgym.ConfigError, match="derailment_reference has no reward term"):
        VerticalActiveSuspensionEnv(references_by_spectrum={"german_low": {
            "derailment_reference": 1.0}})


def test_a_number_given_as_text_is_refused_by_name():
    """PyYAML reads 1.0e6 (no sign in the exponent) as a string: the env names the option
    instead of failing inside a comparison."""
    import vtgym

    with pytest.raises(vtgym.ConfigError, match=r"base_skyhook_Ns_per_m = '1.0e6' must be a "
                                                r"number, not str"):
        VerticalActiveSuspensionEnv(base_skyhook_Ns_per_m="1.0e6")
    with pytest.raises(vtgym.ConfigError, match="control_dt_s = True must be a number"):
        VerticalActiveSuspensionEnv(control_dt_s=True)


@pytest.mark.parametrize("kwargs", [{}, {"velocity_estimates": True,
                                         "base_skyhook_Ns_per_m": 3.0e4}])
def test_compiled_step_observation_equals_the_python_assembly(kwargs):
    """The compiled step (vtgym/envs/step_kernels.py) makes a sensors-only observation
    itself; it must be the one the reset path assembles in Python from the same state,
    bit for bit, and actions outside [-1, 1] (saturating) must not change that."""
    env = VerticalActiveSuspensionVectorEnv(num_envs=3, **SHORT, **kwargs)
    core = env.core
    assert core._sensors_only
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(25):
        obs, *_ = env.step(rng.uniform(-2.0, 2.0, (3, core.n_actuators)))
        assert np.array_equal(obs, core._observe(range(3)))
    assert np.all(np.abs(core.last_action) <= 1.0)
    # the model's force on every actuator is the actuator law's, the disabled ones at 0
    assert np.array_equal(core.model.actuator_force[:, core.active], core.u)


def test_a_non_finite_action_is_refused_by_index_before_it_reaches_the_physics():
    env = VerticalActiveSuspensionVectorEnv(num_envs=2, **SHORT)
    env.reset(seed=0)
    t0 = env.core.model.t.copy()
    a = np.zeros((2, env.core.n_actuators))
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match="env 1, action index 0"):
        env.step(a)
    assert np.array_equal(env.core.model.t, t0)


@pytest.mark.parametrize("kwargs", [{}, {"base_controller": "skyhook"}])
def test_next_step_autoreset_follows_the_single_env_across_episodes(kwargs):
    """autoreset_mode="next_step" (Gymnasium's default, RLlib's expectation): the step that
    ends an episode returns its last observation; the next one resets that run, ignores
    its action and returns the reset observation, reward 0, no flags. Every run then
    follows the single env (seeded seed + i, reset with its own generator) through several
    episodes: same observations and rewards, to the static start's tolerance (a batch's
    chord Newton shares one Jacobian over its runs: ~1e-9 relative at other speeds)."""
    n, kw = 3, {"episode_s": 0.03, "speed_range_kmh": (200.0, 300.0), **kwargs}
    venv = VerticalActiveSuspensionVectorEnv(num_envs=n, autoreset_mode="next_step", **kw)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs_v, _ = venv.reset(seed=7)
    singles = [VerticalActiveSuspensionEnv(**kw) for _ in range(n)]
    obs_s = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    assert np.allclose(obs_v, np.array(obs_s), rtol=1e-7, atol=1e-7)
    rng = np.random.default_rng(1)
    done = [False] * n
    n_resets = 0
    for _ in range(50):  # 15 steps an episode: three episodes and their resets
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        ov, rv, tv, trv, _ = venv.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                os_, rs, ts, trs = e.reset()[0], 0.0, False, False
                n_resets += 1
            else:
                os_, rs, ts, trs, _ = e.step(a[i])
            assert np.allclose(ov[i], os_, rtol=1e-7, atol=1e-7)
            assert rv[i] == pytest.approx(rs, rel=1e-7, abs=1e-12)
            assert (tv[i], trv[i]) == (ts, trs)
            done[i] = ts or trs
    assert n_resets >= 2 * n
    with pytest.raises(ValueError, match="autoreset_mode = 'sometimes'"):
        VerticalActiveSuspensionVectorEnv(num_envs=1, autoreset_mode="sometimes")


@pytest.mark.parametrize("kw", [SHORT, {"model": "spatial", "scenario": "spatial_rigid",
                                        "episode_s": 0.1}], ids=["vertical", "spatial"])
def test_single_env_info_is_the_batch_row_as_python_values(kw):
    """The single env's info (built by one generated dict display) is the one-run vector
    env's info row: the same keys in the same order, scalars as Python floats, flags as
    bools, arrays equal to the row and their own (a later step leaves them as they were)."""
    single = ActiveSuspensionEnv(**kw)
    batch = ActiveSuspensionVectorEnv(num_envs=1, **kw)
    single.reset(seed=3)
    batch.reset(seed=3)
    rng = np.random.default_rng(0)
    kept = []
    for _ in range(8):
        a = rng.uniform(-1, 1, single.action_space.shape).astype(np.float32)
        *_, info = single.step(a)
        *_, info_b = batch.step(a[None])
        assert list(info) == list(info_b)
        for key, value in info.items():
            row = info_b[key][0]
            if isinstance(value, np.ndarray):
                assert value.shape == row.shape and np.array_equal(value, row), key
            else:
                assert type(value) is (bool if row.dtype == np.bool_ else float), key
                assert value == row.item(), key
        kept.append((info, {k: np.copy(v) for k, v in info.items()}))
    for info, copy in kept:
        for key, value in info.items():
            assert np.array_equal(value, copy[key]), key
