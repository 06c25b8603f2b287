"""Measure the passive vehicle's reward signals on a task's default scenario (the env's
normalisers).

``python -m agents.calibrate_reward [--model spatial] [--episodes 20]`` prints, per
normalised reward term of the model's task (vtgym/envs/tasks.py), the mean per control
step of the passive vehicle over seeded episodes, with the spread over the episodes;
``vtgym/envs/tasks.py`` holds the values (its ``defaults``).
"""

from __future__ import annotations

import argparse

import numpy as np

from vtgym.envs import ENV_IDS, EnvConfig, SuspensionCore
from vtgym.envs.tasks import task_for_model

ENV_MODELS = {kw["model"] for kw in ENV_IDS.values()}


def passive_terms(episodes: int = 20, seed: int = 0, model: str = "vertical",
                  **env_kwargs) -> dict:
    """{reference field: mean signal} and {reference field + "_per_episode": array}."""
    task = task_for_model(model)
    defaults = next(kw for kw in ENV_IDS.values() if kw["model"] == model)
    unit = {t.weight: (1.0 if t.reference else 0.0) for t in task.terms}
    unit.update({r: 1.0 for r in task.reference_fields})
    cfg = EnvConfig.from_kwargs(**{**defaults, **env_kwargs, **unit})
    core = SuspensionCore(cfg, n_envs=episodes)
    core.reset_envs(range(episodes), [np.random.default_rng(seed + i) for i in range(episodes)])
    values = {t.reference: [] for t in task.terms if t.reference}
    zero = np.zeros((episodes, core.n_actuators))
    for _ in range(core.episode_steps):
        _, _, _, _, info = core.step(zero)
        for t in task.terms:
            if t.reference:
                values[t.reference].append(-info[t.key])
    out = {}
    for ref, v in values.items():
        out[ref] = float(np.mean(v))
        out[ref + "_per_episode"] = np.mean(v, axis=0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="vertical", choices=sorted(ENV_MODELS),
                    help="the task's model")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.episodes < 1:
        ap.error(f"--episodes {args.episodes} must be >= 1")
    t = passive_terms(args.episodes, args.seed, args.model)
    for k, v in t.items():
        if not k.endswith("_per_episode"):
            e = t[k + "_per_episode"]
            print(f"{k}: {v:.4g}  (episodes: {e.min():.3g} .. {e.max():.3g})")


if __name__ == "__main__":
    main()
