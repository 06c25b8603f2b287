"""Every index is defined whatever happens (issue 26): a wheel off the rail gives a verdict
"wheel off the rail at t = ... s (wheel ...)", the contact-force safety indices the verdict
'wheel off rail' (Q/P and the overturning coefficient, which have no value then, say
'undefined' with the reason) instead of inf and nan, and no numpy warning; `vtgym simulate
--fail-on-limit` exits 3 on it; a record's length is tested against a duration to half a
sample (Sperling at exactly 5 s)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import vtgym
from vtgym import metrics as M
from vtgym.cli import EXIT_LIMIT, limit_failures, main
from vtgym.simulation import format_metrics_table

NOT_A_NUMBER = re.compile(r"\b(inf|nan)\b", re.IGNORECASE)


@pytest.fixture
def strict_numpy():
    """A numpy RuntimeWarning (divide by zero, invalid value) fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        yield


# ----------------------------------------------------------------------------- wheel_lift
def test_wheel_lift_vertical_labels_and_first_time():
    t = np.arange(10) * 1e-3
    P = np.full((10, 4), 50e3)
    assert M.wheel_lift(t, P) is None
    P[6:8, 2] = 0.0  # wheel 3 lifts first, at t = 6 ms
    P[8, 0] = 0.0
    lift = M.wheel_lift(t, P)
    assert lift == M.WheelLift(t_s=6e-3, wheels=("3",), lifted=("3", "1"))
    assert lift.describe() == "wheel off the rail at t = 0.0060 s (wheel 3); later also 1"


def test_wheel_lift_spatial_labels_and_unsorted_rows():
    # the kept force samples of a decimated run need not come in time order
    t = np.array([0.3, 0.1, 0.2])
    P = np.full((3, 4, 2), 50e3)
    P[0, 1, 1] = 0.0   # 2R at 0.3 s
    P[2, 0, :] = 0.0   # 1L and 1R at 0.2 s: the first
    lift = M.wheel_lift(t, P)
    assert lift.t_s == 0.2 and lift.wheels == ("1L", "1R") and lift.lifted == ("1L", "1R", "2R")
    assert lift.describe().startswith("wheel off the rail at t = 0.2000 s (wheels 1L, 1R)")
    with pytest.raises(ValueError, match="one row per time"):
        M.wheel_lift(t[:2], P)


# ----------------------------------------------------------------------------- safe arithmetic
def test_overturning_coefficient_both_wheels_off_is_nan_without_a_warning(strict_numpy):
    pl = np.array([[60e3, 50e3], [0.0, 30e3]])
    pr = np.array([[40e3, 50e3], [0.0, 0.0]])
    got = M.overturning_coefficient(pl, pr)
    assert np.isnan(got[0])  # wheelset 1: both wheels off at the second sample
    assert got[1] == 1.0     # wheelset 2: one wheel off, (P1 - 0) / (P1 + 0)
    # unchanged where the wheels are on the rails
    assert M.overturning_coefficient(np.array([[70e3]]), np.array([[30e3]]))[0] == 0.4


def _spatial_inputs(n=4000, fs=2000.0, lift=True):
    t = np.arange(n) / fs
    x = 83.33 * t
    P = np.full((n, 4, 2), 55e3) + 1e3 * np.sin(np.arange(n))[:, None, None]
    Q = np.full((n, 4, 2), 2e3)
    if lift:
        P[1000:1010, 0, :] = 0.0  # wheelset 1 off both rails at t = 0.5 s
    acc = 0.1 * np.sin(2 * np.pi * 1.3 * t)
    return t, acc, np.column_stack([acc, acc, acc]), P, Q, x


