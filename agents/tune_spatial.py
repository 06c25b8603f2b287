"""Tune the spatial model's classical controllers on the tuning seeds (never the benchmark's):
``python -m agents.tune_spatial [--families ...] [--seeds 1001,1002] [--out FILE]``.

Cases: ``spatial_rigid`` (hs_passenger on rigid track, China high-speed spectrum) at 300 and
350 km/h, ``--duration`` s (6), each tuning seed; the controller runs at 200 Hz (the
benchmark's rate) behind the benchmark's actuator (:class:`agents.controllers.LaggedActuator`:
15 Hz first-order lag, 1e6 N/s rate limit, saturated at the scenario's
``control.actuator_force_limit_N``, 10 kN), as ``agents.benchmark.run_case`` does.

Objective (lateral families): the change of the Wd-weighted lateral car-body acceleration
against passive, the quadratic mean over the three points (centre, above the front and the
rear bogie: the benchmark's "3 pts"), averaged over the cases; the vertical skyhook's: the
Wb-weighted vertical one likewise; the combined controller's: the sum of both. Constraints,
in every case: max Q/P (``derailment_coefficient``) and the wheelset lateral force H at most
5 % above passive's, the lateral stroke inside the 0.04 m bump stops; the vertical family
also max dP/P +5 % and the vertical stroke inside 0.035 m (the vertical suite's limit); the
lateral families also a curve (the spatial_v1 benchmark's curve case: the ``curve``
preset with R 5500 m, 175 mm cant, 590 m transitions at 350 km/h, 88 mm cant deficiency,
here on rigid track; the first tuning seed), where the skyhooks' lateral stroke must stay
within ``CURVE_STROKE_MARGIN_M`` (5 mm) of passive's (the estimator must keep the
actuators from fighting the quasi-static curving load) and the LQG's off the bump stops
(``CURVE_BUMP_STOP_ONLY``); the LQG also its design model's least-damped mode with control
at least as damped as without (overall, to ``DAMPING_TOL``,
and the car body's least-damped mode no less damped than the passive car body's). The
lateral families read the vehicle's accelerometers with the line data's a_u (``velocity:
accelerometer``; the LQG's ``accelerometers: vehicle``).

Selection: the best objective among the admissible candidates. Where no candidate of a
lateral family meets the +5 % on Q/P and H (a lateral actuator's reaction acts on the
bogie: every lateral controller raised them, by 6-25 % of passive's small values on the
rigid track), the lateral families share the smallest allowance of ``MARGINS`` (+10, 15,
20 ... %) at which each has an admissible candidate, so that they compare; the record
states it (``lateral_margin``). The vertical family keeps +5 %. The combined controller
(``modal_skyhook_vertical``) is the chosen modal skyhook with the chosen vertical skyhook.

Recorded as well (not in the objective): the Wd acceleration at the floor,
``FLOOR_BELOW_CG_M`` below the car body's centre of gravity (``a_y - h * roll''``: the
model's lateral accelerometer channel sits at the centre of gravity, where the car body's
roll is not felt), and the actuator forces.

Check of the chosen gains: the ballasted track (scenario ``spatial``, 300 km/h, the first
tuning seed) against passive.

Writes the sweep record (``--out``, default ``configs/agents/spatial_sweeps.yaml``).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

import vtgym
from vtgym.config import load_scenario
from vtgym.metrics import weighted_rms

from .controllers import LaggedActuator
from .registry import make_controller

TUNING_SEEDS = (1001, 1002)
BENCHMARK_SEEDS = (20260001, 20260002, 20260003)  # never tuned on
SPEEDS_KMH = (300.0, 350.0)
BASE_SCENARIO = "spatial_rigid"
BALLASTED_SCENARIO = "spatial"
DURATION_S = 6.0
CONTROL_RATE_HZ = 200.0
ACTUATOR_BANDWIDTH_HZ = 15.0
ACTUATOR_RATE_LIMIT_N_PER_S = 1.0e6
SAFETY_MARGIN = 0.05
LATERAL_STROKE_LIMIT_M = 0.04
VERTICAL_STROKE_LIMIT_M = 0.035
FLOOR_BELOW_CG_M = 0.7
DAMPING_TOL = 1e-4  # the LQG's closed-loop least damping ratio may be this much below
# the Q/P and H allowance over passive: SAFETY_MARGIN where a candidate meets it; if not,
# the lateral families share the smallest of these at which each has an admissible one
MARGINS = (SAFETY_MARGIN, 0.10, 0.15, 0.20, 0.25, 0.30)
CURVE_STROKE_MARGIN_M = 0.005  # skyhook families: curve stroke at most passive's + this
# families held to the bump stops alone in the curve: the LQG, whose tangent-track design
# model takes the transitions' quasi-static drift for dynamics (about +7 mm, see the record)
CURVE_BUMP_STOP_ONLY = ("lqg_lateral",)
# the spatial_v1 benchmark's curve case (R 5500 m, 175 mm cant, 590 m transitions, 350 km/h:
# 88 mm cant deficiency, a_u 0.57 m/s^2), on rigid track (about half the run time)
CURVE_OVERRIDES = {"model": "spatial", "track": "rigid", "speed_kmh": 350.0, "duration_s": 12.0,
                   "curve.radius_m": 5500.0, "curve.start_m": 10.0}
REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "configs" / "agents" / "spatial_sweeps.yaml"

# family: (base spec, {gain: candidate values}, objective)
SWEEPS = {
    "lateral_skyhook": ({"type": "lateral_skyhook", "velocity": "accelerometer"},
                        {"c_sky_Ns_per_m": [3e5, 1e6, 3e6], "highpass_hz": [0.2, 0.5, 1.0]},
                        "lateral"),
    "modal_skyhook": ({"type": "modal_skyhook", "velocity": "accelerometer"},
                      {"c_sway_Ns_per_m": [3e5, 1e6], "c_yaw_Ns_per_m": [3e6, 1e7],
                       "highpass_hz": [0.5, 1.0]}, "lateral"),
    "spatial_vertical_skyhook": ({"type": "spatial_skyhook", "velocity": "estimated",
                                  "highpass_hz": 0.2},
                                 {"c_sky_Ns_per_m": [1.6e6, 3.2e6, 6.4e6, 1.28e7]}, "vertical"),
    "lqg_lateral": ({"type": "lqg_lateral", "accelerometers": "vehicle", "q_velocity": 1.0},
                    {"r_force": [0.01, 0.1], "q_roll": [0.3, 1.0, 3.0]}, "lateral"),
}
COMBINED = "modal_skyhook_vertical"  # chosen modal + chosen vertical skyhook
FAMILIES = (*SWEEPS, COMBINED)


# ------------------------------------------------------------------------------ runs
def tuning_scenario(speed_kmh: float, base: str = BASE_SCENARIO, duration_s: float = DURATION_S,
                    overrides: dict | None = None):
    over = {"speed_kmh": float(speed_kmh), "duration_s": float(duration_s),
            "control.control_rate_hz": CONTROL_RATE_HZ}
    over.update(overrides or {})
    return load_scenario(base, overrides=over)


def _beyond_if_undefined(metric) -> float:
    """A safety index's value, +inf where it has none (Q/P with a wheel off the rail,
    ``Metric.undefined``): beyond any limit, so the run ranks and gates as failed."""
    return math.inf if metric.value is None else metric.value


def lagged(controller, scenario):
    """The benchmark's actuator around a controller (None: the passive vehicle)."""
    if controller is None:
        return None
    return LaggedActuator(controller, scenario.control.actuator_force_limit_N,
                          scenario.control.control_rate_hz, ACTUATOR_BANDWIDTH_HZ,
                          ACTUATOR_RATE_LIMIT_N_PER_S)


