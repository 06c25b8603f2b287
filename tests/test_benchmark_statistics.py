"""The benchmark's statistics against a hand computation on a two-seed table (issue 35):
paired changes and their 95 % t intervals, the winner marked only where the interval
separates it, the limits table's worst over seeds and its flags, no "-0"."""

import math

import numpy as np
import pytest

from vtgym.agents.benchmark import (
    METRICS,
    _pct,
    limits_markdown,
    paired_change,
    ranking,
    t_half_width,
)

T_975_1 = 12.706204736174698  # Student t, 97.5 % quantile, 1 degree of freedom


def two_seed_rows(b_values=(0.020, 0.022), c_values=(0.021, 0.0225)):
    """passive, b and c on one scenario, two seeds; every metric filled."""
    rows = []
    for ctl, aw in (("passive", (0.040, 0.044)), ("b", b_values), ("c", c_values)):
        for seed, a in zip((1, 2), aw, strict=True):
            r = {m: 1.0 for m in METRICS}
            r.update(spectrum="china_hsr", speed_kmh=300.0, controller=ctl, seed=seed,
                     weighted_rms_Wb_3pt=a, wheel_rail_force_max_N=150.0e3 + 1e3 * seed,
                     wheel_load_reduction=0.5, stroke_use=0.3)
            rows.append(r)
    return rows


def test_paired_change_and_interval_by_hand():
    rows = two_seed_rows()
    key = ("china_hsr", 300.0)
    mean, half, n = paired_change(rows, key, "b", "passive", "weighted_rms_Wb_3pt")
    d = [0.020 / 0.040 - 1, 0.022 / 0.044 - 1]  # -0.5, -0.5: no spread
    assert n == 2 and mean == pytest.approx(-0.5) and half == pytest.approx(0.0, abs=1e-12)
    mean, half, n = paired_change(rows, key, "c", "b", "weighted_rms_Wb_3pt")
    d = [0.021 / 0.020 - 1, 0.0225 / 0.022 - 1]
    sd = math.sqrt(((d[0] - d[1]) ** 2) / 2)  # sample std of two values
    assert mean == pytest.approx(sum(d) / 2)
    assert half == pytest.approx(T_975_1 * sd / math.sqrt(2))
    assert t_half_width([1.0]) != t_half_width([1.0])  # NaN for one seed


def test_a_winner_is_marked_only_where_the_interval_separates_it():
    key = ("china_hsr", 300.0)
    # c worse than b by 5 % and 2.3 % on the two seeds: t interval with 1 dof includes 0
    r = ranking(two_seed_rows(), key, ["passive", "b", "c"])
    assert r["best"] == "b" and r["runner_up"] == "c" and not r["separated"]
    # c worse by 10 % on both seeds: no spread, separated
    r = ranking(two_seed_rows(c_values=(0.022, 0.0242)), key, ["passive", "b", "c"])
    assert r["separated"] and r["change"] == pytest.approx(1 / 1.1 - 1)


def test_each_controller_is_measured_against_the_best_classical_one():
    """The 'vs best classical' column: a classical row against the best other classical
    controller, a learned row (controller_kind learned) against the best classical one,
    never a learned one as the reference even where it is best (c here)."""
    from vtgym.agents.benchmark import _scenario_table, aggregate, relative_to_passive

    rows = two_seed_rows(b_values=(0.020, 0.022), c_values=(0.010, 0.011))
    for r in rows:
        r["controller_kind"] = "learned" if r["controller"] == "c" else "classical"
    names = ["passive", "b", "c"]
    agg = aggregate(rows, names)
    key = ("china_hsr", 300.0)
    text = "\n".join(_scenario_table("t", key, agg, relative_to_passive(agg), METRICS, names,
                                     rows=rows))
    assert "vs best classical" in text
    line = {ln.split(" | ")[0][2:]: ln for ln in text.splitlines() if ln.startswith("| ")}
    assert line["b"].split(" | ")[3] == "-"  # no other classical controller
    assert line["c"].split(" | ")[3].endswith("(b)")  # -50 % against b, not against itself
    assert line["c"].split(" | ")[3].startswith("-50 %")


