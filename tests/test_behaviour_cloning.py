"""agents/behaviour_cloning.py: the DAgger warm start recovers a teacher that is linear in
the observation, labels with the teacher's own command, and refuses bad settings by name."""

from __future__ import annotations

import numpy as np
import pytest

from vtgym.agents.ars import RunningStats, gate_settings, policy_features, rollout
from vtgym.agents.behaviour_cloning import check_warm_start, clone_teachers

TEACHER = {"type": "skyhook", "c_sky_Ns_per_m": 4.0e5, "velocity": "estimated",
           "highpass_hz": 0.2}


def _core(n_envs=4, **kw):
    from vtgym.envs.core import EnvConfig, SuspensionCore

    return SuspensionCore(EnvConfig.from_kwargs(
        control_dt_s=0.005, episode_s=3.0, velocity_estimates=True, base_controller="passive",
        **kw), n_envs=n_envs)


def test_dagger_recovers_the_skyhook_from_the_velocity_estimates():
    """A vertical skyhook on a passive base: u = -c v_est, v_est the leaky-integrated
    car-body acceleration, which the env observes (velocity_estimates, the skyhook's 0.2 Hz
    corner): linear in the observation, so the fit must find the teacher's gains (-c / F_max
    on each velocity estimate, to 1 %, and nothing else: every other gain below 2 % of it)
    and the cloned policy must ride as the teacher does on a profile neither saw (mean
    reward within 1 %; passive is 30 % off). The gain is one that does not saturate the
    actuator here (a label at the limit only bounds the gain)."""
    core = _core()
    stats = RunningStats(core.obs_dim)
    stats.update(core.reset_envs(range(core.n_envs)))
    gate = (-1, 0.0, 0.0, 0.0)
    settings = check_warm_start({"teachers": [TEACHER], "dagger_iterations": 2,
                                 "rollouts": 1, "ridge": 1e-9}, 1)
    M = clone_teachers([core], [600], settings, stats,
                       lambda obs, ms: policy_features(obs, stats, gate, ms),
                       np.random.default_rng(0))
    names = core.observation_names()
    gains = M / stats.std  # per observation unit
    own = [names.index("carbody_vel_est_front"), names.index("carbody_vel_est_rear")]
    scale = core.obs_layout.velocity_scale[0]  # the observation: velocity / scale (m/s)
    expected = -TEACHER["c_sky_Ns_per_m"] * scale / float(core.force_limit)
    for j, k in enumerate(own):
        assert gains[j, k] == pytest.approx(expected, rel=0.01)
        others = np.delete(gains[j], k)
        assert np.abs(others).max() < 0.02 * abs(expected)
    # closed loop on a fresh profile: the student as the policy, the teacher as the base
    from vtgym.envs.core import EnvConfig, SuspensionCore

    options = {"profile_seed": 2**33 + 7, "speed_kmh": 300.0}
    policy = np.zeros((1, core.n_actuators, core.obs_dim))
    policy[0] = M
    r_student = rollout(core, np.repeat(policy, core.n_envs, axis=0), stats, options, 200,
                        1.0)[0]
    kw = dict(control_dt_s=0.005, episode_s=1.0, velocity_estimates=True)
    ref = {name: SuspensionCore(EnvConfig.from_kwargs(base_controller=spec, **kw), n_envs=1)
           for name, spec in (("teacher", TEACHER), ("passive", "passive"))}
    r = {name: rollout(c, np.zeros((1, c.n_actuators, c.obs_dim)), RunningStats(c.obs_dim),
                       options, 200, 1.0)[0] for name, c in ref.items()}
    assert r_student == pytest.approx(r["teacher"], rel=0.01)
    assert abs(r["passive"] - r["teacher"]) > 0.3 * abs(r["teacher"])


def test_a_gated_warm_start_fits_the_gated_features():
    """With ``ars.gate`` the fit is on [x, g x]: twice the features, and the warm start
    a policy the gated rollout runs."""
    core = _core(n_envs=2)
    stats = RunningStats(core.obs_dim)
    stats.update(core.reset_envs(range(core.n_envs)))
    gate = gate_settings({"observation": "bogie_acc_front", "window_s": 0.05},
                         core.observation_names(), core.control_dt)
    settings = check_warm_start({"teachers": ["skyhook"], "dagger_iterations": 1}, 1)
    M = clone_teachers([core], [60], settings, stats,
                       lambda obs, ms: policy_features(obs, stats, gate, ms),
                       np.random.default_rng(1))
    assert M.shape == (core.n_actuators, 2 * core.obs_dim)
    assert np.all(np.isfinite(M)) and np.abs(M).max() > 0


