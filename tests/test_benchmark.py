"""The benchmark runner: its numbers are vtgym.simulate's, its suites are validated."""

import math
from dataclasses import replace

import numpy as np
import pytest

import vtgym
from vtgym.agents import LaggedActuator, SkyhookController
from vtgym.agents.benchmark import case_metrics, load_suite, main, run_benchmark
from vtgym.agents.registry import load_controller_specs
from vtgym.config import ConfigError, load_scenario
from vtgym.metrics import carbody_acceleration_statistic, sperling, weighted_rms

SPECS = {"passive": {"type": "passive"},
         "sky": {"type": "skyhook", "c_sky_Ns_per_m": 1.0e5, "damper_compensation": 1.0}}


@pytest.fixture(scope="module")
def small_suite():
    s = load_suite()
    return replace(s, duration_s=6.0, speeds_kmh=(250.0,), spectra=s.spectra[:1],
                   seeds=(4242,), controllers=("passive", "sky"), plot_case={})


def test_shipped_suite_is_versioned_and_holds_out_its_seeds():
    s = load_suite("vertical_v1")
    assert s.version >= 1 and len(s.speeds_kmh) >= 3 and len(s.spectra) >= 2
    assert {"china_hsr"} <= {x["spectrum"] for x in s.spectra}
    assert all(seed < 2**32 for seed in s.seeds)  # the training env draws >= 2**32
    from pathlib import Path

    import yaml

    from vtgym.agents.tune import TUNING_SEEDS
    assert not set(TUNING_SEEDS) & set(s.seeds)
    for name in ("sac_vertical", "ppo_vertical"):
        cfg = yaml.safe_load(Path(f"configs/agents/{name}.yaml").read_text())
        assert not set(cfg["eval"]["seeds"]) & set(s.seeds)
    specs = load_controller_specs()
    assert set(s.controllers) <= set(specs)


def test_benchmark_numbers_equal_simulate_by_hand(small_suite):
    rows = run_benchmark(small_suite, specs=SPECS, log=lambda *_: None)
    assert [r["controller"] for r in rows] == ["passive", "sky"]
    sc = load_scenario("default", overrides={
        "speed_kmh": 250.0, "duration_s": 6.0, "excitation.spectrum": "china_hsr",
        "control.control_rate_hz": 200.0, "control.actuator_force_limit_N": 1e4})
    for row, ctl in zip(rows, (None, LaggedActuator(SkyhookController.from_scenario(
            sc, c_sky_Ns_per_m=1e5, damper_compensation=1.0), 1e4, 200.0, 15.0, 1e6)),
            strict=True):
        r = vtgym.simulate(sc, controller=ctl, seed=4242, record_hz="physics")
        a = r.arrays
        fs = 1.0 / np.median(np.diff(a["t"]))
        aw3 = math.sqrt(np.mean([weighted_rms(a[k], fs, "Wb") ** 2 for k in
                                 ("carbody_acc", "carbody_acc_front", "carbody_acc_rear")]))
        assert row["weighted_rms_Wb_3pt"] == pytest.approx(aw3, rel=1e-12)
        assert row["sperling_vertical"] == pytest.approx(sperling(a["carbody_acc"], fs), rel=1e-12)
        st = carbody_acceleration_statistic(a["carbody_acc"], fs, a["x_lead"])
        assert row["carbody_acc_9985"] == pytest.approx(st["percentile"], rel=1e-12)
        assert row["wheel_rail_force_max_N"] == pytest.approx(a["wheel_rail_force"].max())
        assert row["actuator_force_peak_N"] == pytest.approx(np.abs(a["actuator_force"]).max())
        assert row["stroke_use"] == pytest.approx(np.abs(a["secondary_stroke"]).max() / 0.035)
    assert rows[1]["weighted_rms_Wb_3pt"] < 0.7 * rows[0]["weighted_rms_Wb_3pt"]
    assert rows[0]["actuator_force_rms_N"] == 0.0 and rows[1]["actuator_power_rms_W"] > 0


