"""The env's reward says what the benchmark says (issue 27): on fixed seeds, the mean
reward per step of passive and the suite's classical controllers, each built for the
env's scenario and run through ``ControllerPolicy``, ranks them as the shipped suite's
primary metric does on the matching cases (docs/benchmarks/: vertical_v1's China HSR
300 km/h, the env's default scenario; spatial_v1's tangent cases, about the spatial env's
300 km/h). The spatial reward also counts the vertical ride (w_ride_vertical 0.3), which
the suite's primary metric (lateral Wd) does not: the vertical skyhook scores above
passive there and is left out of the lateral ranking (the suite reports Wb beside)."""

import json
from pathlib import Path

import numpy as np
import pytest

from vtgym.agents.controllers import ControllerPolicy
from vtgym.agents.registry import load_controller_specs, make_controller
from vtgym.envs import ActiveSuspensionEnv

ROOT = Path(__file__).resolve().parents[1]
SEEDS = (11, 12)


def env_ranking(model: str, names, **kw) -> list:
    specs = load_controller_specs()
    env = ActiveSuspensionEnv(model=model, episode_s=5.0, control_dt_s=0.005, **kw)
    core = env.unwrapped.core
    score = {}
    for name in names:
        per_seed = []
        for seed in SEEDS:
            env.reset(seed=seed)
            policy = (None if name == "passive" else
                      ControllerPolicy(make_controller(name, specs[name], core.scenario)))
            if policy is not None:
                policy.reset(seed)
            rewards = []
            while True:
                a = (np.zeros(env.action_space.shape, np.float32) if policy is None
                     else policy(env))
                _, r, term, trunc, _ = env.step(a)
                rewards.append(r)
                if term or trunc:
                    break
            assert not term, (name, seed)
            per_seed.append(np.mean(rewards))
        score[name] = float(np.mean(per_seed))
    return sorted(names, key=lambda n: -score[n]), score


def suite_ranking(suite: str, metric: str, names, keep) -> list:
    doc = json.loads((ROOT / "docs" / "benchmarks" / suite / "benchmark.json").read_text())
    rows = [r for r in doc["rows"] if keep(r) and r["controller"] in names]
    mean = {n: np.mean([r[metric] for r in rows if r["controller"] == n]) for n in names}
    return sorted(names, key=lambda n: mean[n]), mean


@pytest.mark.slow
def test_the_vertical_reward_ranks_as_vertical_v1():
    names = ["passive", "groundhook", "skyhook", "lqg", "skyhook_acc", "skyhook_acc_lqg"]
    by_reward, score = env_ranking("vertical", names)
    by_suite, mean = suite_ranking(
        "vertical_v1", "weighted_rms_Wb_3pt", names,
        lambda r: r["spectrum"] == "china_hsr" and r["speed_kmh"] == 300.0)
    assert by_reward == by_suite, (score, mean)


@pytest.mark.slow
def test_the_spatial_reward_ranks_the_lateral_controllers_as_spatial_v1():
    names = ["passive", "lateral_skyhook", "modal_skyhook", "lqg_lateral", "lqg_lateral_strokes",
             "lqg_lateral_strokes_modal_skyhook"]
    by_reward, score = env_ranking("spatial", names, scenario="spatial")
    by_suite, mean = suite_ranking(
        "spatial_v1", "weighted_rms_Wd_lateral_3pt", names,
        lambda r: r["case"].startswith("tangent_"))
    assert by_reward == by_suite, (score, mean)
