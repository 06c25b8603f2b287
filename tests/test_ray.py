"""The Ray backend (the ``ray`` extra; skipped without it): RLlib PPO and SAC on both envs
through the native vector envs, the exported policy in vtgym.simulate, the benchmark fanned
out as Ray tasks (the same table as the serial run), Ray Tune gain sweeps (the same best
gains as the serial sweep)."""

from dataclasses import replace

import numpy as np
import pytest
import yaml

ray = pytest.importorskip("ray")
pytest.importorskip("ray.rllib")

from conftest import assert_benchmark_tables_agree  # noqa: E402

import vtgym  # noqa: E402
from agents import train as train_mod  # noqa: E402
from agents.benchmark import load_suite, run_benchmark  # noqa: E402
from agents.policy import PolicyController  # noqa: E402
from agents.ray_backend import ray_executor  # noqa: E402
from agents.registry import load_controller_specs  # noqa: E402

pytestmark = pytest.mark.slow

SHORT_ENV = {"episode_s": 0.5, "control_dt_s": 0.005, "speed_range_kmh": [250.0, 300.0],
             "velocity_estimates": True}


@pytest.fixture(scope="module")
def local_ray():
    from agents.rllib_train import init_ray

    init_ray(None, 1, num_cpus=2)
    yield
    ray.shutdown()


def _tiny_suite(seeds=(20260001,), speeds=(300.0,)):
    suite = load_suite("vertical_v1")
    return replace(suite, seeds=tuple(seeds), speeds_kmh=tuple(speeds), duration_s=5.5,
                   spectra=suite.spectra[:1], plot_case={})


def test_benchmark_on_ray_is_the_serial_table(local_ray):
    """Two runs per controller fanned out as Ray tasks (one-CPU workers, one BLAS thread):
    every number of every row is the serial run's, to 1e-9. (Bit for bit where both load
    the kernels from numba's cache; a process that compiled them fresh, as this one may
    have, differs at ~1e-12: fast-math reassociation differs between freshly linked and
    cache-loaded code: conftest.assert_benchmark_tables_agree.)"""
    suite = _tiny_suite(seeds=(20260001, 20260002))
    specs = load_controller_specs()
    names = ["skyhook", "lqg"]
    serial = run_benchmark(suite, names, specs, out_dir=None, log=lambda *_: None)
    fanned = run_benchmark(suite, names, specs, out_dir=None, log=lambda *_: None,
                           executor=ray_executor())
    assert len(serial) == 3 * 2
    assert_benchmark_tables_agree(serial, fanned)


def _train(tmp_path, algo, env, extra_rllib=None, steps=600):
    cfg = {"algo": algo, "backend": "rllib", "seed": 0, "total_timesteps": steps,
           "env": env,
           "rllib": {"num_env_runners": 1, "num_envs_per_env_runner": 4,
                     "rollout_fragment_length": 50 if algo == "PPO" else 1,
                     "model": {"fcnet_hiddens": [16, 16]},
                     "training": ({"train_batch_size": 200, "minibatch_size": 100,
                                   "num_epochs": 1} if algo == "PPO" else
                                  {"train_batch_size_per_learner": 32,
                                   "num_steps_sampled_before_learning_starts": 100,
                                   "replay_buffer_config": {
                                       "type": "PrioritizedEpisodeReplayBuffer",
                                       "capacity": 5000}}),
                     **(extra_rllib or {})},
           "eval": {"seeds": [900001], "speed_kmh": [300.0], "every_steps": 10**9}}
    return train_mod.train(cfg, out_dir=str(tmp_path / algo.lower()))


def test_rllib_ppo_trains_on_the_native_vector_env_and_its_policy_runs_in_simulate(
        local_ray, tmp_path):
    path = _train(tmp_path, "PPO", SHORT_ENV)
    meta = yaml.safe_load(path.with_suffix(".yaml").read_text())
    assert meta["algo"] == "RLLIB_PPO" and meta["validation"]
    assert (path.parent / "checkpoint" / "rllib_checkpoint.json").is_file()
    # the exported policy is the RLlib module's deterministic action
    import torch
    from ray.rllib.core.rl_module.rl_module import RLModule

    module = RLModule.from_checkpoint(
        path.parent / "checkpoint" / "learner_group" / "learner" / "rl_module" /
        "default_policy")
    pc = PolicyController(path)
    x = torch.randn(7, meta["n_obs"])
    ref = torch.clamp(module.forward_inference({"obs": x})["action_dist_inputs"][:, :2],
                      -1, 1).detach().numpy()
    got, _ = pc.model.predict(x.numpy())
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-7)
    # and it drives vtgym.simulate like any controller (at its training rate)
    r = vtgym.simulate("default", duration=0.2, controller=pc, seed=1,
                       overrides={"control.control_rate_hz": 200.0})
    assert np.all(np.isfinite(r.arrays["actuator_force"]))
    assert np.abs(r.arrays["actuator_force"]).max() > 0
    # and a benchmark row, as a controllers.yaml entry of type policy
    specs = {"passive": {"type": "passive"}, "rl_rllib": {"type": "policy", "path": str(path)}}
    rows = run_benchmark(_tiny_suite(), ["rl_rllib"], specs, log=lambda *_: None)
    assert [r["controller"] for r in rows] == ["passive", "rl_rllib"]
    assert np.isfinite(rows[1]["weighted_rms_Wb_3pt"])


def test_rllib_sac_trains_on_the_spatial_env(local_ray, tmp_path):
    env = {"model": "spatial", "scenario": "spatial_rigid", **SHORT_ENV}
    path = _train(tmp_path, "SAC", env, steps=300)
    meta = yaml.safe_load(path.with_suffix(".yaml").read_text())
    assert meta["algo"] == "RLLIB_SAC"
    pc = PolicyController(path)
    a, _ = pc.model.predict(np.zeros(meta["n_obs"], np.float32))
    assert a.shape == (6,) and np.all(np.abs(a) <= 1.0)


def test_tune_on_ray_finds_the_serial_sweeps_best_gains(local_ray, tmp_path):
    from agents import tune as tune_mod

    suite = _tiny_suite()
    sweeps = dict(tune_mod.SWEEPS)
    tune_mod.SWEEPS = {"skyhook": (sweeps["skyhook"][0],
                                   {"c_sky_Ns_per_m": [4e5, 3.2e6]}, "ride")}
    try:
        serial = tune_mod.tune(suite, ["skyhook"], [1001], log=lambda *_: None)
        on_ray = tune_mod.tune_ray(suite, ["skyhook"], [1001], log=lambda *_: None,
                                   storage=str(tmp_path / "ray_tune"))
    finally:
        tune_mod.SWEEPS = sweeps
    assert on_ray == serial


def test_rllib_settings_are_refused_by_name_before_ray_starts():
    from agents.rllib_train import check_rllib_settings

    with pytest.raises(ValueError, match="algo = 'TD3' with backend rllib"):
        check_rllib_settings("TD3", {})
    with pytest.raises(ValueError, match="rllib.num_envs_per_env_runner = 0 must be"):
        check_rllib_settings("PPO", {"num_envs_per_env_runner": 0})
    with pytest.raises(ValueError, match="unknown key.*num_workers"):
        check_rllib_settings("PPO", {"num_workers": 2})