def test_spatial_indices_with_a_wheel_off_the_rail(strict_numpy):
    t, acc, lat, P, Q, x = _spatial_inputs()
    ms = M.evaluate_spatial_run(t, acc, lat, P, Q, 55e3, x)
    lift = "wheel off the rail at t = 0.5000 s (wheels 1L, 1R)"
    for name in M.CONTACT_SAFETY_INDICES:
        m = ms[name]
        assert m.wheel_off_rail == lift, name
        assert m.verdict == "wheel off rail" and m.passed is False, name
    qp, ot = ms["derailment_coefficient"], ms["overturning_coefficient"]
    assert qp.value is None and "P = 0" in qp.undefined and qp.utilisation is None
    assert ot.value is None and "both wheels off the rail" in ot.undefined
    assert ms["wheel_load_reduction"].value == 1.0  # full unloading is a value
    assert ms["wheel_rail_force_min"].value == 0.0
    # the ride indices keep their verdicts
    assert ms["weighted_rms_Wb"].verdict == "pass" and not ms["weighted_rms_Wb"].wheel_off_rail
    d = qp.to_dict()
    assert d["value"] is None and d["verdict"] == "wheel off rail" and d["passed"] is False
    table = format_metrics_table(ms)
    assert not NOT_A_NUMBER.search(table), table
    assert f"verdict: {lift}" in table
    assert re.search(r"derailment_coefficient +undefined +0\.8 +wheel off rail", table)
    assert "derailment_coefficient undefined: Q/P of a wheel off the rail" in table


def test_lateral_safety_metrics_alone_find_the_lift(strict_numpy):
    pl = np.array([[50e3], [0.0]])
    pr = np.array([[50e3], [40e3]])
    q = np.full((2, 1), 1e3)
    ms = M.lateral_safety_metrics(q, q, pl, pr, 50e3)
    assert ms["derailment_coefficient"].value is None
    assert ms["overturning_coefficient"].value == 1.0  # one wheel of the pair still on
    assert all(m.verdict == "wheel off rail" for m in ms.values())


def test_indices_without_a_lift_are_unchanged():
    t, acc, lat, P, Q, x = _spatial_inputs(lift=False)
    ms = M.evaluate_spatial_run(t, acc, lat, P, Q, 55e3, x)
    assert not any(m.wheel_off_rail or m.undefined for m in ms.values())
    qp = ms["derailment_coefficient"]
    assert qp.value == pytest.approx((np.abs(Q) / P).max(), rel=1e-15)
    assert qp.verdict == "pass" and ms["wheel_rail_force_min"].verdict == ""
    assert "wheel off" not in format_metrics_table(ms)


def test_limit_failures():
    ok = {"a": M.Metric("a", 0.5, "-", 0.8), "b": M.Metric("b", 9.0, "-")}
    assert limit_failures(ok) == []
    bad = dict(ok, c=M.Metric("c", 0.9, "-", 0.8))
    assert limit_failures(bad) == ["FAIL: c"]
    lift = M.WheelLift(0.1487, ("1",), ("1",))
    assert limit_failures(ok, lift) == [lift.describe()]


# ----------------------------------------------------------------------------- the CLI runs
@pytest.fixture(scope="module")
def rough_profile(tmp_path_factory):
    """The README's FRA class 5 profile, on which the leading wheels leave the rail at
    0.1487 s (the issue's 0.149 s) on both models."""
    path = tmp_path_factory.mktemp("profile") / "measured.csv"
    assert main(["irregularity", "--spectrum", "fra", "--class", "5", "--length", "2000",
                 "--seed", "3", "--band", "1.524,304.8", "--out", str(path)]) == 0
    return path


def _simulate(capsys, *argv):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rc = main(["simulate", *argv, "--quiet"])
    captured = capsys.readouterr()
    assert "RuntimeWarning" not in captured.err
    return rc, captured.out, captured.err


@pytest.mark.parametrize("scenario, wheels", [("default", "wheel 1"),
                                              ("spatial", "wheels 1L, 1R")])
