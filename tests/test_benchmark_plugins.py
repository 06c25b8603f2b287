"""Your own controller in the benchmark (import path, entry point, Python objects) and the
runs that fail: a failed row with its reason and time, the suite goes on, the exit code
says so, NaN never reaches an actuator (issue 35)."""

from dataclasses import replace
from pathlib import Path

import pytest
import yaml

import vtgym.agents.registry as registry
from vtgym.agents.benchmark import (
    EXIT_RUNS_FAILED,
    completed,
    load_suite,
    main,
    markdown_report,
    run_benchmark,
)

MODULE = '''
import numpy as np


class FromScenario:
    """The control rate from the scenario, as the shipped controllers take it."""

    models = ("vertical",)

    @classmethod
    def from_scenario(cls, scenario, **kw):
        kw.setdefault("control_rate_hz", scenario.control.control_rate_hz)
        return cls(**kw)


class StrokeDamper(FromScenario):
    """A damper on the secondary stroke rate: u_j = -gain * stroke_rate_j."""

    def __init__(self, gain_Ns_per_m=2.0e4, control_rate_hz=200.0, name=None):
        self.gain = float(gain_Ns_per_m)
        self.control_rate_hz = float(control_rate_hz)
        self.name = name

    def __call__(self, m):
        return -self.gain * np.asarray(m["secondary_stroke_rate"], float)


def stroke_damper(scenario, gain_Ns_per_m=2.0e4):
    """The same as a plain factory function."""
    return StrokeDamper.from_scenario(scenario, gain_Ns_per_m=gain_Ns_per_m)


class Misbehaving(FromScenario):
    """From t_bad_s on: raises, returns NaN or a wrongly shaped command."""

    def __init__(self, how, t_bad_s=1.0, control_rate_hz=200.0):
        self.how, self.t_bad, self.control_rate_hz = how, t_bad_s, control_rate_hz

    def __call__(self, m):
        if m["t"] < self.t_bad:
            return np.zeros(2)
        if self.how == "raise":
            raise RuntimeError("sensor bus timeout")
        if self.how == "nan":
            return np.array([np.nan, 0.0])
        return np.zeros(3)
'''


@pytest.fixture(scope="module")
def plugin_module(tmp_path_factory):
    """A user's module on sys.path, outside the package."""
    import sys

    d = tmp_path_factory.mktemp("user_module")
    (d / "my_controllers.py").write_text(MODULE)
    sys.path.insert(0, str(d))
    yield d
    sys.path.remove(str(d))
    sys.modules.pop("my_controllers", None)


@pytest.fixture(scope="module")
def suite():
    s = load_suite()
    return replace(s, duration_s=5.0, speeds_kmh=(250.0,), spectra=s.spectra[:1],
                   seeds=(4242,), controllers=("passive",), plot_case={})


def quiet(*_):
    pass


def test_a_controller_by_import_path_by_entry_point_and_from_python_runs_the_same(
        plugin_module, suite, monkeypatch):
    """The same stroke damper named four ways gives the same row to the last bit: an
    import path in a spec, an installed entry point, a factory function, an instance."""
    import my_controllers

    class EntryPoint:
        name = "stroke_damper"

        @staticmethod
        def load():
            return my_controllers.StrokeDamper

    monkeypatch.setattr(registry, "installed_controllers",
                        lambda: {"stroke_damper": EntryPoint})
    base = load_suite()
    scenario = base.runs()[0].scenario
    controllers = {
        "passive": {"type": "passive"},
        "by_path": {"type": "my_controllers:StrokeDamper", "gain_Ns_per_m": 2.0e4},
        "by_entry_point": {"type": "stroke_damper", "gain_Ns_per_m": 2.0e4},
        "by_factory": my_controllers.stroke_damper,
        "by_instance": my_controllers.StrokeDamper.from_scenario(scenario),
    }
    rows = run_benchmark(suite, controllers=controllers, log=quiet)
    assert not [r for r in rows if r.get("failed")]
    by = {r["controller"]: r for r in rows}
    ref = by["by_path"]
    for name in ("by_entry_point", "by_factory", "by_instance"):
        assert by[name]["weighted_rms_Wb_3pt"] == ref["weighted_rms_Wb_3pt"]
        assert by[name]["actuator_force_rms_N"] == ref["actuator_force_rms_N"]
    # and it acted (a 20 kN s/m damper beside the passive one: a stiffer ride, +8 %)
    assert abs(ref["weighted_rms_Wb_3pt"] / by["passive"]["weighted_rms_Wb_3pt"] - 1) > 0.03
    assert ref["actuator_force_rms_N"] > 50.0


def test_an_unknown_type_is_refused_with_what_is_allowed(tmp_path, plugin_module):
    f = tmp_path / "mine.yaml"
    f.write_text(yaml.safe_dump({"x": {"type": "my_controllers:NoSuchClass"}}))
    with pytest.raises(ValueError, match="has no 'NoSuchClass'"):
        registry.load_controller_specs(f)
    f.write_text(yaml.safe_dump({"x": {"type": "no_such_module_here:Thing"}}))
    with pytest.raises(ValueError, match="cannot import 'no_such_module_here'"):
        registry.load_controller_specs(f)
    f.write_text(yaml.safe_dump({"x": {"type": "skyhookk"}}))
    with pytest.raises(ValueError, match="import path 'package.module:Name'"):
        registry.load_controller_specs(f)