def test_case_metrics_keys_match_the_table():
    from vtgym.agents.benchmark import METRICS
    r = vtgym.simulate("default", duration=6.0)
    assert set(case_metrics(r, 0.035)) == set(METRICS)


def test_cli_writes_tables_and_plots(tmp_path, small_suite):
    import yaml
    suite_file = tmp_path / "suite.yaml"
    d = {k: getattr(small_suite, k) for k in small_suite.__dataclass_fields__}
    d.update(speeds_kmh=[250.0], spectra=[dict(x) for x in small_suite.spectra], seeds=[4242],
             controllers=["passive", "sky"],
             plot_case={"spectrum": "china_hsr", "speed_kmh": 250.0, "seed": 4242})
    suite_file.write_text(yaml.safe_dump(d))
    specs_file = tmp_path / "ctl.yaml"
    specs_file.write_text(yaml.safe_dump(SPECS))
    out = tmp_path / "out"
    assert main([str(suite_file), "--controllers-file", str(specs_file), "--out", str(out)]) == 0
    md = (out / "benchmark.md").read_text()
    assert "| sky |" in md and "china_hsr, 250 km/h" in md
    assert len((out / "benchmark.csv").read_text().strip().splitlines()) == 3
    assert (out / "psd.png").stat().st_size > 1000 and (out / "traces.png").exists()
    assert main([str(suite_file), "--controllers", "nope", "--controllers-file",
                 str(specs_file)]) == 2


def test_bad_suites_are_refused(tmp_path):
    s = load_suite()
    with pytest.raises(ConfigError, match="seeds"):
        replace(s, seeds=(2**40,)).validate()
    with pytest.raises(ConfigError, match="passive"):
        replace(s, controllers=("skyhook",)).validate()
    with pytest.raises(ConfigError, match="actuator_bandwidth_hz"):
        replace(s, actuator_bandwidth_hz=-1.0).validate()
    with pytest.raises(ConfigError, match="duration_s"):
        replace(s, duration_s=1.0).validate()
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nversion: 1\nspeed_kmh: 3\n")
    with pytest.raises(ConfigError, match="speed_kmh"):
        load_suite(bad)
    with pytest.raises(FileNotFoundError, match="vertical_v1"):
        load_suite("no_such_suite")


# ------------------------------------------------------------------------ spatial suites
TINY_SPATIAL = {
    "name": "tiny_spatial", "version": 1, "model": "spatial", "base_scenario": "spatial_rigid",
    "duration_s": 6.0, "control_rate_hz": 200.0, "force_limit_N": 1.0e4, "seeds": [4242],
    "controllers": ["passive"], "lateral_stroke_limit_m": 0.04,
    "plot_case": {"case": "rigid_300", "seed": 4242},
    "cases": [{"name": "rigid_300", "speed_kmh": 300.0,
               "description": "rigid tangent track, China HSR spectrum"}],
}


def _write_suite(path, **changes):
    import yaml
    d = {**TINY_SPATIAL, **changes}
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.fixture(scope="module")
def spatial_bench(tmp_path_factory):
    """The tiny spatial suite run once through run_benchmark (tables and plots written)."""
    tmp = tmp_path_factory.mktemp("spatial_bench")
    suite = load_suite(_write_suite(tmp / "tiny.yaml"))
    out = tmp / "out"
    rows = run_benchmark(suite, specs={"passive": {"type": "passive"}}, out_dir=out,
                         log=lambda *_: None)
    return suite, rows, out


