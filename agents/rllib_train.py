"""RLlib training (new API stack) over vtgym's native vector envs:
``python -m agents.train --backend rllib --config configs/agents/ppo_rllib_vertical.yaml
[--address ray://host:10001]``.

Each env runner builds its envs with ``gym.make_vec`` through
:func:`vtgym.envs.rllib.env_creator` (``gym_env_vectorize_mode="vector_entry_point"``):
``num_envs_per_env_runner`` runs in one compiled kernel, next-step autoreset. Without
``--address`` Ray starts locally on the machine's cores (``ray.init(num_cpus=...)``); with
one it joins that cluster (``ray start --head`` prints the address). Workers run numba and
torch on ``threads_per_worker`` threads (default 1) and load the kernels from numba's
on-disk cache (compiled once, by the first process that needs them).

Validation, as ``agents.train`` does for SB3: every ``eval.every_steps`` env steps the
deterministic policy is exported and scored on the validation seeds on the driver; the
best is kept as ``<out_dir>/best_model.zip`` with its ``.yaml`` (``algo: RLLIB_PPO`` or
``RLLIB_SAC``): the actor MLP's weights, ``obs -> action`` (PPO: the Gaussian's mean,
clipped to [-1, 1]; SAC: tanh of the mean, its squashed Gaussian's deterministic action;
RLlib's own ``explore=False`` for SAC takes the mean unsquashed), which
``agents.policy.PolicyController`` runs with numpy alone (no Ray, no torch), so
``vtgym benchmark`` rows and ``vtgym.simulate`` take it. RLlib checkpoints
(``algo.save``) go to ``<out_dir>/checkpoint`` every ``checkpoint_every_steps`` and at the
end. Learning curves as agents.train's.

Config keys (besides ``algo``, ``seed``, ``total_timesteps``, ``env``, ``eval``,
``out_dir``): ``rllib.num_env_runners`` (0: sample on the driver), ``rllib.
num_envs_per_env_runner``, ``rllib.rollout_fragment_length``, ``rllib.training`` (kwargs of
``AlgorithmConfig.training``), ``rllib.model`` (``fcnet_hiddens``, ``fcnet_activation``...),
``rllib.threads_per_worker``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import yaml

RLLIB_ALGOS = ("PPO", "SAC")

__all__ = ["RLLIB_ALGOS", "train_rllib", "export_policy", "MLPPolicy",
           "check_rllib_settings", "init_ray"]

_KNOWN = {"num_env_runners", "num_envs_per_env_runner", "rollout_fragment_length", "training",
          "model", "threads_per_worker"}


def check_rllib_settings(algo: str, s: dict) -> dict:
    """The ``rllib`` section with defaults, refused by name before Ray starts."""
    if algo not in RLLIB_ALGOS:
        raise ValueError(f"algo = {algo!r} with backend rllib; allowed: "
                         f"{', '.join(RLLIB_ALGOS)}")
    unknown = set(s) - _KNOWN
    if unknown:
        raise ValueError(f"rllib: unknown key(s) {', '.join(sorted(unknown))}; allowed: "
                         f"{', '.join(sorted(_KNOWN))}")
    out = {"num_env_runners": 1, "num_envs_per_env_runner": 8, "rollout_fragment_length":
           "auto", "training": {}, "model": {}, "threads_per_worker": 1, **s}
    for key in ("num_env_runners", "num_envs_per_env_runner", "threads_per_worker"):
        v = out[key]
        low = 0 if key == "num_env_runners" else 1
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ValueError(f"rllib.{key} = {v!r} must be a whole number >= {low}")
    r = out["rollout_fragment_length"]
    if r != "auto" and (isinstance(r, bool) or not isinstance(r, int) or r < 1):
        raise ValueError(f"rllib.rollout_fragment_length = {r!r} must be 'auto' or a whole "
                         f"number >= 1")
    for key in ("training", "model"):
        if not isinstance(out[key], dict):
            raise ValueError(f"rllib.{key} must be a mapping, got {out[key]!r}")
    return out


def init_ray(address: str | None = None, threads_per_worker: int = 1, num_cpus=None):
    """``ray.init`` on a cluster (``address``) or locally on the machine's cores, with the
    workers' thread settings; a no-op if Ray is already up."""
    import ray

    from vtgym.envs.rllib import worker_env_vars

    if ray.is_initialized():
        return
    env = {"env_vars": worker_env_vars(threads_per_worker)}
    if address:
        ray.init(address=address, runtime_env=env, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus or os.cpu_count(), include_dashboard=False,
                 runtime_env=env, log_to_driver=False)


