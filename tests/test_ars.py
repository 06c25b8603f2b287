"""agents/ars.py: the random-search update climbs a known objective, the running
statistics are exact, and a short ARS run on the vertical env stores a policy that
vtgym.simulate runs exactly as the env does."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtgym.agents.ars import LinearPolicy, RunningStats, ars_update, check_ars_settings, rollout


def test_ars_update_climbs_a_concave_objective_to_its_optimum():
    """J(M) = -|M - M*|^2 from paired +- evaluations: ARS reaches M* (a 2 x 5 matrix)."""
    rng = np.random.default_rng(0)
    target = rng.standard_normal((2, 5))

    def J(M):
        return -np.sum((M - target) ** 2, axis=(-2, -1))

    M = np.zeros((2, 5))
    start = -J(M)
    for _ in range(300):
        delta = rng.standard_normal((8, 2, 5))
        M = ars_update(M, delta, J(M + 0.05 * delta), J(M - 0.05 * delta), 4, 0.05)
    assert -J(M) < 1e-2 * start  # to the noise floor of the normalised step


def test_running_stats_match_numpy_over_batches():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((500, 3)) * [1.0, 10.0, 0.0] + [5.0, -2.0, 7.0]
    s = RunningStats(3)
    for chunk in np.array_split(x, 7):
        s.update(chunk)
    assert np.allclose(s.mean, x.mean(axis=0))
    assert np.allclose(s.std[:2], x[:, :2].std(axis=0, ddof=1))
    assert s.std[2] == 1.0  # a constant observation keeps unit scale


def test_ars_settings_are_checked_by_name():
    with pytest.raises(ValueError, match="ars: unknown key"):
        check_ars_settings({"n_dirs": 3})
    with pytest.raises(ValueError, match=r"ars.top_directions = 9 must be in \[1, "):
        check_ars_settings({"n_directions": 8, "top_directions": 9})
    with pytest.raises(ValueError, match="ars.noise_std = 0"):
        check_ars_settings({"noise_std": 0})


def test_paired_rollouts_share_the_profile():
    """Common random numbers: every policy of a rollout sees the same track, so equal
    policies score equal returns (to 1e-9: each run's static start is solved to 1e-9 of the
    wheel load, by chord iterations that reuse the previous run's Jacobian) and a different
    one differs by far more."""
    from vtgym.envs.core import EnvConfig, SuspensionCore

    core = SuspensionCore(EnvConfig.from_kwargs(control_dt_s=0.005, episode_s=0.3,
                                                velocity_estimates=True), n_envs=3)
    stats = RunningStats(core.obs_dim)
    Ms = np.zeros((3, core.n_actuators, core.obs_dim))
    Ms[2, :, core.observation_names().index("carbody_vel_est_front")] = -0.5
    r = rollout(core, Ms, stats, {"profile_seed": 2**33, "speed_kmh": 250.0}, 60, 1.0)
    assert r[1] == pytest.approx(r[0], rel=1e-9, abs=0)
    assert abs(r[2] - r[0]) > 1e-3 * abs(r[0])


def test_short_ars_run_stores_a_policy_that_simulate_runs_as_the_env(tmp_path):
    import vtgym
    from vtgym.agents import LaggedActuator
    from vtgym.agents.policy import PolicyController
    from vtgym.agents.train import train
    from vtgym.envs import VerticalActiveSuspensionEnv

    env_kw = dict(scenario="default", speed_range_kmh=[250.0, 300.0], control_dt_s=0.005,
                  episode_s=0.5, velocity_estimates=True, actuator="lag",
                  base_skyhook_Ns_per_m=3.2e6, residual_scale=0.5, w_wheel_load=0.0)
    cfg = {"algo": "ARS", "seed": 0, "total_timesteps": 2400, "env": env_kw,
           "ars": {"n_directions": 2, "top_directions": 1, "episode_s": 0.25,
                   "noise_std": 0.3, "step_size": 0.3},
           "eval": {"seeds": [900001], "speed_kmh": [300.0], "every_steps": 1000}}
    train(cfg, out_dir=str(tmp_path))
    meta = yaml.safe_load((tmp_path / "best_model.yaml").read_text())
    assert meta["algo"] == "ARS" and len(meta["validation"]) >= 2
    with open(tmp_path / "learning_curve.csv") as f:
        assert len(list(csv.DictReader(f))) == len(meta["validation"])
    final = LinearPolicy.load(tmp_path / "final_model.zip")
    assert np.abs(final.M).max() > 0  # it moved
    policy = PolicyController(tmp_path / "best_model.zip")
    kw = {k: v for k, v in env_kw.items() if k != "speed_range_kmh"}
    env = VerticalActiveSuspensionEnv(**kw, speed_kmh=300.0)
    obs, _ = env.reset(seed=0, options={"profile_seed": 11})
    forces, done = [], False
    while not done:
        obs, _, term, trunc, info = env.step(policy.model.predict(obs)[0])
        forces.append(np.asarray(info["actuator_force"]).reshape(2))
        done = term or trunc
    sc = env.unwrapped.core.scenario.replace(**{"control.control_rate_hz": 200.0})
    r = vtgym.simulate(sc, controller=LaggedActuator(policy, 1e4, 200.0), seed=11)
    n = int(round(0.005 / np.median(np.diff(r.arrays["t"]))))
    sim = r.actuator_force[n - 1::n][:len(forces)]
    assert np.max(np.abs(np.array(forces) - sim)) < 5.0  # N (the estimator's t = 0 sample)


SHIPPED_ARS = Path(__file__).resolve().parent.parent / "agents" / "pretrained" / "ars_vertical.zip"


@pytest.mark.parametrize("spectrum, speed, reference, share", [
    ("china_hsr", 300.0, "skyhook_acc", 0.8), ("german_low", 350.0, "skyhook", 0.9)])
def test_shipped_ars_policy_beats_the_tuned_classical_one(spectrum, speed, reference, share):
    """The shipped learned policy on a held-out seed (neither training, validation nor the
    benchmark's), 6 s, both vertical_v1 spectra: Wb a_w (3 points) below ``share`` of the
    tuned classical controller's behind the same lagged actuator (on the Chinese spectrum
    the best classical one, skyhook_acc; on the rough German one at 350 km/h the skyhook:
    the LQG is better there, the issue-27 gap), within the force and stroke limits, max P
    not above the reference's + 5 %."""
    import vtgym
    from vtgym.agents import LaggedActuator
    from vtgym.agents.benchmark import case_metrics
    from vtgym.agents.policy import PolicyController
    from vtgym.agents.registry import load_controller_specs, make_controller

    over = {"duration_s": 6.0, "control.control_rate_hz": 200.0, "speed_kmh": speed,
            "excitation.spectrum": spectrum}
    sc = vtgym.load_scenario("default", overrides=over)
    ref = make_controller(reference, load_controller_specs()[reference], sc)
    out = {}
    for name, ctl in (("reference", ref), ("ars", PolicyController(SHIPPED_ARS))):
        r = vtgym.simulate(sc, seed=77, controller=LaggedActuator(ctl, 1e4, 200.0))
        out[name] = case_metrics(r, 0.035)
    assert out["ars"]["weighted_rms_Wb_3pt"] < share * out["reference"]["weighted_rms_Wb_3pt"]
    assert out["ars"]["wheel_rail_force_max_N"] < 1.05 * out["reference"][
        "wheel_rail_force_max_N"]
    assert out["ars"]["actuator_force_peak_N"] <= 10.0e3 + 1e-6
    assert out["ars"]["stroke_use"] < 1.0


def test_env_variants_share_one_policy_and_each_draw_is_common_to_the_batch():
    """env_variants: each variant's kwargs over the env's, its episode_s the rollout's;
    the variants must give the policy the same spaces. A training draw fixes every
    randomised setting the env has (wheel-rail pair, curve radius), so every policy of a
    batch runs the same track (common random numbers)."""
    from types import SimpleNamespace

    from vtgym.agents.ars import _draw_options, env_variants

    cfg = {"env": {"scenario": "spatial", "episode_s": 10.0},
           "env_variants": [{}, {"scenario": "curve", "episode_s": 6.0}]}
    v = env_variants(cfg, 4.0)
    assert v == [{"scenario": "spatial", "episode_s": 4.0},
                 {"scenario": "curve", "episode_s": 6.0}]
    with pytest.raises(ValueError, match="env_variants must be a list of mappings"):
        env_variants({"env": {}, "env_variants": {"scenario": "curve"}}, 4.0)
    core = SimpleNamespace(_speed_nominal=300 / 3.6, cfg=SimpleNamespace(
        speed_range_kmh=(250.0, 350.0), contact_choices=({}, {"wheel_profile": "S1002"}),
        curve_radius_range_m=(5000.0, 7000.0)))
    rng = np.random.default_rng(1)
    draws = [_draw_options(rng, core, [None]) for _ in range(40)]
    assert {d["contact"] for d in draws} == {0, 1}
    assert all(5000.0 <= d["curve_radius_m"] <= 7000.0 and 250 <= d["speed_kmh"] <= 350
               and d["profile_seed"] >= 2**32 for d in draws)
    plain = SimpleNamespace(_speed_nominal=300 / 3.6, cfg=SimpleNamespace(
        speed_range_kmh=None, contact_choices=None, curve_radius_range_m=None))
    d = _draw_options(np.random.default_rng(1), plain, [None])
    assert set(d) == {"profile_seed", "speed_kmh"} and d["speed_kmh"] == pytest.approx(300)


def test_variants_with_different_spaces_are_refused(tmp_path):
    from vtgym.agents.train import train

    cfg = {"algo": "ARS", "seed": 0, "total_timesteps": 100,
           "env": {"scenario": "default", "control_dt_s": 0.005, "velocity_estimates": True},
           "env_variants": [{}, {"velocity_estimates": False}],
           "ars": {"n_directions": 1, "top_directions": 1, "episode_s": 0.1}}
    with pytest.raises(ValueError, match=r"env_variants\[1\] gives \d+ observations"):
        train(cfg, out_dir=str(tmp_path))


def test_log_cost_objective_scores_each_profile_by_its_ratio():
    """ars.objective log_cost: a 10 % lower cost scores the same gain on a smooth and on a
    rough profile (the benchmark's geometric mean of ratios), where the plain mean reward
    lets the rough one decide; an unknown objective is refused by name."""
    from vtgym.agents.ars import score

    smooth, rough = -1e-3, -1.0  # mean rewards per step (costs 1e-3 and 1)
    gain_smooth = score(0.9 * smooth, "log_cost") - score(smooth, "log_cost")
    gain_rough = score(0.9 * rough, "log_cost") - score(rough, "log_cost")
    assert gain_smooth == pytest.approx(gain_rough, rel=1e-12)
    assert gain_smooth == pytest.approx(-np.log(0.9), rel=1e-12)
    assert (score(0.9 * rough, "reward") - score(rough, "reward")) == pytest.approx(
        1000 * (score(0.9 * smooth, "reward") - score(smooth, "reward")), rel=1e-9)
    with pytest.raises(ValueError, match="ars.objective = 'ratio'; allowed: reward, log_cost"):
        check_ars_settings({"objective": "ratio"})


def test_ratio_to_reference_objective_scores_against_the_best_classical_run(tmp_path):
    """ars.objective ratio_to_reference: a rollout's cost over the least cost of the
    reference controllers on the same profile, log ratios above 0 weighed (1 + hinge)
    times; a policy equal to its best reference scores 0. A short run trains and
    validates with it; a reference without the objective (and the reverse) is refused."""
    from vtgym.agents.ars import ratio_score
    from vtgym.agents.train import train

    assert ratio_score(-2.0, -2.0, 2.0) == pytest.approx(0.0, abs=1e-15)
    assert ratio_score(-1.0, -2.0, 2.0) == pytest.approx(np.log(2.0))  # half the cost
    assert ratio_score(-4.0, -2.0, 2.0) == pytest.approx(-3 * np.log(2.0))  # twice
    with pytest.raises(ValueError, match="ratio_to_reference needs ars.references"):
        check_ars_settings({"objective": "ratio_to_reference"})
    with pytest.raises(ValueError, match="ratio_to_reference needs ars.references"):
        check_ars_settings({"references": ["lqg"]})
    with pytest.raises(ValueError, match=r"ars.references \['lqr', 'rl_ars'\]: not classical"
                                         r" controllers.*allowed: passive, skyhook"):
        check_ars_settings({"objective": "ratio_to_reference",
                            "references": ["lqr", "rl_ars", "lqg"]})
    env_kw = dict(scenario="default", speed_range_kmh=[250.0, 300.0], control_dt_s=0.005,
                  episode_s=0.3, velocity_estimates=True, actuator="lag",
                  base_controller="skyhook", residual_scale=0.5, w_wheel_load=0.0,
                  w_effort=0.0)
    cfg = {"algo": "ARS", "seed": 0, "total_timesteps": 600, "env": env_kw,
           "ars": {"n_directions": 2, "top_directions": 1, "episode_s": 0.25,
                   "noise_std": 0.1, "step_size": 0.1, "objective": "ratio_to_reference",
                   "references": ["skyhook", "lqg"]},
           "eval": {"seeds": [900001], "speed_kmh": [300.0], "every_steps": 300}}
    train(cfg, out_dir=str(tmp_path))
    meta = yaml.safe_load((tmp_path / "best_model.yaml").read_text())
    # the first validation is the base itself (M = 0): the skyhook, one of the references
    first = meta["validation"][0][1]
    assert first <= 1e-12 and np.isfinite(first)
    with open(tmp_path / "learning_curve.csv") as f:
        assert "validation_ratio_to_reference" in f.readline()


def test_gate_is_the_running_rms_of_its_observation_and_survives_save_and_load(tmp_path):
    """The gated policy's features [x, g x]: g the exponentially windowed RMS of x's gate
    entry (alternating +-c gives c from the first step; a step from c to 3c approaches 3c
    as 1 - (1 - alpha)^k), restarted by reset_episode; stored and loaded with the policy."""
    from vtgym.agents.ars import gate_settings

    n_obs, alpha = 3, 0.1
    M = np.zeros((1, 2 * n_obs))
    M[0, n_obs + 1] = 1.0  # the action is g x_1
    p = LinearPolicy(M, np.zeros(n_obs), np.ones(n_obs), gate_index=0, gate_alpha=alpha)
    for k in range(5):
        a, _ = p.predict(np.array([(-1) ** k * 0.2, 0.5, 0.0]))
        assert a[0] == pytest.approx(0.2 * 0.5, rel=1e-6)
    for k in range(1, 30):
        a, _ = p.predict(np.array([0.6, 0.5, 0.0]))
        ms = 0.36 - (0.36 - 0.04) * (1 - alpha) ** k
        assert a[0] == pytest.approx(np.sqrt(ms) * 0.5, rel=1e-6)
    p.save(tmp_path / "p.zip")
    q = LinearPolicy.load(tmp_path / "p.zip")
    assert (q.gate_index, q.gate_alpha) == (0, alpha)
    x = np.array([0.2, 0.5, 0.0])
    assert q.predict(x)[0][0] == pytest.approx(0.1, rel=1e-6)  # a fresh window: g = 0.2
    assert p.predict(x)[0][0] > 0.2  # p's window still remembers the 0.6 steps
    p.reset_episode()
    assert p.predict(x)[0][0] == pytest.approx(0.1, rel=1e-6)
    assert gate_settings(None, ["a"], 0.005) == (-1, 0.0, 0.0, 0.0)
    assert gate_settings({"observation": "b", "window_s": 2.0}, ["a", "b"], 0.005) == \
        (1, 0.0025, 0.0, 0.0)
    with pytest.raises(ValueError, match="allowed: the env's observation names a, b"):
        gate_settings({"observation": "c", "window_s": 2.0}, ["a", "b"], 0.005)
    with pytest.raises(ValueError, match="window_s = 0.001 must be >= the control step"):
        gate_settings({"observation": "a", "window_s": 0.001}, ["a"], 0.005)
    with pytest.raises(ValueError, match="ars.gate"):
        check_ars_settings({"gate": {"observation": "a"}})


def test_gated_policy_acts_alike_in_training_rollouts_and_in_the_env():
    """What ARS trains (the batched rollout) is what the stored policy does in the env
    (its predict, the window restarted at reset): the same mean reward to 1e-5 (the stored
    policy hands the env float32 actions, as SB3's do; the rollout float64 ones)."""
    from vtgym.agents.ars import gate_settings
    from vtgym.envs import VerticalActiveSuspensionEnv
    from vtgym.envs.core import EnvConfig, SuspensionCore

    kw = dict(control_dt_s=0.005, episode_s=0.3, velocity_estimates=True)
    core = SuspensionCore(EnvConfig.from_kwargs(**kw), n_envs=1)
    gate = gate_settings({"observation": "bogie_acc_front", "window_s": 0.05},
                         core.observation_names(), core.control_dt)
    options = {"profile_seed": 2**33 + 5, "speed_kmh": 300.0}
    stats = RunningStats(core.obs_dim)
    seen = []
    rollout(core, np.zeros((1, core.n_actuators, 2 * core.obs_dim)), stats, options, 60, 1.0,
            collect=seen, gate=gate)
    stats.update(np.concatenate(seen))
    M = 0.2 * np.random.default_rng(3).standard_normal((core.n_actuators, 2 * core.obs_dim))
    r_train = rollout(core, M[None], stats, options, 60, 1.0, gate=gate)[0]
    policy = LinearPolicy(M, stats.mean, stats.std, *gate)
    env = VerticalActiveSuspensionEnv(**kw, speed_kmh=300.0)
    obs, _ = env.reset(seed=0, options=options)
    policy.reset_episode()
    rewards, done = [], False
    while not done:
        obs, r, term, trunc, _ = env.step(policy.predict(obs)[0])
        rewards.append(r)
        done = term or trunc
    assert len(rewards) == 60
    assert np.mean(rewards) == pytest.approx(r_train, rel=1e-5)
    # and the gate matters: the same M without it acts otherwise
    r_ungated = rollout(core, M[None, :, :core.obs_dim], stats, options, 60, 1.0)[0]
    assert abs(r_ungated - r_train) > 1e-4 * abs(r_train)


def test_the_gate_reads_its_observation_uncentred():
    """The gate is the RMS of obs_i / std_i, not of the centred entry: a curvature that is
    0 on tangent track gates 0 there whatever the mean of the states visited."""
    M = np.zeros((1, 4))
    M[0, 3] = 1.0  # the action is g x_1
    p = LinearPolicy(M, np.array([0.7, 0.0]), np.array([2.0, 1.0]), gate_index=0,
                     gate_alpha=0.5)
    assert p.predict(np.array([0.0, 0.5]))[0][0] == 0.0
    p.reset_episode()
    assert p.predict(np.array([0.4, 0.5]))[0][0] == pytest.approx(0.2 * 0.5, rel=1e-6)


def test_a_split_gate_is_the_same_policies_with_the_two_laws_apart(tmp_path):
    """``gate.split``: features [(1 - g) x, g x], so the smooth law's gains act only where
    g < 1 and the rough law's only where g > 0. Any unsplit policy [A, B] on [x, g x] is
    the split one [A, A + B]; stored and loaded, it acts the same."""
    from vtgym.agents.ars import gate_settings

    gate = gate_settings({"observation": "a", "window_s": 0.01, "full_at": 1.0,
                          "zero_below": 0.2, "split": True}, ["a", "b"], 0.005)
    assert gate[4] is True
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(1, 2)), rng.normal(size=(1, 2))
    plain = LinearPolicy(np.hstack([A, B]), np.zeros(2), np.ones(2), *gate[:4])
    split = LinearPolicy(np.hstack([A, A + B]), np.zeros(2), np.ones(2), *gate)
    split.save(tmp_path / "s.zip")
    loaded = LinearPolicy.load(tmp_path / "s.zip")
    assert loaded.gate_split
    for level in (0.0, 0.1, 0.5, 0.9, 3.0):  # off, ramping, fully on
        obs = np.array([level, 0.3])
        for p in (plain, split, loaded):
            p.reset_episode()
        a = plain.predict(obs)[0]
        np.testing.assert_allclose(split.predict(obs)[0], a, rtol=1e-6)
        np.testing.assert_allclose(loaded.predict(obs)[0], a, rtol=1e-6)
    # where the gate is fully on, the smooth law's gains do nothing
    off = LinearPolicy(np.hstack([A, np.zeros((1, 2))]), np.zeros(2), np.ones(2), *gate)
    assert off.predict(np.array([3.0, 0.3]))[0][0] == 0.0
    with pytest.raises(ValueError, match="split"):
        gate_settings({"observation": "a", "window_s": 0.01, "split": True}, ["a"], 0.005)
    with pytest.raises(ValueError, match="split"):
        gate_settings({"observation": "a", "window_s": 0.01, "full_at": 1.0, "split": 1},
                      ["a"], 0.005)