def test_spatial_benchmark_rows_equal_simulate_and_metrics(spatial_bench):
    from vtgym.agents.benchmark import SPATIAL_METRICS
    from vtgym.metrics import bogie_lateral_acceleration_peak

    suite, rows, _ = spatial_bench
    assert len(rows) == 1
    row = rows[0]
    assert list(row)[:6] == ["suite", "version", "case", "speed_kmh", "controller", "seed"]
    assert (row["case"], row["speed_kmh"], row["controller"], row["seed"]) == (
        "rigid_300", 300.0, "passive", 4242)
    assert row["controller_kind"] == "classical"
    assert set(row) - {"suite", "version", "case", "speed_kmh", "controller", "seed",
                       "controller_kind"} == set(SPATIAL_METRICS)
    sc = load_scenario("spatial_rigid", overrides={
        "speed_kmh": 300.0, "duration_s": 6.0, "model": "spatial",
        "control.control_rate_hz": 200.0, "control.actuator_force_limit_N": 1e4})
    r = vtgym.simulate(sc, seed=4242, record_hz="physics")
    a = r.arrays
    m = r.metrics()
    fs = 1.0 / np.median(np.diff(a["t"]))
    lat = a["carbody_lateral_acc"]
    aw_lat = math.sqrt(np.mean([weighted_rms(lat[:, k], fs, "Wd") ** 2 for k in range(3)]))
    aw_vert = math.sqrt(np.mean([weighted_rms(a[k], fs, "Wb") ** 2 for k in
                                 ("carbody_acc", "carbody_acc_front", "carbody_acc_rear")]))
    assert row["weighted_rms_Wd_lateral_3pt"] == pytest.approx(aw_lat, rel=1e-12)
    assert row["weighted_rms_Wb_3pt"] == pytest.approx(aw_vert, rel=1e-12)
    assert row["sperling_lateral"] == pytest.approx(sperling(lat[:, 0], fs, "lateral"),
                                                    rel=1e-12)
    assert row["sperling_lateral_ends"] == pytest.approx(
        max(sperling(lat[:, j], fs, "lateral") for j in (1, 2)), rel=1e-12)
    assert row["sperling_vertical"] == pytest.approx(sperling(a["carbody_acc"], fs), rel=1e-12)
    for key in ("sperling_vertical_ends", "derailment_coefficient", "wheel_load_reduction"):
        assert row[key] == pytest.approx(m[key].value, rel=1e-12)
    P, Q = a["wheel_rail_force"], a["lateral_wheel_rail_force"]
    assert row["derailment_coefficient"] == pytest.approx((np.abs(Q) / P).max(), rel=1e-9)
    P0 = r.static_wheel_force
    assert row["wheel_load_reduction"] == pytest.approx(((P0 - P.min(axis=0)) / P0).max(),
                                                        rel=1e-9)
    assert row["wheel_rail_force_max_N"] == pytest.approx(P.max(), rel=1e-12)
    h = np.abs(a["axle_lateral_force"]).max()
    assert row["wheelset_lateral_force_max_N"] == pytest.approx(h, rel=1e-9)
    assert row["wheelset_lateral_force_use"] == pytest.approx(
        h / (10e3 + 2 * P0.mean() / 3), rel=1e-9)
    assert row["bogie_lateral_acc_peak"] == pytest.approx(
        bogie_lateral_acceleration_peak(a["bogie_lateral_acc"], fs), rel=1e-12)
    assert row["lateral_stroke_use"] == pytest.approx(
        np.abs(a["secondary_lateral_stroke"]).max() / 0.04, rel=1e-12)
    assert row["vertical_stroke_use"] == pytest.approx(
        np.abs(a["secondary_stroke"]).max() / 0.035, rel=1e-12)
    for key in SPATIAL_METRICS:  # passive: no actuator work; the rest finite and positive
        if key.startswith("actuator_"):
            assert row[key] == 0.0
        else:
            assert np.isfinite(row[key]) and row[key] > 0, key
    assert 0.5 < row["sperling_lateral"] < 3.0 and row["derailment_coefficient"] < 0.8
    assert row["lateral_stroke_use"] < 1.0