def _algo_config(algo: str, s: dict, env_kwargs: dict, seed: int):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.algorithms.sac import SACConfig
    from ray.tune.registry import register_env

    from vtgym.envs.rllib import env_creator

    register_env("vtgym", env_creator)
    cfg = (PPOConfig() if algo == "PPO" else SACConfig())
    cfg = (cfg.environment("vtgym", env_config=dict(env_kwargs))
           .env_runners(num_env_runners=s["num_env_runners"],
                        num_envs_per_env_runner=s["num_envs_per_env_runner"],
                        gym_env_vectorize_mode="vector_entry_point",
                        rollout_fragment_length=s["rollout_fragment_length"],
                        num_cpus_per_env_runner=1)
           .learners(num_learners=0)
           .debugging(seed=seed, log_level="ERROR")
           .framework("torch"))
    if s["training"]:
        cfg = cfg.training(**s["training"])
    if s["model"]:
        cfg = cfg.rl_module(model_config=dict(s["model"]))
    return cfg


_ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, 0.0),
                "SiLU": lambda x: x / (1.0 + np.exp(-x)), "Identity": lambda x: x}


def _policy_layers(rl_module) -> list:
    """The actor of RLlib's default PPO or SAC module as [(name, params)]: its encoder's
    and its pi head's Linear layers and activations, in order."""
    import torch

    if hasattr(rl_module, "pi_encoder"):  # SAC
        parts = [rl_module.pi_encoder, rl_module.pi]
    elif hasattr(getattr(rl_module, "encoder", None), "actor_encoder"):  # PPO
        parts = [rl_module.encoder.actor_encoder, rl_module.pi]
    else:
        raise ValueError(f"cannot export {type(rl_module).__name__}: only RLlib's default "
                         f"PPO and SAC modules (an MLP actor)")
    layers = []
    for part in parts:
        for m in part.modules():
            kind = type(m).__name__
            if isinstance(m, torch.nn.Linear):
                layers.append(("Linear", (m.weight.detach().double().numpy().copy(),
                                          m.bias.detach().double().numpy().copy())))
            elif kind in _ACTIVATIONS:
                layers.append((kind, None))
            elif not list(m.children()) and kind not in ("Dropout",):
                raise ValueError(f"cannot export a {kind} layer of the policy")
    return layers


def export_policy(rl_module, algo: str, n_obs: int, n_act: int, path) -> Path:
    """The deterministic policy ``obs -> action`` as numpy arrays (an ``.npz`` archive under
    the policy's ``.zip`` name, as ARS's): the actor MLP's layers; PPO's action the
    Gaussian's mean clipped to [-1, 1] (what RLlib's env-side connector does), SAC's tanh
    of the mean (its squashed Gaussian's). Runs with numpy alone."""
    layers = _policy_layers(rl_module)
    arrays = {"kinds": np.array([k for k, _ in layers]), "algo": np.array(algo),
              "n_obs": np.array(n_obs), "n_act": np.array(n_act)}
    for i, (_, params) in enumerate(layers):
        if params is not None:
            arrays[f"W{i}"], arrays[f"b{i}"] = params
    path = Path(path)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


class MLPPolicy:
    """A policy exported by :func:`export_policy`: ``predict(obs) -> (action, None)``."""

    def __init__(self, layers, algo: str, n_obs: int, n_act: int):
        self.layers, self.algo, self.n_obs, self.n_act = layers, algo, n_obs, n_act

    @classmethod
    def load(cls, path) -> MLPPolicy:
        with np.load(path) as z:
            kinds = [str(k) for k in z["kinds"]]
            layers = [(k, (z[f"W{i}"], z[f"b{i}"]) if k == "Linear" else None)
                      for i, k in enumerate(kinds)]
            return cls(layers, str(z["algo"]), int(z["n_obs"]), int(z["n_act"]))

    def predict(self, obs, deterministic: bool = True):
        x = np.asarray(obs, float)
        single = x.ndim == 1
        x = x.reshape(-1, self.n_obs)
        for kind, params in self.layers:
            x = x @ params[0].T + params[1] if kind == "Linear" else _ACTIVATIONS[kind](x)
        mean = x[:, :self.n_act]
        a = np.tanh(mean) if self.algo == "SAC" else np.clip(mean, -1.0, 1.0)
        return (a[0] if single else a).astype(np.float32), None