def case_figures(result) -> dict:
    """The figures of one spatial run (plain floats)."""
    a = result.arrays
    fs = 1.0 / float(np.median(np.diff(a["t"])))
    m = result.metrics()
    lat = a["carbody_lateral_acc"]
    floor = lat - FLOOR_BELOW_CG_M * a["carbody_roll_acc"][:, None]
    vert = [a["carbody_acc"], a["carbody_acc_front"], a["carbody_acc_rear"]]
    u = a["actuator_force"]

    def q3(xs, w):
        return math.sqrt(np.mean([weighted_rms(x, fs, w) ** 2 for x in xs]))

    return {
        "aw_Wd_lateral_3pt": q3([lat[:, k] for k in range(3)], "Wd"),
        "aw_Wd_floor_3pt": q3([floor[:, k] for k in range(3)], "Wd"),
        "aw_Wb_vertical_3pt": q3(vert, "Wb"),
        "derailment_coefficient_max": _beyond_if_undefined(m["derailment_coefficient"]),
        "wheelset_lateral_force_max_kN": m["wheelset_lateral_force"].value / 1e3,
        "wheelset_lateral_force_limit_kN": m["wheelset_lateral_force"].limit / 1e3,
        "wheel_load_reduction_max": m["wheel_load_reduction"].value,
        "lateral_stroke_max_m": float(np.max(np.abs(a["secondary_lateral_stroke"]))),
        "vertical_stroke_max_m": float(np.max(np.abs(a["secondary_stroke"]))),
        "lateral_force_rms_kN": float(np.sqrt(np.mean(u[:, :2] ** 2))) / 1e3,
        "lateral_force_peak_kN": float(np.max(np.abs(u[:, :2]))) / 1e3,
        "vertical_force_rms_kN": float(np.sqrt(np.mean(u[:, 2:] ** 2))) / 1e3,
        "vertical_force_peak_kN": float(np.max(np.abs(u[:, 2:]))) / 1e3,
    }