@pytest.mark.parametrize("ws, match", [
    ({"teachers": ["skyhook", "lqg"]}, "one controller"),
    ({"teachers": ["nonesuch"]}, "not classical controllers"),
    ({"teachers": ["rl_ars"]}, "not classical controllers"),
    ({"teachers": ["skyhook"], "dagger_iterations": 0}, "dagger_iterations"),
    ({"teachers": ["skyhook"], "rollouts": 1.5}, "rollouts"),
    ({"teachers": ["skyhook"], "ridge": -1}, "ridge"),
    ({"teachers": ["skyhook"], "epochs": 3}, "must be a mapping with teachers"),
])
def test_warm_start_settings_are_checked_by_name(ws, match):
    with pytest.raises(ValueError, match=match):
        check_warm_start(ws, 1)


def test_gated_labels_teach_the_teacher_as_the_gate_switches_it_on():
    """``gated_labels``: each label is the teacher's residual times the policy's own gate
    weight, so that base + w (teacher - base) is what the gated part learns. With the
    gate on the (constant) speed observation at twice its value, w = 0.5 throughout: the
    policy's gain on each velocity estimate (its plain and gated features together) is
    half the teacher's."""
    from vtgym.agents.ars import gate_weight

    core = _core(n_envs=2)
    names = core.observation_names()
    stats = RunningStats(core.obs_dim)
    obs0 = core.reset_envs(range(core.n_envs))
    stats.update(obs0)
    speed_obs = float(obs0[0, names.index("speed")])
    gate = gate_settings({"observation": "speed", "window_s": 0.05,
                          "full_at": 2.0 * speed_obs}, names, core.control_dt)
    settings = check_warm_start({"teachers": [TEACHER], "dagger_iterations": 2,
                                 "gated_labels": True, "ridge": 1e-9}, 1)
    M = clone_teachers([core], [600], settings, stats,
                       lambda obs, ms: policy_features(obs, stats, gate, ms),
                       np.random.default_rng(2), lambda ms: gate_weight(ms, *gate[2:]))
    n = core.obs_dim
    gains = (M[:, :n] + 0.5 * M[:, n:]) / stats.std  # the action per observation unit
    scale = core.obs_layout.velocity_scale[0]
    expected = -TEACHER["c_sky_Ns_per_m"] * scale / float(core.force_limit)
    for j, name in enumerate(("carbody_vel_est_front", "carbody_vel_est_rear")):
        assert gains[j, names.index(name)] == pytest.approx(0.5 * expected, rel=0.01)


def test_a_saturating_gate_switches_between_its_two_laws(tmp_path):
    """``gate.full_at``: the weight is min(1, RMS of the observation itself / full_at): 0
    where the observation is 0, 1 from full_at on, linear between; stored with the policy."""
    from vtgym.agents.ars import LinearPolicy

    n_obs = 2
    M = np.zeros((1, 2 * n_obs))
    M[0, n_obs + 1] = 1.0  # the action is w x_1
    for level, w in ((0.0, 0.0), (0.3, 0.5), (0.6, 1.0), (1.2, 1.0)):
        p = LinearPolicy(M, np.zeros(n_obs), 3.0 * np.ones(n_obs), gate_index=0,
                         gate_alpha=0.1, gate_full_at=0.6)
        a, _ = p.predict(np.array([level, 0.9]))
        assert a[0] == pytest.approx(w * 0.3, abs=1e-7)  # x_1 = 0.9 / 3
    p.save(tmp_path / "p.zip")
    assert LinearPolicy.load(tmp_path / "p.zip").gate_full_at == 0.6
    with pytest.raises(ValueError, match="full_at = -1 must be > 0"):
        gate_settings({"observation": "a", "window_s": 1.0, "full_at": -1}, ["a"], 0.005)


def test_a_bad_teacher_is_refused_before_any_rollout():
    """``checked_warm_start`` builds each teacher once for its variant's scenario: a spec
    with an unknown parameter, or gated labels without a saturating gate, fail at once,
    naming the key."""
    from vtgym.agents.ars import checked_warm_start

    core = _core(n_envs=1)
    with pytest.raises(ValueError, match=r"warm_start.teachers\[0\]"):
        checked_warm_start({"teachers": [{"type": "skyhook", "c_sky_Ns_per_m": 1e5,
                                          "no_such_gain": 1.0}]}, [core], (-1, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="gated_labels needs a saturating ars.gate"):
        checked_warm_start({"teachers": [TEACHER], "gated_labels": True}, [core],
                           (0, 0.1, 0.0, 0.0))
    assert checked_warm_start({"teachers": [TEACHER]}, [core], (-1, 0.0, 0.0, 0.0))