def test_base_when_full_keeps_the_second_law_at_zero_through_the_search(tmp_path):
    """``gate.base_when_full`` (with ``split``): the search never moves the gated law, so
    where the gate is fully on the policy is its base; the first law moves."""
    from vtgym.agents.train import train

    env_kw = dict(scenario="default", speed_range_kmh=[250.0, 300.0], control_dt_s=0.005,
                  episode_s=0.5, actuator="lag", base_skyhook_Ns_per_m=3.2e6,
                  residual_scale=0.5, w_wheel_load=0.0)
    gate = {"observation": "bogie_acc_front", "window_s": 0.05, "zero_below": 0.1,
            "full_at": 0.5, "split": True, "base_when_full": True}
    cfg = {"algo": "ARS", "seed": 0, "total_timesteps": 1200, "env": env_kw,
           "ars": {"n_directions": 2, "top_directions": 1, "episode_s": 0.25,
                   "noise_std": 0.3, "step_size": 0.3, "gate": gate},
           "eval": {"seeds": [900001], "speed_kmh": [300.0], "every_steps": 1000}}
    train(cfg, out_dir=str(tmp_path))
    final = LinearPolicy.load(tmp_path / "final_model.zip")
    n = final.n_obs
    assert final.gate_split and np.abs(final.M[:, :n]).max() > 0
    assert np.all(final.M[:, n:] == 0.0)
    from vtgym.agents.ars import gate_settings

    with pytest.raises(ValueError, match="base_when_full needs split"):
        gate_settings({**gate, "split": False}, ["bogie_acc_front"], 0.005)


def test_each_variant_may_validate_on_its_own_episodes():
    """``env_variants[j].eval`` overrides the config's ``eval`` for that variant's
    validation (seeds, speeds, spectra, wheel-rail pairs), is not passed to the env, and
    an unknown key is refused by name."""
    from vtgym.agents.ars import env_variants, variant_eval

    cfg = {"env": {"episode_s": 10.0},
           "eval": {"seeds": [1, 2], "speed_kmh": [300.0, 350.0]},
           "env_variants": [{}, {"scenario": "curve",
                                 "eval": {"seeds": [5], "speed_kmh": [330.0], "contact": [0]}}]}
    assert variant_eval(cfg, 0) == ([1, 2], [300.0, 350.0], None, None)
    assert variant_eval(cfg, 1) == ([5], [330.0], None, [0])
    assert all("eval" not in kw for kw in env_variants(cfg, 4.0))
    cfg["env_variants"][1]["eval"]["speeds"] = [1.0]
    with pytest.raises(ValueError, match=r"env_variants\[1\].eval: unknown key"):
        variant_eval(cfg, 1)
