"""Tune the classical controllers' gains on the tuning seeds (never the benchmark's):
``python -m agents.tune [--suite vertical_v1] [--seeds 1001,1002]``.

Each candidate runs the suite's scenarios (spectra x speeds) on the tuning seeds through
the benchmark runner. The ride controllers minimise the mean weighted car-body acceleration
(Wb, three points) relative to passive, subject to the suite's constraints: the maximum
wheel-rail force and dP/P no more than 5 % above passive in any scenario and the stroke
inside the bump stops (a violated candidate is ranked after every admissible one). The
groundhook is tuned for the dynamic wheel load (max dP/P), its purpose. Prints the sweep
and writes the best gains to ``<out>/tuned.yaml``.

``--backend ray [--address ...]``: each family is a Ray Tune grid search (one trial per
candidate, one CPU each; the passive runs once on the driver), ranked by the same rule.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from .benchmark import load_suite, run_benchmark, summary

TUNING_SEEDS = (1001, 1002, 1003)
SAFETY_MARGIN = 0.05

# family: (base spec, {gain: candidate values}, objective)
SWEEPS = {
    "skyhook": ({"type": "skyhook", "velocity": "estimated", "highpass_hz": 0.2},
                {"c_sky_Ns_per_m": [2e5, 4e5, 8e5, 1.6e6, 3.2e6, 6.4e6]}, "ride"),
    "groundhook": ({"type": "groundhook", "velocity": "estimated", "highpass_hz": 2.0},
                   {"c_gnd_Ns_per_m": [5e3, 1e4, 2e4, 5e4]}, "wheel_load"),
    "hybrid": ({"type": "hybrid", "velocity": "estimated", "highpass_hz": 0.2},
               {"c_sky_Ns_per_m": [8e5, 3.2e6], "damper_compensation": [0.0, 1.0],
                "c_gnd_Ns_per_m": [1e4, 5e4]}, "ride"),
    "lqg": ({"type": "lqg"}, {"r_force": [1e-3, 1e-2, 1e-1], "q_stroke": [0.01, 0.1, 1.0]},
            "ride"),
    # the PD on the car body's absolute motion: skyhook plus acceleration feedback
    "skyhook_acc": ({"type": "skyhook", "velocity": "estimated", "highpass_hz": 0.2},
                    {"c_sky_Ns_per_m": [1.6e6, 3.2e6, 6.4e6],
                     "acc_feedback_kg": [0.0, 5e3, 1e4, 2e4, 3e4, 4e4]}, "ride"),
}


def candidates(family: str):
    base, grid, _ = SWEEPS[family]
    keys = list(grid)
    for values in itertools.product(*(grid[k] for k in keys)):
        spec = dict(base)
        spec.update(dict(zip(keys, values, strict=True)))
        yield "_".join(f"{k.split('_')[0]}{v:g}" for k, v in zip(keys, values, strict=True)), spec


def score(s: dict, objective: str) -> tuple:
    """(violates constraints, objective): lexicographic, lower is better."""
    bad = (s["wheel_rail_force_max_N_worst"] > SAFETY_MARGIN
           or s["wheel_load_reduction_worst"] > SAFETY_MARGIN or s["stroke_use_max"] >= 1.0)
    if objective == "wheel_load":
        return (False, s["wheel_load_reduction"])
    return (bool(bad), s["weighted_rms_Wb_3pt"])


def tune(suite, families, seeds, log=print) -> dict:
    suite = replace(suite, seeds=tuple(seeds))
    best = {}
    for fam in families:
        specs = {"passive": {"type": "passive"}}
        specs.update({f"{fam}:{tag}": spec for tag, spec in candidates(fam)})
        rows = run_benchmark(suite, list(specs), specs, out_dir=None, log=lambda *_: None)
        summ = summary(rows, list(specs))
        ranked = sorted((n for n in specs if n != "passive"),
                        key=lambda n: score(summ[n], SWEEPS[fam][2]))
        log(f"\n{fam}: objective {SWEEPS[fam][2]} (mean change against passive; safety "
            f"figures worst scenario)")
        for n in ranked:
            d = summ[n]
            log(f"  {n:<36s} a_w {100 * d['weighted_rms_Wb_3pt']:+6.1f} %  max P "
                f"{100 * d['wheel_rail_force_max_N_worst']:+5.1f} %  dP/P mean "
                f"{100 * d['wheel_load_reduction']:+5.1f} % worst "
                f"{100 * d['wheel_load_reduction_worst']:+5.1f} %  stroke "
                f"{d['stroke_use_max']:.2f}" + ("  (violates)" if score(
                    d, "ride")[0] and SWEEPS[fam][2] == "ride" else ""))
        best[fam] = {k: v for k, v in specs[ranked[0]].items()}
        log(f"  best: {best[fam]}")
    return best


def _candidate_rows(suite, name: str, spec: dict) -> list[dict]:
    """The benchmark rows of one candidate on every scenario of the suite (serially)."""
    from .benchmark import run_pair

    rows = []
    for run in suite.runs():
        rows.extend(run_pair(suite, run, name, spec)[0])
    return rows


def _trial(config, suite=None, family=None, passive_rows=None):
    """One Ray Tune trial: a candidate's rows and its summary against passive."""
    from ray import tune as ray_tune

    base, grid, _ = SWEEPS[family]
    spec = dict(base)
    spec.update({k: config[k] for k in grid})
    name = f"{family}:" + "_".join(f"{k.split('_')[0]}{config[k]:g}" for k in grid)
    rows = _candidate_rows(suite, name, spec)
    summ = summary(passive_rows + rows, ["passive", name])[name]
    ray_tune.report({"name": name, **{k: float(v) for k, v in summ.items()
                                      if isinstance(v, (int, float, np.floating))}})