def run_cases(name: str, spec: dict, cases, info: dict | None = None) -> list[dict]:
    """Each case (scenario, seed) with the controller of ``spec`` (built once per scenario);
    with ``info``, an LQG's damping ratios per speed go there."""
    out = []
    built = {}
    for sc, seed in cases:
        key = id(sc)
        if key not in built:
            ctl = None if spec["type"] == "passive" else make_controller(name, spec, sc)
            built[key] = ctl
            if info is not None and hasattr(ctl, "damping_ratios"):
                info.setdefault("damping", {})[f"{sc.speed_kmh:g}"] = damping_summary(ctl)
        # every physics step: case_figures weights and peaks the record itself
        r = vtgym.simulate(sc, controller=lagged(built[key], sc), seed=int(seed),
                           record_hz="physics")
        row = {"speed_kmh": float(sc.speed_kmh), "seed": int(seed), "scenario": sc.name}
        row.update(case_figures(r))
        out.append(row)
    return out


def damping_summary(ctl) -> dict:
    """The LQG's least damping ratios (design model at its speed), plain floats."""
    d = ctl.damping_ratios()

    def part(x):
        g = x.get("by_group", {})
        return {"damping_ratio": x["damping_ratio"], "frequency_hz": x["frequency_hz"],
                "carbody_damping_ratio": (g.get("carbody") or {}).get("damping_ratio"),
                "carbody_frequency_hz": (g.get("carbody") or {}).get("frequency_hz"),
                "running_gear_damping_ratio": (g.get("running_gear") or {}).get(
                    "damping_ratio")}

    return {"open_loop": part(d["open_loop"]), "closed_loop": part(d["closed_loop"])}


def damping_ok(damping: dict) -> bool:
    """With control at least as damped as without: overall (to DAMPING_TOL) and the car
    body's least-damped mode no worse than the passive car body's."""
    for d in damping.values():
        ol, cl = d["open_loop"], d["closed_loop"]
        if cl["damping_ratio"] < ol["damping_ratio"] - DAMPING_TOL:
            return False
        if (cl["carbody_damping_ratio"] or 0.0) < (ol["carbody_damping_ratio"] or 0.0):
            return False
    return True


