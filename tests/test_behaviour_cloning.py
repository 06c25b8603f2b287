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
    gate = (-1, 0.0)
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