def tune_ray(suite, families, seeds, log=print, address=None, storage=None) -> dict:
    """:func:`tune` as Ray Tune grid searches (one trial per candidate, one CPU each), the
    passive runs once on the driver; the same ranking and the same best gains."""
    from ray import tune as ray_tune

    from .ray_backend import ray_executor

    ray_executor(address)  # starts (or joins) Ray with the workers' thread settings
    suite = replace(suite, seeds=tuple(seeds))
    passive = _candidate_rows(suite, "passive", {"type": "passive"})
    best = {}
    for fam in families:
        base, grid, objective = SWEEPS[fam]
        tuner = ray_tune.Tuner(
            ray_tune.with_resources(
                ray_tune.with_parameters(_trial, suite=suite, family=fam, passive_rows=passive),
                {"cpu": 1}),
            param_space={k: ray_tune.grid_search(list(v)) for k, v in grid.items()},
            tune_config=ray_tune.TuneConfig(max_concurrent_trials=0),
            run_config=ray_tune.RunConfig(name=f"vtgym_tune_{fam}", verbose=0,
                                          storage_path=storage))
        results = tuner.fit()
        summ, specs = {}, {}
        for r in results:
            m = r.metrics
            summ[m["name"]] = m
            spec = dict(base)
            spec.update({k: r.config[k] for k in grid})
            specs[m["name"]] = spec
        # in the serial sweep's order, so ties rank the same
        order = [f"{fam}:{tag}" for tag, _ in candidates(fam)]
        ranked = sorted(order, key=lambda n: score(summ[n], objective))
        log(f"\n{fam} (Ray Tune, {len(ranked)} trials): objective {objective}")
        for n in ranked:
            d = summ[n]
            log(f"  {n:<36s} a_w {100 * d['weighted_rms_Wb_3pt']:+6.1f} %  max P "
                f"{100 * d['wheel_rail_force_max_N_worst']:+5.1f} %  dP/P worst "
                f"{100 * d['wheel_load_reduction_worst']:+5.1f} %  stroke "
                f"{d['stroke_use_max']:.2f}")
        best[fam] = specs[ranked[0]]
        log(f"  best: {best[fam]}")
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", default=None, help="benchmark suite (default vertical_v1)")
    ap.add_argument("--seeds", default=",".join(map(str, TUNING_SEEDS)),
                    help="comma-separated tuning seeds (never the suite's)")
    ap.add_argument("--families", default=",".join(SWEEPS), help="which sweeps")
    ap.add_argument("--out", default="runs/tune")
    ap.add_argument("--backend", choices=("serial", "ray"), default="serial",
                    help="serial (default) or ray: each family a Ray Tune grid search, one "
                         "trial per candidate (the ray extra); the same best gains")
    ap.add_argument("--address", metavar="ray://HOST:PORT",
                    help="with --backend ray: the cluster (default: a local Ray)")
    args = ap.parse_args(argv)
    if args.address and args.backend != "ray":
        raise SystemExit("--address needs --backend ray")
    suite = load_suite(args.suite)
    seeds = [int(s) for s in args.seeds.split(",")]
    clash = set(seeds) & set(suite.seeds)
    if clash:
        raise SystemExit(f"tuning seeds {sorted(clash)} are benchmark seeds: refused")
    fams = args.families.split(",")
    unknown = [f for f in fams if f not in SWEEPS]
    if unknown:
        raise SystemExit(f"unknown families {unknown}; allowed: {', '.join(SWEEPS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.backend == "ray":
        best = tune_ray(suite, fams, seeds, address=args.address,
                        storage=str((out / "ray_tune").resolve()))
    else:
        best = tune(suite, fams, seeds)
    (out / "tuned.yaml").write_text(yaml.safe_dump(
        {k: {kk: (float(vv) if isinstance(vv, (float, np.floating)) else vv)
             for kk, vv in v.items()} for k, v in best.items()}, sort_keys=False))
    print(f"\nwrote {out / 'tuned.yaml'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