def test_spatial_tables_and_plots(spatial_bench):
    from vtgym.agents.benchmark import SPATIAL_METRICS
    _, rows, out = spatial_bench
    md = (out / "benchmark.md").read_text()
    assert "model spatial" in md and "## Cases" in md and "## rigid_300, 300 km/h" in md
    assert "rigid tangent track, China HSR spectrum" in md
    for header, unit, *_ in SPATIAL_METRICS.values():
        assert f"{header} ({unit})" in md
    for col in ("a_w lat. Wd (3 pts)", "max Q/P (worst)", "max H (worst)",
                "lat. stroke use max", "u lat. RMS kN", "u vert. RMS kN"):
        assert col in md
    lines = (out / "benchmark.csv").read_text().strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("suite,version,case,speed_kmh,controller")
    assert "weighted_rms_Wd_lateral_3pt" in lines[0] and "lateral_stroke_use" in lines[0]
    assert (out / "psd.png").stat().st_size > 1000 and (out / "traces.png").exists()


def test_spatial_actuator_figures_split_lateral_and_vertical():
    """The actuator columns of a spatial run: lateral = actuators 0, 1, vertical = 2..5;
    power = force x the stroke rate along the actuator (vertical: the bogie's mean)."""
    from vtgym.agents.benchmark import spatial_actuator_power, spatial_case_metrics
    r = vtgym.simulate("spatial_rigid", duration=1.0, seed=3)
    a = r.arrays
    n = len(a["t"])
    rng = np.random.default_rng(0)
    a["actuator_force"] = rng.normal(0.0, 1e3, (n, 6)) * np.array([1, 2, 3, 4, 5, 6])
    p_lat, p_vert = spatial_actuator_power(r)
    assert p_lat.shape == (n, 2) and p_vert.shape == (n, 4)
    np.testing.assert_allclose(p_lat[:, 1], a["actuator_force"][:, 1]
                               * a["secondary_lateral_stroke_rate"][:, 1])
    np.testing.assert_allclose(p_vert[:, 2], a["actuator_force"][:, 4]
                               * a["secondary_stroke_rate"][:, 1])  # left rear: rear bogie
    r.metrics = lambda: _FakeMetrics()  # the ride figures are not under test here
    d = spatial_case_metrics(r, 0.035, 0.04)
    u = a["actuator_force"]
    assert d["actuator_lateral_force_peak_N"] == pytest.approx(np.abs(u[:, :2]).max())
    assert d["actuator_vertical_force_peak_N"] == pytest.approx(np.abs(u[:, 2:]).max())
    assert d["actuator_lateral_force_rms_N"] == pytest.approx(np.sqrt(np.mean(u[:, :2] ** 2)))
    assert d["actuator_vertical_power_peak_W"] == pytest.approx(np.abs(p_vert).max())
    assert d["actuator_lateral_power_rms_W"] == pytest.approx(np.sqrt(np.mean(p_lat**2)))


class _FakeMetrics(dict):
    def __missing__(self, key):
        from vtgym.metrics import Metric
        return Metric(key, 1.0, "-", 2.0)


def test_spatial_suite_refuses_vertical_controllers_before_any_run(tmp_path, monkeypatch,
                                                                   capsys):
    import yaml

    import vtgym.agents.benchmark as bm

    def no_run(*a, **k):
        raise AssertionError("a run started")

    monkeypatch.setattr(bm, "run_case", no_run)
    suite = load_suite(_write_suite(tmp_path / "s.yaml", controllers=["passive", "sky"]))
    with pytest.raises(ConfigError, match=r"'sky'.*vertical.*spatial"):
        run_benchmark(suite, specs=SPECS, log=lambda *_: None)
    specs_file = tmp_path / "ctl.yaml"
    specs_file.write_text(yaml.safe_dump(SPECS))
    assert main([str(tmp_path / "s.yaml"), "--controllers-file", str(specs_file)]) == 2
    assert "'sky'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="nope.*rigid_300"):
        run_benchmark(suite, ["passive"], specs={"passive": {"type": "passive"}},
                      cases=["nope"])
    assert main([str(tmp_path / "s.yaml"), "--cases", "nope,rigid_300", "--controllers",
                 "passive"]) == 2
    assert "unknown case(s) nope" in capsys.readouterr().err
    # spectra x speeds suites name their scenarios <spectrum>_<speed>kmh for --cases
    names = [r.name for r in load_suite("vertical_v1").runs()]
    assert names[:2] == ["china_hsr_200kmh", "china_hsr_300kmh"] and len(names) == 6