# ------------------------------------------------------------------------------ scoring
def summarise(rows: list[dict], passive: list[dict]) -> dict:
    """Changes against passive, case by case: the mean (ride) and the worst (safety)."""
    def rel(k):
        return [r[k] / p[k] - 1.0 for r, p in zip(rows, passive, strict=True)]

    return {
        "aw_Wd_lateral_change": float(np.mean(rel("aw_Wd_lateral_3pt"))),
        "aw_Wd_floor_change": float(np.mean(rel("aw_Wd_floor_3pt"))),
        "aw_Wb_vertical_change": float(np.mean(rel("aw_Wb_vertical_3pt"))),
        "derailment_coefficient_change_worst": float(max(rel("derailment_coefficient_max"))),
        "wheelset_lateral_force_change_worst": float(max(rel("wheelset_lateral_force_max_kN"))),
        "wheel_load_reduction_change_worst": float(max(rel("wheel_load_reduction_max"))),
        "derailment_coefficient_max": float(max(r["derailment_coefficient_max"] for r in rows)),
        "wheelset_lateral_force_max_kN": float(max(r["wheelset_lateral_force_max_kN"]
                                                   for r in rows)),
        "lateral_stroke_max_m": float(max(r["lateral_stroke_max_m"] for r in rows)),
        "vertical_stroke_max_m": float(max(r["vertical_stroke_max_m"] for r in rows)),
        "lateral_force_rms_kN": float(np.mean([r["lateral_force_rms_kN"] for r in rows])),
        "lateral_force_peak_kN": float(max(r["lateral_force_peak_kN"] for r in rows)),
        "vertical_force_rms_kN": float(np.mean([r["vertical_force_rms_kN"] for r in rows])),
        "vertical_force_peak_kN": float(max(r["vertical_force_peak_kN"] for r in rows)),
    }


def violations(s: dict, objective: str, damping: dict | None = None,
               margin: float = SAFETY_MARGIN, family: str = "") -> list[str]:
    """The constraints a candidate breaks (``margin``: the Q/P and H allowance)."""
    bad = []
    if "curve_lateral_stroke_max_m" in s:
        curve_limit = (LATERAL_STROKE_LIMIT_M if family in CURVE_BUMP_STOP_ONLY
                       else s["curve_passive_stroke_m"] + CURVE_STROKE_MARGIN_M)
        if (s["curve_lateral_stroke_max_m"] > curve_limit
                or s["curve_lateral_stroke_max_m"] >= LATERAL_STROKE_LIMIT_M):
            bad.append("curve stroke")
    if s["derailment_coefficient_change_worst"] > margin + 1e-12:
        bad.append("Q/P")
    if s["wheelset_lateral_force_change_worst"] > margin + 1e-12:
        bad.append("H")
    if s["lateral_stroke_max_m"] >= LATERAL_STROKE_LIMIT_M:
        bad.append("lateral stroke")
    if objective in ("vertical", "both"):
        if s["wheel_load_reduction_change_worst"] > SAFETY_MARGIN:
            bad.append("dP/P")
        if s["vertical_stroke_max_m"] >= VERTICAL_STROKE_LIMIT_M:
            bad.append("vertical stroke")
    if damping is not None and not damping_ok(damping):
        bad.append("damping")
    return bad


def objective_value(s: dict, objective: str) -> float:
    if objective == "vertical":
        return s["aw_Wb_vertical_change"]
    if objective == "both":
        return s["aw_Wd_lateral_change"] + s["aw_Wb_vertical_change"]
    return s["aw_Wd_lateral_change"]


def candidates(family: str):
    base, grid, _ = SWEEPS[family]
    keys = list(grid)
    for values in itertools.product(*(grid[k] for k in keys)):
        spec = dict(base)
        spec.update(dict(zip(keys, values, strict=True)))
        yield spec


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(f"{float(x):.6g}")
    if isinstance(x, np.integer):
        return int(x)
    return x