def test_percentages_never_read_minus_zero():
    assert _pct(-0.004) == "0 %" and _pct(0.004) == "0 %"
    assert _pct(-0.52) == "-52 %" and _pct(0.13) == "+13 %"


def test_the_limits_table_takes_the_worst_seed_and_flags_above_90_percent():
    rows = two_seed_rows()
    text = "\n".join(limits_markdown(rows, ["passive", "b", "c"]))
    # max P: 151 and 152 kN against 170 kN: the worst (152, 89 %) and no flag
    assert "152.0 (89 %)" in text and "152.0 (89 %) (!)" not in text
    rows[1]["wheel_rail_force_max_N"] = 160.0e3  # passive seed 2: 94 % of 170 kN
    text = "\n".join(limits_markdown(rows, ["passive", "b", "c"]))
    assert "160.0 (94 %) (!)" in text
    # the wheel-load reduction's limit at 300 km/h: 0.80 (GB/T 5599 above 160 km/h)
    assert "0.500 (62 %)" in text


def test_the_shipped_suites_follow_the_seed_rule():
    """At least six held-out seeds per case (agents/benchmark.py: the seed rule), the same
    for every case, none a tuning or validation seed."""
    from vtgym.agents.benchmark import MIN_SUITE_SEEDS, load_suite

    for name in ("vertical_v1", "spatial_v1"):
        s = load_suite(name)
        assert len(set(s.seeds)) >= MIN_SUITE_SEEDS == 6
        assert not set(s.seeds) & ({1001, 1002, 1003} | {900001, 900002, 900003})


def test_the_comparison_plot_draws_every_case_with_its_interval(tmp_path):
    """comparison.png: a panel per case, passive among the bars, the 95 % t interval of
    each controller's mean as its error bar."""
    from vtgym.agents.benchmark import plot_comparison

    rows = two_seed_rows()
    rows += [dict(r, speed_kmh=350.0) for r in rows]
    path = plot_comparison(rows, ["passive", "b", "c"], tmp_path, "two seeds")
    assert path.is_file() and path.stat().st_size > 10_000


@pytest.mark.slow
def test_the_hand_pd_does_not_beat_the_tuned_classical_baselines():
    """The issue's ten-minute PD on the car body (u = -3.2e6 v - 1e4 a, leaky velocity
    estimate) had beaten every shipped classical controller; with the skyhook-plus-
    acceleration family tuned (configs/agents/controllers.yaml: skyhook_acc) it beats the
    best tuned classical controller of no vertical_v1 case by more than the seeds' spread
    (the 95 % half-width of their paired difference), on the suite's own six seeds."""
    from vtgym.agents.benchmark import load_suite, run_benchmark
    from vtgym.agents.registry import load_controller_specs

    suite = load_suite("vertical_v1")
    specs = load_controller_specs()
    classical = ["skyhook", "hybrid", "lqg", "skyhook_acc"]
    controllers = {"passive": specs["passive"], **{n: specs[n] for n in classical},
                   "hand_pd": {"type": "skyhook", "c_sky_Ns_per_m": 3.2e6,
                               "acc_feedback_kg": 1.0e4, "velocity": "estimated",
                               "highpass_hz": 0.2}}
    rows = run_benchmark(suite, controllers=controllers, log=lambda *_: None, workers=2)
    keys = sorted({(r["spectrum"], r["speed_kmh"]) for r in rows})
    assert len(keys) == 6
    for key in keys:
        means = {c: np.mean([r["weighted_rms_Wb_3pt"] for r in rows
                             if (r["spectrum"], r["speed_kmh"]) == key and r["controller"] == c])
                 for c in classical}
        best = min(means, key=means.get)
        change, half, n = paired_change(rows, key, "hand_pd", best, "weighted_rms_Wb_3pt")
        assert n == 6
        assert change > -half, (key, best, change, half)