def train_rllib(cfg: dict, steps: int, out: Path, config_path: str | None, evaluate,
                write_learning_curve, address: str | None = None) -> Path:
    """RLlib PPO or SAC on the config's env (``agents.train --backend rllib``)."""
    algo_name = str(cfg["algo"]).upper()
    s = check_rllib_settings(algo_name, dict(cfg.get("rllib") or {}))
    seed = int(cfg.get("seed", 0))
    env_kwargs = dict(cfg.get("env", {}))
    from vtgym.envs.core import EnvConfig, SuspensionCore

    probe = SuspensionCore(EnvConfig.from_kwargs(**env_kwargs), n_envs=1)  # refuses bad env
    n_obs, n_act = probe.obs_dim, probe.n_actuators
    del probe
    from .train import eval_settings

    seeds, speeds, spectra, every = eval_settings(cfg)
    ckpt_every = int(cfg.get("checkpoint_every_steps", 10**12))
    init_ray(address, s["threads_per_worker"])
    import torch

    torch.manual_seed(seed)
    torch.set_num_threads(s["threads_per_worker"])
    algo = _algo_config(algo_name, s, env_kwargs, seed).build_algo()
    t0 = time.time()
    history, curve, train_means = [], [], []
    best, n_done, next_eval, next_ckpt = -np.inf, 0, every, ckpt_every
    tag = f"RLLIB_{algo_name}"

    def module():
        return algo.get_module()

    def write_meta():
        meta = {"algo": tag, "seed": seed, "total_timesteps": steps,
                "wall_time_s": time.time() - t0, "env": env_kwargs, "training_config": cfg,
                "validation": history, "backend": "rllib", "n_obs": n_obs, "n_act": n_act,
                "command": f"python -m agents.train --backend rllib --config "
                           f"{config_path or '<config.yaml>'} --seed {seed}"}
        (out / "best_model.yaml").write_text(yaml.safe_dump(json.loads(json.dumps(meta))))

    def validate():
        nonlocal best
        export_policy(module(), algo_name, n_obs, n_act, out / "last_model.zip")
        policy = MLPPolicy.load(out / "last_model.zip")
        score = evaluate(policy, env_kwargs, seeds, speeds, spectra)
        history.append((n_done, score))
        curve.append((n_done, time.time() - t0, score,
                      float(np.mean(train_means)) if train_means else float("nan")))
        train_means.clear()
        if score > best:
            best = score
            (out / "last_model.zip").replace(out / "best_model.zip")
            write_meta()
        write_learning_curve(curve, out, f"RLlib {algo_name}, seed {seed}")
        print(f"[rllib {algo_name}] {n_done:9d} steps  {time.time() - t0:7.0f} s  "
              f"validation reward/step {score:+.4f}  (best {best:+.4f})", flush=True)

    try:
        while n_done < steps:
            result = algo.train()
            runners = result.get("env_runners", {})
            n_done = int(runners.get("num_env_steps_sampled_lifetime", n_done))
            ret, length = runners.get("episode_return_mean"), runners.get("episode_len_mean")
            if ret is not None and length:
                train_means.append(float(ret) / float(length))
            if n_done >= next_eval:
                validate()
                next_eval += every
            if n_done >= next_ckpt:
                algo.save(str((out / "checkpoint").resolve()))
                next_ckpt += ckpt_every
        if not history or history[-1][0] != n_done:
            validate()
        algo.save(str((out / "checkpoint").resolve()))
    finally:
        algo.stop()
    write_meta()
    print(f"[rllib {algo_name}] done: {n_done} steps in {time.time() - t0:.0f} s; best "
          f"validation reward/step {best:+.4f}; saved {out / 'best_model.zip'}")
    return out / "best_model.zip"