def fmt(s: dict) -> str:
    return (f"Wd {100 * s['aw_Wd_lateral_change']:+6.1f} %  floor "
            f"{100 * s['aw_Wd_floor_change']:+6.1f} %  Wb "
            f"{100 * s['aw_Wb_vertical_change']:+6.1f} %"
            f"  Q/P {100 * s['derailment_coefficient_change_worst']:+5.1f} % "
            f"({s['derailment_coefficient_max']:.3f})  H "
            f"{100 * s['wheelset_lateral_force_change_worst']:+5.1f} % "
            f"({s['wheelset_lateral_force_max_kN']:.2f} kN)  dP/P "
            f"{100 * s['wheel_load_reduction_change_worst']:+5.1f} %  stroke lat "
            f"{1e3 * s['lateral_stroke_max_m']:.1f} mm vert {1e3 * s['vertical_stroke_max_m']:.1f}"
            f" mm  u lat {s['lateral_force_rms_kN']:.2f}/{s['lateral_force_peak_kN']:.2f} kN")


def curve_scenario():
    return load_scenario("curve", overrides={**CURVE_OVERRIDES,
                                              "control.control_rate_hz": CONTROL_RATE_HZ})


def sweep(family: str, cases, passive_rows, log=print, specs=None, curve=None) -> dict:
    """Every candidate on the cases; ``curve`` = (case, passive row): the lateral
    families' curve case as well (its stroke a constraint)."""
    objective = SWEEPS[family][2] if family in SWEEPS else "both"
    specs = list(specs if specs is not None else candidates(family))
    out = []
    for spec in specs:
        t0 = time.time()
        info = {}
        rows = run_cases(family, spec, cases, info)
        s = summarise(rows, passive_rows)
        curve_row = None
        if curve is not None and objective in ("lateral", "both"):
            curve_row = run_cases(family, spec, [curve[0]])[0]
            s["curve_lateral_stroke_max_m"] = curve_row["lateral_stroke_max_m"]
            s["curve_passive_stroke_m"] = curve[1]["lateral_stroke_max_m"]
            s["curve_derailment_coefficient_max"] = curve_row["derailment_coefficient_max"]
            s["curve_wheelset_lateral_force_max_kN"] = curve_row["wheelset_lateral_force_max_kN"]
        damping = info.get("damping")
        bad = violations(s, objective, damping, family=family)
        entry = {"spec": spec, "summary": s, "violates": bad, "cases": rows}
        if curve_row is not None:
            entry["curve_case"] = curve_row
        if damping is not None:
            entry["damping"] = damping
        out.append(entry)
        gains = {k: v for k, v in spec.items() if k != "type"}
        if curve_row is not None:
            gains["curve stroke"] = (f"{1e3 * s['curve_lateral_stroke_max_m']:.1f} mm (passive "
                                     f"{1e3 * s['curve_passive_stroke_m']:.1f})")
        log(f"  {family} {gains}: {fmt(s)}" + (f"  VIOLATES {', '.join(bad)}" if bad else "")
            + f"  ({time.time() - t0:.0f} s)")
        if damping is not None:
            for v, d in damping.items():
                ol, cl = d["open_loop"], d["closed_loop"]
                log(f"      {v} km/h least damping ratio without control "
                    f"{ol['damping_ratio']:.4f} ({ol['frequency_hz']:.2f} Hz), with "
                    f"{cl['damping_ratio']:.4f} ({cl['frequency_hz']:.2f} Hz); car body "
                    f"{ol['carbody_damping_ratio']:.4f} -> {cl['carbody_damping_ratio']:.4f} "
                    f"({cl['carbody_frequency_hz']:.2f} Hz)")
    return {"family": family, "objective": objective,
            "grid": SWEEPS[family][1] if family in SWEEPS else None, "candidates": out}


def admissible(entry: dict, family: str, objective: str, margin: float) -> bool:
    return not violations(entry["summary"], objective, entry.get("damping"), margin, family)


def select(res: dict, margin: float) -> dict | None:
    """The best admissible candidate of a sweep at ``margin`` (None if there is none)."""
    ok = [e for e in res["candidates"]
          if admissible(e, res["family"], res["objective"], margin)]
    if not ok:
        return None
    return min(ok, key=lambda e: objective_value(e["summary"], res["objective"]))


