"""The shipped RL policy: loads, runs in vtgym.simulate exactly as in the env, and is good."""

from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import vtgym  # noqa: E402
from vtgym.agents import LaggedActuator  # noqa: E402
from vtgym.agents.policy import PolicyController, load_policy_meta  # noqa: E402
from vtgym.envs import VerticalActiveSuspensionEnv  # noqa: E402
from vtgym.metrics import weighted_rms  # noqa: E402

SHIPPED = Path(__file__).resolve().parent.parent / "agents" / "pretrained" / "sac_vertical.zip"


@pytest.fixture(scope="module")
def policy():
    return PolicyController(SHIPPED)


def test_shipped_policy_has_its_metadata(policy):
    _, meta = load_policy_meta(SHIPPED)
    assert meta["algo"] == "SAC" and "command" in meta and meta["total_timesteps"] > 0
    assert meta["training_config"]["env"] == meta["env"]
    assert policy.control_dt == pytest.approx(0.005)


def test_policy_in_simulate_equals_the_policy_in_the_env(policy):
    """The measurement-dict wrapper rebuilds the env's observation exactly: the same
    actions, hence the same forces, on the same profile."""
    kw = {k: v for k, v in policy.meta["env"].items() if k != "speed_range_kmh"}
    kw.update(speed_kmh=300.0, episode_s=1.0)
    env = VerticalActiveSuspensionEnv(**kw)
    obs, _ = env.reset(seed=0, options={"profile_seed": 99})
    forces, observations, done = [], [obs], False
    while not done:
        action, _ = policy.model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        forces.append(np.asarray(info["actuator_force"]).reshape(2))
        observations.append(obs)
        done = term or trunc
    sc = env.unwrapped.core.scenario.replace(**{"control.control_rate_hz": 200.0})
    r = vtgym.simulate(sc, controller=LaggedActuator(policy, 1e4, 200.0), seed=99)
    n = int(round(0.005 / np.median(np.diff(r.arrays["t"]))))
    sim = r.actuator_force[n - 1::n][:len(forces)]
    assert np.max(np.abs(np.array(forces) - sim)) < 1e-3  # N, on forces of kN


def test_shipped_policy_improves_ride_within_limits(policy):
    sc_over = {"duration_s": 6.0, "control.control_rate_hz": 200.0, "speed_kmh": 300.0}
    passive = vtgym.simulate("default", seed=31, overrides=sc_over)
    rl = vtgym.simulate("default", seed=31, overrides=sc_over,
                        controller=LaggedActuator(policy, 1e4, 200.0))
    assert np.all(np.isfinite(rl.actuator_force))
    assert np.max(np.abs(rl.actuator_force)) <= 1e4 + 1e-9
    aw = [weighted_rms(x.carbody_acc, 1e4, "Wb") for x in (passive, rl)]
    assert aw[1] < 0.8 * aw[0]
    assert np.max(np.abs(rl.secondary_stroke)) < 0.035


def test_policy_refuses_a_wrong_control_rate(policy):
    with pytest.raises(ValueError, match="control_rate_hz"):
        vtgym.simulate("default", duration=0.1, controller=policy)  # the scenario's 500 Hz


def test_missing_or_malformed_metadata_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        PolicyController(tmp_path / "none.zip")
    z = tmp_path / "p.zip"
    z.write_bytes(SHIPPED.read_bytes())
    with pytest.raises(FileNotFoundError, match="metadata"):
        PolicyController(z)
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({"env": {}}))
    with pytest.raises(ValueError, match="algo"):
        PolicyController(z)


SPATIAL = SHIPPED.with_name("sac_spatial.zip")


def test_spatial_policy_in_simulate_equals_the_policy_in_the_env():
    """The spatial policy (six actuators, curve preview) through the measurement dict: the
    same forces as in the env, on a curve scenario whose preview is not zero."""
    from vtgym.envs import ActiveSuspensionEnv

    over = {"curve.start_m": 20.0, "curve.transition_in_m": 100.0, "curve.radius_m": 6000.0}
    kw = {k: v for k, v in load_policy_meta(SPATIAL)[1]["env"].items()
          if k != "speed_range_kmh"}
    kw.update(speed_kmh=300.0, episode_s=0.6, scenario="curve", track="rigid", overrides=over)
    env = ActiveSuspensionEnv(**kw)
    sc = env.core.scenario
    policy = PolicyController(SPATIAL, scenario=sc)
    assert policy.models == ("spatial",)
    obs, _ = env.reset(seed=0, options={"profile_seed": 7})
    forces, done = [], False
    while not done:
        action, _ = policy.model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        forces.append(np.asarray(info["actuator_force"]))
        done = term or trunc
    assert np.abs(obs[env.observation_names.index("curvature_ahead_200m")]) > 0.5
    r = vtgym.simulate(sc, controller=LaggedActuator(policy, 1e4, 200.0), seed=7)
    n = int(round(0.005 / np.median(np.diff(r.arrays["t"]))))
    sim = r.arrays["actuator_force"][n - 1::n][:len(forces)]
    assert np.max(np.abs(np.array(forces) - sim)) < 1e-3  # N, on forces of kN


def test_residual_policy_observing_its_base_in_simulate_equals_the_env(tmp_path):
    """observe_base_command: the observation ends with the base controller's command for
    the coming step (force / limit), and the stored residual policy rebuilds it in
    vtgym.simulate exactly (same base called once per step, same forces)."""
    import stable_baselines3 as sb3
    import torch

    kw = dict(scenario="default", speed_kmh=300.0, control_dt_s=0.005, episode_s=0.5,
              velocity_estimates=True, actuator="lag", base_controller="lqg",
              residual_scale=0.2, observe_base_command=True)
    env = VerticalActiveSuspensionEnv(**kw)
    names = env.unwrapped.core.observation_names()
    assert names[-2:] == ["base_command_front", "base_command_rear"]
    model = sb3.TD3("MlpPolicy", env, seed=3, device="cpu",
                    policy_kwargs={"net_arch": [16]})
    with torch.no_grad():  # a residual that visibly depends on the base's command
        model.actor.mu[0].weight.mul_(5.0)
    model.save(tmp_path / "res.zip")
    (tmp_path / "res.yaml").write_text(yaml.safe_dump({"algo": "TD3", "env": kw}))
    policy = PolicyController(tmp_path / "res.zip")

    obs, _ = env.reset(seed=0, options={"profile_seed": 7})
    forces, bases, residuals, done = [], [], [], False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        bases.append(obs[-2:] * env.unwrapped.core.force_limit)
        residuals.append(action)
        obs, _, term, trunc, info = env.step(action)
        forces.append(np.asarray(info["actuator_force"]).reshape(2))
        done = term or trunc
    assert np.max(np.abs(bases)) > 500.0  # the LQG's command is observed
    assert np.std(np.asarray(residuals)) > 0.01  # and the residual is not constant
    sc = env.unwrapped.core.scenario.replace(**{"control.control_rate_hz": 200.0})
    r = vtgym.simulate(sc, controller=LaggedActuator(policy, 1e4, 200.0), seed=7)
    n = int(round(0.005 / np.median(np.diff(r.arrays["t"]))))
    sim = r.actuator_force[n - 1::n][:len(forces)]
    assert np.max(np.abs(np.array(forces) - sim)) < 1e-3
    with pytest.raises(vtgym.ConfigError, match="observe_base_command needs a base"):
        VerticalActiveSuspensionEnv(observe_base_command=True)
