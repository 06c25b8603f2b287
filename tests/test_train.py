"""agents/train.py: learning curves and the validation history (on a tiny Pendulum run
through the module's env seams: the training loop, not vtgym's physics, is under test)."""

from __future__ import annotations

import csv
import importlib

import numpy as np
import pytest


def test_learning_curve_csv_and_png_follow_the_validation_history(monkeypatch, tmp_path):
    pytest.importorskip("stable_baselines3")
    gym = pytest.importorskip("gymnasium")
    import yaml
    from stable_baselines3.common.vec_env import DummyVecEnv

    T = importlib.import_module("vtgym.agents.train")

    def pendulum(**kw):
        return gym.make("Pendulum-v1", max_episode_steps=5)

    monkeypatch.setattr(T, "_make_vec_env", lambda n, seed, **kw: DummyVecEnv([pendulum] * n))
    monkeypatch.setattr(T, "_make_eval_env", pendulum)
    cfg = {"algo": "SAC", "total_timesteps": 60, "n_envs": 2, "seed": 0,
           "algo_kwargs": {"learning_starts": 10, "batch_size": 8, "buffer_size": 100},
           "eval": {"seeds": [1], "speed_kmh": [300.0], "every_steps": 20}}
    T.train(cfg, out_dir=str(tmp_path))
    meta = yaml.safe_load((tmp_path / "best_model.yaml").read_text())
    with open(tmp_path / "learning_curve.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["steps"]) for r in rows] == [v[0] for v in meta["validation"]]
    assert len(rows) == 3
    assert np.allclose([float(r["validation_reward_per_step"]) for r in rows],
                       [v[1] for v in meta["validation"]])
    # Pendulum's reward is <= 0 and episodes of 5 steps finish between validations
    train = [float(r["training_reward_per_step"]) for r in rows]
    assert all(np.isfinite(train)) and all(t <= 0 for t in train)
    assert (tmp_path / "learning_curve.png").stat().st_size > 1000