def lateral_margin(families: dict) -> float | None:
    """The smallest allowance in ``MARGINS`` at which every lateral family has an
    admissible candidate (one allowance for all, so that they compare); a family with none
    even at the largest (it breaks another constraint) does not count."""
    lat = [r for r in families.values() if r["objective"] == "lateral"
           and select(r, MARGINS[-1]) is not None]
    for m in MARGINS:
        if all(select(r, m) is not None for r in lat):
            return m
    return None


def check(label: str, scenarios_seeds, specs: dict, log=print) -> dict:
    """Each chosen spec against passive on one case (scenario, seed)."""
    sc, seed = scenarios_seeds
    passive = run_cases("passive", {"type": "passive"}, [(sc, seed)])
    res = {"scenario": sc.name, "speed_kmh": float(sc.speed_kmh), "seed": int(seed),
           "passive": passive[0], "controllers": {}}
    log(f"\n{label}: {sc.name} {sc.speed_kmh:g} km/h seed {seed}: passive stroke lat "
        f"{1e3 * passive[0]['lateral_stroke_max_m']:.1f} mm")
    for name, spec in specs.items():
        rows = run_cases(name, spec, [(sc, seed)])
        s = summarise(rows, passive)
        res["controllers"][name] = {"spec": spec, "summary": s, "case": rows[0]}
        log(f"  {name:<26s} {fmt(s)}")
    return res