@pytest.fixture(scope="module")
def failing(plugin_module, suite, tmp_path_factory):
    """Four misbehaving controllers and a good one: every run gives a row."""
    out = tmp_path_factory.mktemp("failing")
    controllers = {
        "passive": {"type": "passive"},
        "raises": {"type": "my_controllers:Misbehaving", "how": "raise"},
        "nan": {"type": "my_controllers:Misbehaving", "how": "nan"},
        "shape": {"type": "my_controllers:Misbehaving", "how": "shape"},
        "rate": {"type": "my_controllers:StrokeDamper", "control_rate_hz": 500.0},
        "good": {"type": "my_controllers:StrokeDamper"},
    }
    log = []
    rows = run_benchmark(suite, controllers=controllers, log=log.append, out_dir=out,
                         plots=False)
    return rows, log, out, controllers


def test_failed_runs_are_rows_with_their_reason_and_time(failing):
    rows, log, out, _ = failing
    by = {r["controller"]: r for r in rows}
    assert len(rows) == 6 and {r["controller"] for r in completed(rows)} == {"passive", "good"}
    assert "RuntimeError: sensor bus timeout" in by["raises"]["failed"]
    assert by["raises"]["failed_at_t_s"] == pytest.approx(1.0, abs=0.006)  # a 200 Hz call
    # a NaN command is refused before it reaches the actuator: the run stops at it
    assert "ValueError" in by["nan"]["failed"] and "finite" in by["nan"]["failed"]
    assert by["nan"]["failed_at_t_s"] == pytest.approx(1.0, abs=0.006)
    assert "shape" in by["shape"]["failed"] and "(2,)" in by["shape"]["failed"]
    assert "built for 500 Hz" in by["rate"]["failed"] and "200 Hz" in by["rate"]["failed"]
    assert by["rate"]["failed_at_t_s"] is None  # before the run
    assert sum("FAILED" in line for line in log) == 4
    # the CSV holds every row (written as they finished), the report lists the failures
    import csv

    with open(out / "benchmark.csv") as f:
        csv_rows = list(csv.DictReader(f))
    assert [r["controller"] for r in csv_rows] == [r["controller"] for r in rows]
    assert csv_rows[1]["failed"].startswith("RuntimeError") and csv_rows[0]["failed"] == ""
    md = (out / "benchmark.md").read_text()
    assert "## Failed runs" in md and "sensor bus timeout" in md
    table = md.split("## Failed runs")[0]
    assert "| good |" in table and "| raises |" not in table


def test_the_report_of_rows_with_failures_tables_only_the_finished(failing, suite):
    rows, _, _, controllers = failing
    md = markdown_report(suite, rows, list(controllers))
    assert md.count("| nan |") == 1  # in the failures' list only


def test_the_cli_runs_your_file_beside_the_shipped_and_exits_4_on_a_failed_run(
        plugin_module, tmp_path, monkeypatch):
    """`vtgym benchmark --controllers-file mine.yaml`: the shipped specs plus yours, your
    controllers beside the suite's; a failed run: exit code 4, the others' tables."""
    suite_file = tmp_path / "tiny.yaml"
    s = yaml.safe_load(Path(registry.preset_dir("benchmarks") / "vertical_v1.yaml").read_text())
    s.update(name="tiny", duration_s=5.0, speeds_kmh=[250.0], spectra=s["spectra"][:1],
             seeds=[4242], controllers=["passive", "skyhook"])
    s.pop("plot_case", None)
    suite_file.write_text(yaml.safe_dump(s))
    mine = tmp_path / "mine.yaml"
    mine.write_text(yaml.safe_dump(sort_keys=False, data={
        "stroke_damper": {"type": "my_controllers:StrokeDamper", "gain_Ns_per_m": 2.0e4},
        "flaky": {"type": "my_controllers:Misbehaving", "how": "raise"}}))
    rc = main([str(suite_file), "--controllers-file", str(mine), "--out",
               str(tmp_path / "out"), "--no-plots"])
    assert rc == EXIT_RUNS_FAILED == 4
    import csv

    with open(tmp_path / "out" / "benchmark.csv") as f:
        got = [(r["controller"], bool(r["failed"])) for r in csv.DictReader(f)]
    assert got == [("passive", False), ("skyhook", False), ("stroke_damper", False),
                   ("flaky", True)]


def test_the_example_runs_and_its_controller_beats_passive(capsys):
    """examples/benchmark_own_controller.py as shipped (one case, one seed): its
    controller lowers the ride index against passive (measured -39 %)."""
    import importlib.util

    path = Path(__file__).resolve().parent.parent / "examples" / "benchmark_own_controller.py"
    spec = importlib.util.spec_from_file_location("benchmark_own_controller", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main([])
    table = capsys.readouterr().out
    mine = next(line for line in table.splitlines() if line.startswith("| mine |"))
    change = float(mine.split("|")[2].strip().rstrip("%").strip())
    assert change < -20.0


def test_a_process_pool_gives_the_serial_rows_bit_for_bit(suite, plugin_module):
    """workers=2 (the CLI's default on this machine: its cores) against workers=1: the
    same rows, in the same order; a user's module reaches the spawned workers."""
    controllers = {"passive": {"type": "passive"}, "sky": {"type": "skyhook",
                   "c_sky_Ns_per_m": 1.0e6},
                   "mine": {"type": "my_controllers:StrokeDamper"}}
    serial = run_benchmark(suite, controllers=controllers, log=quiet, workers=1)
    pooled = run_benchmark(suite, controllers=controllers, log=quiet, workers=2)
    assert serial == pooled