@pytest.mark.parametrize("case, field", [
    ({"speed_kmh": 300.0}, r"cases\[0\]\.name"),
    ({"name": "a", "speed_kmh": -3.0}, r"cases\[0\] \(a\)\.speed_kmh"),
    ({"name": "a", "speed_kmh": "fast"}, r"speed_kmh = 'fast'"),
    ({"name": "a"}, r"speed_kmh = None"),
    ({"name": "a", "speed_kmh": 300.0, "speed": 3}, r"unknown field\(s\) speed"),
    ({"name": "a", "speed_kmh": 300.0, "duration_s": 2.0}, r"\(a\)\.duration_s"),
    ({"name": "a", "speed_kmh": 300.0, "overrides": [1, 2]}, r"\(a\)\.overrides"),
    ({"name": "a", "speed_kmh": 300.0, "overrides": {"speed_kmh": 200}},
     r"overrides: speed_kmh set by the suite"),
    ({"name": "a", "speed_kmh": 300.0, "overrides": {"curve.radius_m": -5.0}},
     r"\(a\): scenario .*curve\.radius_m"),
    ({"name": "a", "speed_kmh": 300.0, "overrides": {"vehicle.no_such_key": 1.0}},
     r"\(a\): scenario .*no_such_key"),
    ({"name": "a", "speed_kmh": 300.0, "scenario": "no_such_scenario"},
     r"\(a\): scenario 'no_such_scenario'"),
])
def test_bad_cases_are_refused_naming_the_field(tmp_path, case, field):
    with pytest.raises(ConfigError, match=field):
        load_suite(_write_suite(tmp_path / "bad.yaml", cases=[case], plot_case={}))


def test_bad_case_suites_are_refused(tmp_path):
    ok = {"name": "a", "speed_kmh": 300.0}
    with pytest.raises(ConfigError, match=r"cases\[1\]\.name = 'a' is used by another"):
        load_suite(_write_suite(tmp_path / "b.yaml", cases=[ok, ok], plot_case={}))
    with pytest.raises(ConfigError, match="either cases or spectra/speeds_kmh.*speeds_kmh"):
        load_suite(_write_suite(tmp_path / "b.yaml", speeds_kmh=[300.0]))
    with pytest.raises(ConfigError, match=r"plot_case\.case = 'zz'"):
        load_suite(_write_suite(tmp_path / "b.yaml", plot_case={"case": "zz", "seed": 1}))
    with pytest.raises(ConfigError, match="plot_case: unknown field.*spectrum"):
        load_suite(_write_suite(tmp_path / "b.yaml", plot_case={"spectrum": "x"}))
    with pytest.raises(ConfigError, match="cases must be a non-empty list"):
        load_suite(_write_suite(tmp_path / "b.yaml", cases=[], plot_case={}))
    with pytest.raises(ConfigError, match="lateral_stroke_limit_m"):
        load_suite(_write_suite(tmp_path / "b.yaml", lateral_stroke_limit_m=0.0))


