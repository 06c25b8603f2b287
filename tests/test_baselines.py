"""agents/baselines.py: the table's ratios are geometric means over the cases of the
policy's mean over the seeds against the shipped benchmark rows, and bad options are
refused by name before anything trains."""

from __future__ import annotations

import numpy as np
import pytest

from vtgym.agents import baselines


def test_ratios_are_geometric_means_against_the_shipped_rows():
    cfg = baselines.load_config(baselines.DEFAULT_CONFIG)
    e = cfg["envs"]["vertical"]
    refs = baselines.case_references(e)
    assert set(refs) == set(e["score"]["cases"])
    # the shipped rows, by hand: passive on german_low 350 km/h, first 2 seeds; the best
    # classical there is the scheduled skyhook_acc_lqg (vertical_v1 version 3; the LQG before)
    rows = [r for r in baselines.reference_rows("vertical_v1")
            if r["spectrum"] == "german_low" and r["speed_kmh"] == 350.0
            and r["seed"] in (20260001, 20260002)]
    passive = np.mean([r["weighted_rms_Wb_3pt"] for r in rows if r["controller"] == "passive"])
    assert refs["german_low_350kmh"][0] == pytest.approx(passive, rel=1e-12)
    assert refs["german_low_350kmh"][2] == "skyhook_acc_lqg"
    # a run at half passive's a_w on one case and the best classical's on the other
    (p1, b1, _), (p2, b2, _) = (refs[c] for c in e["score"]["cases"])
    c1, c2 = e["score"]["cases"]
    run = {"env": "vertical", "algo": "PPO", "seed": 0, "budget_steps": 10, "wall_s": 1.0,
           "validation_best": -0.5,
           "score": [{"case": c1, "value": 0.5 * p1}, {"case": c1, "value": 0.5 * p1},
                     {"case": c2, "value": b2}, {"case": c2, "value": b2}]}
    cfg["algos"], cfg["envs"] = ["PPO"], {"vertical": e}
    (t,) = baselines.summarise([run], cfg)
    assert t["vs_passive"][0] == pytest.approx(np.sqrt(0.5 * b2 / p2), rel=1e-12)
    assert t["vs_best_classical"][0] == pytest.approx(np.sqrt(0.5 * p1 / b1), rel=1e-12)
    assert "| vertical | PPO | 10 |" in baselines.markdown([t], cfg, "here")


@pytest.mark.parametrize("argv, message", [
    (["--algos", "DQN"], "--algos ['DQN']; allowed: PPO, SAC, TD3, ARS"),
    (["--envs", "train"], "--envs ['train']; allowed: vertical, spatial"),
    (["--budget-scale", "0"], "--budget-scale = 0.0 must be > 0"),
    (["--workers", "0"], "--workers = 0 must be >= 1"),
])
def test_bad_options_are_refused_by_name(argv, message, capsys, tmp_path):
    assert baselines.main(argv + ["--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_a_subset_rerun_keeps_the_other_rows_whose_config_is_unchanged(tmp_path):
    """--algos PPO after a change of PPO's settings: the table keeps the other algorithms'
    runs of the same config, and drops a run whose config no longer matches."""
    import json

    cfg = baselines.load_config(baselines.DEFAULT_CONFIG)
    env = next(iter(cfg["envs"]))

    def run(algo, seed, rc=None):
        return {"env": env, "algo": algo, "seed": seed,
                "run_config": rc if rc is not None else json.loads(json.dumps(
                    baselines.run_config(cfg, env, algo, seed, 1.0)))}

    stale = run("SAC", 1, rc={"algo": "SAC", "total_timesteps": 1})
    runs = [run("ARS", 0), run("SAC", 0), stale, run("PPO", 0)]
    path = tmp_path / "baselines.json"
    path.write_text(json.dumps({"runs": runs}))
    kept = baselines.kept_runs(path, cfg, 1.0, {(env, "PPO", 0)})
    assert [(r["algo"], r["seed"]) for r in kept] == [("ARS", 0), ("SAC", 0)]
    assert baselines.kept_runs(tmp_path / "none.json", cfg, 1.0, set()) == []