def test_simulate_wheel_off_rail_verdict_and_exit_codes(capsys, rough_profile, scenario,
                                                        wheels):
    argv = [scenario, "--irregularity-file", str(rough_profile), "--duration", "1"]
    rc, out, err = _simulate(capsys, *argv)
    assert rc == 0, err  # a finished run exits 0 whatever its verdicts
    verdict = f"wheel off the rail at t = 0.1487 s ({wheels})"
    assert f"verdict             {verdict}" in out
    assert f"verdict: {verdict}" in out
    assert not NOT_A_NUMBER.search(out), out
    for name in ("wheel_load_reduction", "wheel_rail_force_max", "wheel_rail_force_min"):
        assert re.search(rf"^{name} .* wheel off rail$", out, re.MULTILINE), name
    if scenario == "spatial":
        for name in ("derailment_coefficient", "overturning_coefficient"):
            assert re.search(rf"^{name} +undefined +0\.8 +wheel off rail$", out, re.MULTILINE)
        assert "Q/P max undefined (a wheel off the rail)" in out
    run = rough_profile.with_name(f"{scenario}.npz")
    rc, out, err = _simulate(capsys, *argv, "--fail-on-limit", "--out", str(run))
    assert rc == EXIT_LIMIT == 3
    assert "--fail-on-limit: " + verdict in err
    assert run.is_file()  # the outputs are written before the verdict's exit code
    if scenario == "spatial":  # the report says it as the table does
        report = run.with_suffix(".md")
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            assert main(["report", str(run), "--out", str(report)]) == 0
        text = report.read_text()
        assert f"- verdict: {verdict}" in text and not NOT_A_NUMBER.search(text)
        rows = [r for r in text.splitlines() if r.startswith("| derailment_coefficient ")]
        assert len(rows) == 1 and rows[0].count("|") == 8  # seven cells: no stray '|'
        assert "| undefined |" in rows[0] and "| wheel off rail |" in rows[0]


def test_wheel_lift_of_a_decimated_record_is_the_physics_rate_one(rough_profile):
    """The on-the-fly force samples hold each wheel's first zero exactly."""
    kw = dict(duration=0.5, irregularity_file=rough_profile)
    full = vtgym.simulate("default", record_hz="physics", **kw)
    low = vtgym.simulate("default", **kw)
    assert low.indices is not None and full.indices is None
    first = np.flatnonzero((full.wheel_rail_force <= 0).any(axis=1))[0]
    assert full.wheel_lift().t_s == full.t[first]
    assert low.wheel_lift() == full.wheel_lift()
    assert low.wheel_lift().t_s == pytest.approx(0.1487, abs=1e-9)


def test_simulate_fail_on_limit_passes_a_clean_run(capsys):
    rc, out, err = _simulate(capsys, "default", "--duration", "1", "--fail-on-limit")
    assert rc == 0, err
    assert "FAIL" not in out and "wheel off" not in out


def test_simulate_help_documents_the_exit_codes(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "400")  # argparse wraps at hyphens otherwise
    assert main(["simulate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--fail-on-limit" in text
    assert "exit codes: 0 the run finished" in text and "3 with --fail-on-limit" in text
    assert "141 when the reader of stdout went away" in text  # main()'s broken pipe


# ----------------------------------------------------------------------------- run length
def test_spans_tolerate_half_a_sample():
    # a 5 s record at 2 kHz whose rate, from summed time stamps, is a hair off
    for fs in (2000.0, 2000.0 * (1 + 1e-12), 2000.0 * (1 - 1e-12)):
        assert M.spans_at_least(10_000, fs, 5.0)
        assert not M.spans_at_least(9_999, fs, 5.0)
        assert not M.spans_more_than(2400, fs, 1.2)
        assert M.spans_more_than(2401, fs, 1.2)


DT = 1e-4  # the presets' time step


@pytest.mark.parametrize("scenario, record_hz", [("default", None), ("default", "physics"),
                                                 ("spatial", None)])
def test_sperling_at_exactly_5_s(scenario, record_hz):
    """Sperling's 5 s window: present at 5 s and 5 s + dt, absent at 5 s - 2 dt, whether
    the indices come from the record or from the on-the-fly ride record."""
    names = (("sperling_vertical", "sperling_vertical_ends") if scenario == "default" else
             ("sperling_vertical", "sperling_vertical_ends", "sperling_lateral",
              "sperling_lateral_ends"))
    assert vtgym.load_scenario(scenario).numerics.dt_s == DT
    for duration, present in ((5.0, True), (5.0 + DT, True), (5.0 - 2 * DT, False)):
        ms = vtgym.simulate(scenario, duration=duration, record_hz=record_hz).metrics()
        for name in names:
            assert (name in ms) is present, (scenario, record_hz, duration, name)


def test_benchmark_suites_take_a_5_s_run():
    """A suite's runs of exactly 5 s have Sperling now, so the suite allows them."""
    from dataclasses import replace

    from vtgym.agents.benchmark import load_suite
    from vtgym.config import ConfigError

    suite = load_suite()
    replace(suite, duration_s=5.0).validate()
    with pytest.raises(ConfigError, match="duration_s = 4.999 must be >= 5"):
        replace(suite, duration_s=4.999).validate()