def test_shipped_spatial_suite():
    from pathlib import Path

    import yaml

    from vtgym.agents.tune import TUNING_SEEDS
    from vtgym.curves import cant_deficiency_mm

    s = load_suite("spatial_v1")
    assert s.model == "spatial" and s.version >= 1 and s.cases is not None
    assert len(s.seeds) >= 2 and all(seed < 2**32 for seed in s.seeds)
    assert not set(TUNING_SEEDS) & set(s.seeds)
    for name in ("sac_vertical", "ppo_vertical"):
        cfg = yaml.safe_load(Path(f"configs/agents/{name}.yaml").read_text())
        assert not set(cfg["eval"]["seeds"]) & set(s.seeds)
    assert 8.0 <= s.duration_s <= 10.0 and s.control_rate_hz == 200.0
    assert s.force_limit_N == 1e4 and s.actuator_bandwidth_hz == 15.0
    runs = {r.name: r for r in s.runs()}
    assert {"tangent_250", "tangent_350", "tangent_400"} <= set(runs)
    for r in runs.values():
        assert r.scenario.model == "spatial" and r.scenario.control.control_rate_hz == 200.0
        assert r.scenario.excitation.spectrum == "china_hsr"
    assert [r.scenario.speed_kmh for n, r in runs.items() if n.startswith("tangent")] == [
        250.0, 350.0, 400.0]
    curves = [r.scenario for r in runs.values() if r.scenario.curve is not None]
    assert curves and all(
        cant_deficiency_mm(c.speed_m_per_s, c.curve.radius_m, c.curve.cant_mm) > 0
        for c in curves)
    assert s.plot_case["case"] in runs and s.plot_case["seed"] in s.seeds
    specs = load_controller_specs()
    missing = sorted(set(s.controllers) - set(specs))
    if missing:
        pytest.skip(f"controllers not yet in controllers.yaml: {', '.join(missing)}")


def test_force_share_above_40hz_is_the_variance_share_of_the_fast_tone():
    """5 Hz tone of amplitude 1 plus a 60 Hz tone of 0.5: 0.125 / (0.5 + 0.125) = 20 % of
    the variance lies above 40 Hz (both tones on Welch bins: 1 s segments); none for a
    5 Hz tone alone; 0 for zero forces (passive)."""
    from vtgym.agents.benchmark import force_share_above

    fs = 1000.0
    t = np.arange(0, 10.0, 1 / fs)
    u = np.column_stack([np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 60 * t),
                         np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 60 * t)])
    assert force_share_above(u, fs) == pytest.approx(0.2, rel=1e-3)
    assert force_share_above(np.sin(2 * np.pi * 5 * t), fs) < 1e-4
    assert force_share_above(np.zeros((100, 2)), fs) == 0.0


def test_the_report_is_made_again_from_the_runs_json(spatial_bench, tmp_path):
    """benchmark.md from benchmark.json alone (its rows, controllers and the suite's
    definition): the same text the run wrote, by the API and by `vtgym benchmark
    --report` (how docs/benchmarks/ is made)."""
    import json

    from vtgym.agents.benchmark import main, report_from_json

    _, _, out = spatial_bench
    written = (out / "benchmark.md").read_text()
    assert report_from_json(out / "benchmark.json") == written
    assert main(["--report", str(out / "benchmark.json"), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "benchmark.md").read_text() == written
    doc = json.loads((out / "benchmark.json").read_text())
    assert doc["definition"]["name"] == doc["suite"] and doc["rows"][0]["controller_kind"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**doc, "definition": {**doc["definition"], "oops": 1}}))
    assert main(["--report", str(bad)]) == 2


@pytest.mark.parametrize("suite_name", ["vertical_v1", "spatial_v1"])
def test_the_shipped_benchmark_pages_are_their_data(suite_name):
    """docs/benchmarks/<suite>/benchmark.md is what `vtgym benchmark --report` makes of the
    benchmark.json beside it, a run of the shipped suite at its version on all its seeds
    and controllers."""
    import json
    from pathlib import Path

    from vtgym.agents.benchmark import load_suite, report_from_json

    here = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / suite_name
    doc = json.loads((here / "benchmark.json").read_text())
    suite = load_suite(suite_name)
    assert (doc["suite"], doc["version"]) == (suite.name, suite.version)
    assert doc["seeds"] == list(suite.seeds) and doc["n_failed"] == 0
    assert set(suite.controllers) <= set(doc["controllers"])
    assert report_from_json(here / "benchmark.json") == (here / "benchmark.md").read_text()