def _commit() -> str | None:
    """The checkout's commit (or ``$VTGYM_COMMIT`` for a copy outside git)."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                              text=True, check=True).stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return os.environ.get("VTGYM_COMMIT")


def log_choice(fam: str, res: dict, log=print) -> None:
    e = res.get("chosen_entry")
    if e is None:
        log(f"  {fam}: no admissible candidate")
        return
    log(f"  {fam:<24s} (allowance +{100 * res['margin']:.0f} %): "
        f"{ {k: v for k, v in e['spec'].items() if k != 'type'} }\n      {fmt(e['summary'])}")


def combined_spec(chosen: dict) -> dict | None:
    if "modal_skyhook" not in chosen or "spatial_vertical_skyhook" not in chosen:
        return None
    m, v = chosen["modal_skyhook"], chosen["spatial_vertical_skyhook"]
    return {"type": "spatial_combined", "velocity": "accelerometer",
            "c_sway_Ns_per_m": m["c_sway_Ns_per_m"], "c_yaw_Ns_per_m": m["c_yaw_Ns_per_m"],
            "lateral_highpass_hz": m["highpass_hz"],
            "c_sky_vertical_Ns_per_m": v["c_sky_Ns_per_m"],
            "vertical_highpass_hz": v["highpass_hz"]}


def choose(record: dict, cases, curve, log=print) -> dict:
    """Select every family's gains (see ``MARGINS``), run the combined controller of the
    chosen modal and vertical skyhooks (unless the record holds it), and return
    {family: spec}."""
    fams = record["families"]
    for fam, res in fams.items():
        res.setdefault("family", fam)
        for e in res["candidates"]:  # at the brief's margin, by the current rules
            e["violates"] = violations(e["summary"], res["objective"], e.get("damping"),
                                       SAFETY_MARGIN, fam)
    m_lat = lateral_margin({k: v for k, v in fams.items() if k != COMBINED})
    record["lateral_margin"] = m_lat
    log(f"\nselection: Q/P and H allowance for the lateral families +"
        f"{'none' if m_lat is None else f'{100 * m_lat:.0f} %'} (the brief's "
        f"+{100 * SAFETY_MARGIN:.0f} %" + (" met)" if m_lat == SAFETY_MARGIN else
                                         " is not met by any candidate of some family)"))
    chosen = {}
    for fam, res in fams.items():
        if fam == COMBINED:
            continue
        margin = SAFETY_MARGIN if res["objective"] == "vertical" else m_lat
        e = select(res, margin) if margin is not None else None
        res["margin"], res["chosen_entry"] = margin, e
        res["chosen"] = None if e is None else e["spec"]
        if e is not None:
            chosen[fam] = e["spec"]
    spec = combined_spec(chosen)
    if spec is not None and COMBINED in record.get("requested", [COMBINED]):
        old = fams.get(COMBINED)
        if old is None or old["candidates"][0]["spec"] != spec:
            log(f"\n{COMBINED}:")
            fams[COMBINED] = sweep(COMBINED, cases, record["passive"], log, specs=[spec],
                                   curve=curve)
        res = fams[COMBINED]
        res["margin"] = m_lat
        e = select(res, m_lat) if m_lat is not None else None
        res["chosen_entry"], res["chosen"] = e, None if e is None else e["spec"]
        if e is not None:
            chosen[COMBINED] = e["spec"]
    log("\nchosen:")
    for fam, res in fams.items():
        log_choice(fam, res, log)
        res.pop("chosen_entry", None)
    return chosen


def write_record(record: dict, out) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    head = ("# Sweep record of agents/tune_spatial.py (written by it; see its module doc for\n"
            "# the cases, the objective and the constraints). Changes are against passive,\n"
            "# case by case: ride figures the mean over the cases, safety figures the worst.\n")
    out.write_text(head + yaml.safe_dump(_plain(record), sort_keys=False, width=100))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default=",".join(map(str, TUNING_SEEDS)),
                    help="comma-separated tuning seeds (never the benchmark's)")
    ap.add_argument("--families", default=",".join(FAMILIES), help="which sweeps")
    ap.add_argument("--duration", type=float, default=DURATION_S, help="s per run")
    ap.add_argument("--no-checks", action="store_true", help="skip the ballasted check")
    ap.add_argument("--reselect", default=None, metavar="RECORD",
                    help="select again from a sweep record's candidates (no sweep runs; the "
                         "combined controller and the checks are run as needed)")
    ap.add_argument("--out", default=str(DEFAULT_OUT), help="the sweep record (YAML)")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        ap.error(f"--seeds {args.seeds!r}: comma-separated whole numbers, e.g. 1001,1002")
    if not 5.0 < args.duration <= 600.0:
        ap.error(f"--duration {args.duration:g}: s per run, in (5, 600] (Sperling needs 5 s)")
    if args.reselect and not Path(args.reselect).is_file():
        ap.error(f"--reselect {args.reselect}: no such sweep record")
    clash = set(seeds) & set(BENCHMARK_SEEDS)
    if clash:
        raise SystemExit(f"tuning seeds {sorted(clash)} are benchmark seeds: refused")
    fams = [f for f in args.families.split(",") if f]
    unknown = [f for f in fams if f not in FAMILIES]
    if unknown:
        raise SystemExit(f"unknown families {unknown}; allowed: {', '.join(FAMILIES)}")
    t_start = time.time()
    log = print
    if args.reselect:
        record = yaml.safe_load(Path(args.reselect).read_text())
        st = record["settings"]
        seeds, duration = st["seeds"], st["duration_s"]
        record["settings"]["reselected_by"] = ("python -m agents.tune_spatial "
                                               + " ".join(argv if argv is not None
                                                          else sys.argv[1:]))
        record["settings"].update({  # the selection's rules, as this version applies them
            "safety_margin": SAFETY_MARGIN, "fallback_margins": list(MARGINS[1:]),
            "curve_stroke_margin_m": CURVE_STROKE_MARGIN_M,
            "curve_bump_stop_only": list(CURVE_BUMP_STOP_ONLY), "damping_tol": DAMPING_TOL})
    else:
        duration = args.duration
    scen = [tuning_scenario(v, duration_s=duration) for v in SPEEDS_KMH]
    cases = [(sc, s) for sc in scen for s in seeds]
    curve_sc = curve_scenario()
    if args.reselect:
        curve = ((curve_sc, seeds[0]), record["passive_curve"])
    else:
        log(f"cases: {BASE_SCENARIO} at {', '.join(f'{v:g}' for v in SPEEDS_KMH)} km/h, seeds "
            f"{seeds}, {duration:g} s, {CONTROL_RATE_HZ:g} Hz, LaggedActuator "
            f"{ACTUATOR_BANDWIDTH_HZ:g} Hz / {ACTUATOR_RATE_LIMIT_N_PER_S:g} N/s")
        passive = run_cases("passive", {"type": "passive"}, cases)
        for r in passive:
            log(f"  passive {r['speed_kmh']:g} km/h seed {r['seed']}: Wd "
                f"{r['aw_Wd_lateral_3pt']:.4f} (floor {r['aw_Wd_floor_3pt']:.4f}) Wb "
                f"{r['aw_Wb_vertical_3pt']:.4f} m/s^2  Q/P {r['derailment_coefficient_max']:.3f}"
                f"  H {r['wheelset_lateral_force_max_kN']:.2f} kN  dP/P "
                f"{r['wheel_load_reduction_max']:.3f}  stroke lat "
                f"{1e3 * r['lateral_stroke_max_m']:.1f} mm")
        curve_passive = run_cases("passive", {"type": "passive"}, [(curve_sc, seeds[0])])[0]
        log(f"  passive curve ({curve_sc.speed_kmh:g} km/h, seed {seeds[0]}): stroke lat "
            f"{1e3 * curve_passive['lateral_stroke_max_m']:.1f} mm  Q/P "
            f"{curve_passive['derailment_coefficient_max']:.3f}  H "
            f"{curve_passive['wheelset_lateral_force_max_kN']:.2f} kN")
        curve = ((curve_sc, seeds[0]), curve_passive)
        record = {"settings": {
            "base_scenario": BASE_SCENARIO, "speeds_kmh": list(SPEEDS_KMH), "seeds": seeds,
            "duration_s": duration, "control_rate_hz": CONTROL_RATE_HZ,
            "actuator": {"bandwidth_hz": ACTUATOR_BANDWIDTH_HZ,
                         "rate_limit_N_per_s": ACTUATOR_RATE_LIMIT_N_PER_S,
                         "force_limit_N": scen[0].control.actuator_force_limit_N},
            "safety_margin": SAFETY_MARGIN, "fallback_margins": list(MARGINS[1:]),
            "lateral_stroke_limit_m": LATERAL_STROKE_LIMIT_M,
            "vertical_stroke_limit_m": VERTICAL_STROKE_LIMIT_M,
            "curve_stroke_margin_m": CURVE_STROKE_MARGIN_M,
            "curve_bump_stop_only": list(CURVE_BUMP_STOP_ONLY), "damping_tol": DAMPING_TOL,
            "floor_below_cg_m": FLOOR_BELOW_CG_M, "commit": _commit(),
            "command": "python -m agents.tune_spatial " + " ".join(
                argv if argv is not None else sys.argv[1:])},
            "passive": passive,
            "passive_curve": {"overrides": dict(CURVE_OVERRIDES), "seed": seeds[0],
                              **curve_passive},
            "requested": fams, "families": {}}
        for fam in fams:
            if fam == COMBINED:
                continue
            log(f"\n{fam}:")
            record["families"][fam] = sweep(fam, cases, passive, log, curve=curve)
    chosen = choose(record, cases, curve, log)
    if not args.no_checks and chosen:
        old = record.get("check_ballasted")
        if old is None or any(old["controllers"].get(k, {}).get("spec") != v
                              for k, v in chosen.items()):
            bal = tuning_scenario(SPEEDS_KMH[0], base=BALLASTED_SCENARIO, duration_s=duration)
            record["check_ballasted"] = check("ballasted check", (bal, seeds[0]), chosen, log)
    record["chosen"] = chosen
    record["settings"]["wall_time_s"] = (record["settings"].get("wall_time_s", 0.0)
                                         + time.time() - t_start)
    out = write_record(record, args.out)
    log(f"\nwrote {out} ({time.time() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
