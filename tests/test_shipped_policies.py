"""Every shipped learned policy beats passive by at least 30 % on its primary ride axis
(vertical Wb a_w, spatial lateral Wd a_w; three points) on irregularity seeds it was never
trained, tuned, validated or benchmarked on (issue 27's rule: one that does not is
retrained or removed from agents/pretrained/, controllers.yaml and the suites)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vtgym.agents.benchmark import load_suite, run_benchmark
from vtgym.agents.registry import load_controller_specs

ROOT = Path(__file__).resolve().parents[1]
UNSEEN_SEEDS = (777001, 777002)  # below 2**32 (the training env's draws), none of the suites'
SUITE_OF_MODEL = {"vertical": "vertical_v1", "spatial": "spatial_v1"}
PRIMARY = {"vertical": "weighted_rms_Wb_3pt", "spatial": "weighted_rms_Wd_lateral_3pt"}


def shipped_policies():
    specs = load_controller_specs()
    return {name: spec for name, spec in specs.items() if spec.get("type") == "policy"}


def test_every_shipped_policy_file_is_listed_and_every_listed_one_is_shipped():
    listed = {(ROOT / spec["path"]).resolve() for spec in shipped_policies().values()}
    files = {p.resolve() for p in (ROOT / "agents" / "pretrained").glob("*.zip")}
    assert listed == files
    for suite_name in SUITE_OF_MODEL.values():
        suite = load_suite(suite_name)
        for name in suite.controllers:
            assert name in load_controller_specs(), (suite_name, name)


@pytest.mark.slow
def test_every_shipped_policy_beats_passive_by_30_percent_on_unseen_seeds():
    pytest.importorskip("stable_baselines3")
    specs = load_controller_specs()
    by_model = {}
    for name in shipped_policies():
        model = next(m for m, s in SUITE_OF_MODEL.items()
                     if name in load_suite(s).controllers)
        by_model.setdefault(model, []).append(name)
    assert by_model, "no shipped policy is in a suite"
    for model, names in by_model.items():
        suite = load_suite(SUITE_OF_MODEL[model])
        suite = replace(suite, seeds=UNSEEN_SEEDS, duration_s=8.0, plot_case={})
        cases = [r.name for r in suite.runs()][:3]
        rows = run_benchmark(suite, controllers=names, specs=specs, plots=False,
                             log=lambda *_: None, cases=cases)
        metric = PRIMARY[model]
        passive = {(r["speed_kmh"], r.get("spectrum", r.get("case")), r["seed"]): r[metric]
                   for r in rows if r["controller"] == "passive"}
        for name in names:
            ratio = [r[metric] / passive[(r["speed_kmh"], r.get("spectrum", r.get("case")),
                                          r["seed"])]
                     for r in rows if r["controller"] == name]
            assert len(ratio) == len(cases) * len(UNSEEN_SEEDS)
            assert np.exp(np.mean(np.log(ratio))) <= 0.7, (name, ratio)
