"""The controller benchmark: every controller on a versioned suite of scenarios and held-out
irregularity seeds, through ``vtgym.simulate``; Markdown and CSV tables and plots.

``vtgym benchmark [SUITE.yaml] [--controllers a,b] [--cases c,d] [--out DIR]``, or
``python -m agents.benchmark``. The shipped suites are ``configs/benchmarks/vertical_v1.yaml``
(vertical model: spectra x speeds on one base scenario) and ``spatial_v1.yaml`` (spatial
model: explicit ``cases``, each a base scenario, a speed and dotted-key overrides, e.g. a
curve or a worn wheel-rail pair; lateral and vertical figures, :data:`SPATIAL_METRICS`).

Every active controller drives the same actuator model (:class:`LaggedActuator`: the env's
first-order lag and rate limit, saturated at the suite's force limit), so the classical and
the learnt controllers meet the same hardware.

The seed rule: a shipped suite scores each case on at least :data:`MIN_SUITE_SEEDS` held-
out seeds. The tables rank on paired differences (each seed's run against another
controller's on the same irregularity), whose 95 % t interval over n seeds is
t(0.975, n - 1) s_d / sqrt(n): 9.0 s_d at two seeds, 1.05 s_d at six. On spatial_v1 six
seeds give half-widths of 8-11 % on the ranking metric against gaps of 10-43 % between the
best controller and the runner-up: every case separates but the curve's, whose two best
are the same lateral controller (at two seeds none did).
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import math
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

import vtgym
from vtgym.config import ConfigError, load_scenario, load_yaml, preset_dir
from vtgym.physics import model_names
from vtgym.physics.spatial.model import SpatialModel
from vtgym.runtime import single_blas_thread
from vtgym.simulation import check_controller_model

from .controllers import LaggedActuator, PassiveController
from .registry import load_controller_specs, make_controller
from .scheduled import check_scheduled_specs, inline_parts

# the exit code of a suite that ran with failed runs (0: all finished, 2: refused before)
EXIT_RUNS_FAILED = 4
# the seed rule (module doc): the fewest seeds a shipped suite scores each case on
MIN_SUITE_SEEDS = 6

__all__ = ["Suite", "SuiteCase", "load_suite", "run_benchmark", "run_case", "case_metrics",
           "METRICS", "SPATIAL_METRICS", "metrics_table"]

class Kilo(str):
    """A format string that shows a value given in SI (N, W) in kilo units (kN, kW): the
    rows, CSV and JSON hold SI under the names ``*_N``, ``*_W``; the tables say kN, kW."""

    def format(self, *args, **kw):
        return str.format(self, *(a * 1e-3 for a in args), **kw)


# name: (header, unit shown, format, lower is better?)
METRICS = {
    "weighted_rms_Wb_3pt": ("a_w (Wb, 3 pts)", "m/s^2", "{:.4f}", True),
    "weighted_rms_Wb": ("a_w (Wb, centre)", "m/s^2", "{:.4f}", True),
    "sperling_vertical": ("W_z centre", "-", "{:.2f}", True),
    "sperling_vertical_ends": ("W_z ends", "-", "{:.2f}", True),
    "carbody_acc_9985": ("a 99.85 %", "m/s^2", "{:.3f}", True),
    "wheel_rail_force_max_N": ("max P", "kN", Kilo("{:.1f}"), True),
    "wheel_load_reduction": ("max dP/P", "-", "{:.3f}", True),
    "actuator_force_rms_N": ("u RMS", "kN", Kilo("{:.2f}"), True),
    "actuator_force_peak_N": ("u peak", "kN", Kilo("{:.2f}"), True),
    "actuator_power_rms_W": ("power RMS", "kW", Kilo("{:.2f}"), True),
    "actuator_power_peak_W": ("power peak", "kW", Kilo("{:.2f}"), True),
    "stroke_use": ("stroke use", "-", "{:.2f}", True),
    "actuator_force_share_above_40hz": ("u PSD > 40 Hz", "-", "{:.2%}", True),
}
# relative changes in the tables only for these (actuator figures are zero for passive)
# (not the stroke use: against a passive stroke of a few mm a change reads +1487 %; the
# limits table gives it absolute, as a share of the clearance)
RELATIVE = ("weighted_rms_Wb_3pt", "weighted_rms_Wb", "sperling_vertical",
            "sperling_vertical_ends", "carbody_acc_9985", "wheel_rail_force_max_N",
            "wheel_load_reduction")

# the spatial model's figures (case_metrics of a spatial run): lateral and vertical ride,
# lateral and vertical safety, the actuators split lateral (0, 1) / vertical (2..5)
SPATIAL_METRICS = {
    "weighted_rms_Wd_lateral_3pt": ("a_w lat. (Wd, 3 pts)", "m/s^2", "{:.4f}", True),
    "weighted_rms_Wb_3pt": ("a_w vert. (Wb, 3 pts)", "m/s^2", "{:.4f}", True),
    "sperling_lateral": ("W_y centre", "-", "{:.2f}", True),
    "sperling_lateral_ends": ("W_y ends", "-", "{:.2f}", True),
    "sperling_vertical": ("W_z centre", "-", "{:.2f}", True),
    "sperling_vertical_ends": ("W_z ends", "-", "{:.2f}", True),
    "derailment_coefficient": ("max Q/P", "-", "{:.3f}", True),
    "wheel_load_reduction": ("max dP/P", "-", "{:.3f}", True),
    "wheel_rail_force_max_N": ("max P", "kN", Kilo("{:.1f}"), True),
    "wheelset_lateral_force_max_N": ("max H", "kN", Kilo("{:.2f}"), True),
    "wheelset_lateral_force_use": ("H / Prud'homme", "-", "{:.3f}", True),
    "bogie_lateral_acc_peak": ("bogie lat. acc. peak", "m/s^2", "{:.2f}", True),
    "lateral_stroke_use": ("lat. stroke use", "-", "{:.2f}", True),
    "vertical_stroke_use": ("vert. stroke use", "-", "{:.2f}", True),
    "actuator_lateral_force_rms_N": ("u lat. RMS", "kN", Kilo("{:.2f}"), True),
    "actuator_lateral_force_peak_N": ("u lat. peak", "kN", Kilo("{:.2f}"), True),
    "actuator_lateral_power_rms_W": ("power lat. RMS", "kW", Kilo("{:.2f}"), True),
    "actuator_lateral_power_peak_W": ("power lat. peak", "kW", Kilo("{:.2f}"), True),
    "actuator_vertical_force_rms_N": ("u vert. RMS", "kN", Kilo("{:.2f}"), True),
    "actuator_vertical_force_peak_N": ("u vert. peak", "kN", Kilo("{:.2f}"), True),
    "actuator_vertical_power_rms_W": ("power vert. RMS", "kW", Kilo("{:.2f}"), True),
    "actuator_vertical_power_peak_W": ("power vert. peak", "kW", Kilo("{:.2f}"), True),
    "actuator_force_share_above_40hz": ("u PSD > 40 Hz", "-", "{:.2%}", True),
}
SPATIAL_RELATIVE = ("weighted_rms_Wd_lateral_3pt", "weighted_rms_Wb_3pt", "sperling_lateral",
                    "sperling_lateral_ends", "sperling_vertical", "sperling_vertical_ends",
                    "derailment_coefficient", "wheel_load_reduction", "wheel_rail_force_max_N",
                    "wheelset_lateral_force_max_N", "bogie_lateral_acc_peak")
# safety figures reported for the worst scenario in the summary (relative changes; the
# strokes absolute: stroke_use_max, lateral_stroke_use_max, ...)
WORST = ("wheel_rail_force_max_N", "wheel_load_reduction")
SPATIAL_WORST = ("derailment_coefficient", "wheel_load_reduction", "wheel_rail_force_max_N",
                 "wheelset_lateral_force_max_N", "bogie_lateral_acc_peak")
# the spatial model's actuator groups, by their declared names
LATERAL_ACTUATORS = SpatialModel.actuator_group("lateral")  # lateral front, rear
VERTICAL_ACTUATORS = SpatialModel.actuator_group("vertical")  # left/right front, left/right rear


def _beyond_if_undefined(metric) -> float:
    """A safety index's value, +inf where it has none (Q/P with a wheel off the rail,
    ``Metric.undefined``): beyond any limit, so the run ranks and gates as failed."""
    return math.inf if metric.value is None else metric.value


def metrics_table(model: str) -> tuple[dict, tuple, tuple]:
    """(metrics, relative, worst) of the figures reported for a suite's model."""
    if model == "spatial":
        return SPATIAL_METRICS, SPATIAL_RELATIVE, SPATIAL_WORST
    return METRICS, RELATIVE, WORST


# fields of one case of a suite's ``cases:`` list (see SuiteCase)
CASE_FIELDS = ("name", "scenario", "speed_kmh", "overrides", "duration_s", "description")
# scenario keys the suite sets for every case (a case may not override them)
SUITE_SET_KEYS = ("speed_kmh", "duration_s", "model", "control.control_rate_hz",
                  "control.actuator_force_limit_N")


@dataclass(frozen=True)
class SuiteCase:
    """One scenario of a suite: ``name`` (a row's ``case`` and the table heading), the
    scenario it runs (``scenario``), its ``speed_kmh``, ``row`` (the row's identifying
    columns) and ``description``."""

    name: str
    speed_kmh: float
    scenario: object  # ScenarioConfig
    row: dict
    title: str
    description: str = ""


@dataclass(frozen=True)
class Suite:
    """A benchmark suite (see ``configs/benchmarks/vertical_v1.yaml`` and ``spatial_v1.yaml``
    for the fields). Its scenarios (:meth:`runs`) are either ``spectra`` x ``speeds_kmh`` on
    ``base_scenario``, or, when ``cases`` is given, one per case: a mapping with ``name``,
    ``speed_kmh``, optional ``scenario`` (default ``base_scenario``), ``overrides`` (dotted
    scenario keys, e.g. ``curve.radius_m``, ``track``, ``vehicle.spatial.wheel_profile``),
    ``duration_s`` (default the suite's) and ``description``. ``lateral_stroke_limit_m``:
    the lateral stroke use's reference (spatial model)."""

    name: str
    version: int
    model: str = "vertical"  # the coupled model every case runs on
    base_scenario: str = "default"
    duration_s: float = 10.0
    control_rate_hz: float = 200.0
    force_limit_N: float = 1.0e4
    actuator_bandwidth_hz: float | None = 15.0
    actuator_rate_limit_N_per_s: float = 1.0e6
    stroke_limit_m: float = 0.035
    lateral_stroke_limit_m: float = 0.04  # hs_passenger's lateral bump-stop clearance
    speeds_kmh: tuple = (200.0, 300.0, 350.0)
    spectra: tuple = ({"name": "china_hsr", "spectrum": "china_hsr"},)
    seeds: tuple = (1,)
    controllers: tuple = ("passive",)
    plot_case: dict = field(default_factory=dict)
    description: str = ""
    # explicit cases instead of spectra x speeds: a list of mappings with CASE_FIELDS
    cases: tuple | None = None

    def validate(self, where: str = "suite") -> None:
        def need(cond, msg):
            if not cond:
                raise ConfigError(f"{where}: {msg}")

        # Sperling's index needs one 5 s window, which a run of exactly 5 s fills
        # (vtgym.metrics.spans_at_least)
        need(self.duration_s >= 5.0, f"duration_s = {self.duration_s} must be >= 5 (Sperling "
                                      "needs 5 s)")
        need(self.control_rate_hz > 0, "control_rate_hz must be > 0")
        need(self.force_limit_N > 0, "force_limit_N must be > 0")
        need(self.stroke_limit_m > 0, "stroke_limit_m must be > 0")
        need(self.actuator_bandwidth_hz is None or self.actuator_bandwidth_hz > 0,
             f"actuator_bandwidth_hz = {self.actuator_bandwidth_hz} must be > 0 (or null: ideal)")
        need(self.actuator_rate_limit_N_per_s > 0,
             f"actuator_rate_limit_N_per_s = {self.actuator_rate_limit_N_per_s} must be > 0")
        need(self.model in model_names(),
             f"model = {self.model!r}; allowed: {', '.join(model_names())}")
        need(int(self.version) == self.version and self.version >= 1,
             f"version = {self.version} must be a whole number >= 1")
        need(_is_number(self.lateral_stroke_limit_m) and self.lateral_stroke_limit_m > 0,
             f"lateral_stroke_limit_m = {self.lateral_stroke_limit_m!r} must be > 0")
        if self.cases is None:
            need(len(self.speeds_kmh) > 0 and all(0 < v <= 600 for v in self.speeds_kmh),
                 f"speeds_kmh = {list(self.speeds_kmh)} must be in (0, 600]")
            need(len(self.spectra) > 0
                 and all("name" in s and "spectrum" in s for s in self.spectra),
                 "spectra: each needs 'name' and 'spectrum'")
        need(len(self.seeds) > 0 and all(int(s) == s and 0 <= s < 2**32 for s in self.seeds),
             "seeds must be whole numbers in [0, 2**32) (training draws its seeds above)")
        need("passive" in self.controllers, "controllers must include 'passive' (the reference)")
        if self.cases is not None:
            self._validate_cases(where)
        self._validate_plot_case(where)

    def _validate_cases(self, where: str) -> None:
        if not isinstance(self.cases, (list, tuple)) or not self.cases:
            raise ConfigError(f"{where}: cases must be a non-empty list of mappings with "
                              f"{', '.join(CASE_FIELDS)}")
        seen = set()
        for i, c in enumerate(self.cases):
            at = f"{where}: cases[{i}]"
            if not isinstance(c, dict):
                raise ConfigError(f"{at} must be a mapping with {', '.join(CASE_FIELDS)}, got "
                                  f"{c!r}")
            unknown = sorted(set(c) - set(CASE_FIELDS))
            if unknown:
                raise ConfigError(f"{at}: unknown field(s) {', '.join(map(str, unknown))}; "
                                  f"allowed: {', '.join(CASE_FIELDS)}")
            name = c.get("name")
            if not isinstance(name, str) or not name.strip() or "," in name:
                raise ConfigError(f"{at}.name = {name!r} must be a non-empty string without "
                                  "commas")
            if name in seen:
                raise ConfigError(f"{at}.name = {name!r} is used by another case")
            seen.add(name)
            at = f"{where}: cases[{i}] ({name})"
            v = c.get("speed_kmh")
            if not (_is_number(v) and 0 < v <= 600):
                raise ConfigError(f"{at}.speed_kmh = {v!r} must be a number in (0, 600]")
            d = c.get("duration_s")
            if d is not None and not (_is_number(d) and d >= 5.0):
                raise ConfigError(f"{at}.duration_s = {d!r} must be >= 5 (Sperling needs 5 s)"
                                  " or left out (the suite's duration_s)")
            sc = c.get("scenario")
            if sc is not None and not (isinstance(sc, str) and sc):
                raise ConfigError(f"{at}.scenario = {sc!r} must be a scenario preset name or "
                                  "a YAML path")
            if not isinstance(c.get("description", ""), str):
                raise ConfigError(f"{at}.description must be a string")
            over = c.get("overrides") or {}
            if not isinstance(over, dict) or not all(isinstance(k, str) for k in over):
                raise ConfigError(f"{at}.overrides = {over!r} must be a mapping of dotted "
                                  "scenario keys to values, e.g. {curve.radius_m: 7000}")
            clash = sorted(k for k in over if k in SUITE_SET_KEYS)
            if clash:
                raise ConfigError(f"{at}.overrides: {', '.join(clash)} set by the suite (or "
                                  "the case's speed_kmh / duration_s); not a case override")
            try:
                self.case_scenario(c)
            except ConfigError as e:
                raise ConfigError(f"{at}: scenario {sc or self.base_scenario!r} with "
                                  f"overrides: {e}") from None

    def _validate_plot_case(self, where: str) -> None:
        pc = self.plot_case or {}
        if not isinstance(pc, dict):
            raise ConfigError(f"{where}: plot_case must be a mapping")
        allowed = ("case", "seed") if self.cases is not None else ("spectrum", "speed_kmh",
                                                                    "seed")
        unknown = sorted(set(pc) - set(allowed))
        if unknown:
            raise ConfigError(f"{where}: plot_case: unknown field(s) {', '.join(unknown)}; "
                              f"allowed: {', '.join(allowed)}")
        if self.cases is not None and "case" in pc and pc["case"] not in [
                c["name"] for c in self.cases]:
            raise ConfigError(f"{where}: plot_case.case = {pc['case']!r} is not one of the "
                              f"cases {', '.join(c['name'] for c in self.cases)}")

    def scenario(self, spectrum: dict, speed_kmh: float):
        over = {"speed_kmh": float(speed_kmh), "duration_s": self.duration_s,
                "excitation.spectrum": spectrum["spectrum"],
                "control.control_rate_hz": self.control_rate_hz, "model": self.model,
                "control.actuator_force_limit_N": self.force_limit_N}
        if spectrum.get("spectrum_class") is not None:
            over["excitation.spectrum_class"] = int(spectrum["spectrum_class"])
        sc = load_scenario(self.base_scenario, overrides=over)
        return sc.replace(name=f"{spectrum['name']}_{speed_kmh:g}kmh")

    def case_scenario(self, case: dict):
        """The scenario of one of ``cases``: its base scenario with its overrides, then the
        suite's speed (the case's), duration, control rate, model and force limit."""
        over = dict(case.get("overrides") or {})
        over.update({"speed_kmh": float(case["speed_kmh"]),
                     "duration_s": float(case.get("duration_s") or self.duration_s),
                     "control.control_rate_hz": self.control_rate_hz, "model": self.model,
                     "control.actuator_force_limit_N": self.force_limit_N})
        sc = load_scenario(case.get("scenario") or self.base_scenario, overrides=over)
        return sc.replace(name=case["name"])

    def runs(self) -> list[SuiteCase]:
        """The suite's scenarios in order: its ``cases``, else spectra x speeds."""
        if self.cases is not None:
            return [SuiteCase(c["name"], float(c["speed_kmh"]), self.case_scenario(c),
                              {"case": c["name"], "speed_kmh": float(c["speed_kmh"])},
                              f"{c['name']}, {float(c['speed_kmh']):g} km/h",
                              " ".join(str(c.get("description", "")).split()))
                    for c in self.cases]
        return [SuiteCase(f"{sp['name']}_{float(v):g}kmh", float(v), self.scenario(sp, v),
                          {"spectrum": sp["name"], "speed_kmh": float(v)},
                          f"{sp['name']}, {v:g} km/h")
                for sp in self.spectra for v in self.speeds_kmh]


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def load_suite(path=None) -> Suite:
    """A suite from YAML: a path, or the name of a shipped suite (default ``vertical_v1``)."""
    if path is None:
        path = "vertical_v1"
    p = Path(path)
    if not p.is_file():
        shipped = preset_dir("benchmarks") / f"{path}.yaml"
        if not shipped.is_file():
            names = sorted(q.stem for q in preset_dir("benchmarks").glob("*.yaml"))
            raise FileNotFoundError(f"benchmark suite {path!r} not found (a file, or one of "
                                    f"{', '.join(names)})")
        p = shipped
    return suite_from_dict(load_yaml(p.read_text()), str(p))


def suite_from_dict(d: dict, where: str = "suite") -> Suite:
    """A suite from its fields (a YAML file's, or a ``benchmark.json``'s ``definition``),
    checked (``where`` names it in the errors)."""
    d = dict(d)
    p = where
    known = set(Suite.__dataclass_fields__)
    unknown = sorted(set(d) - known)
    if unknown:
        raise ConfigError(f"{p}: unknown suite field(s) {', '.join(unknown)}; allowed: "
                          f"{', '.join(sorted(known))}")
    if d.get("cases") is not None:
        both = sorted({"spectra", "speeds_kmh"} & set(d))
        if both:
            raise ConfigError(f"{p}: give either cases or spectra/speeds_kmh, not both "
                              f"({', '.join(both)} given with cases)")
    for k in ("speeds_kmh", "spectra", "seeds", "controllers"):
        if k in d:
            d[k] = tuple(d[k])
    if isinstance(d.get("cases"), list):
        d["cases"] = tuple(d["cases"])
    suite = Suite(**d)
    suite.validate(str(p))
    return suite


CHATTER_HZ = 40.0  # actuator force content above this is chatter (issue 13's criterion)


def force_share_above(u, fs: float, f_c: float = CHATTER_HZ) -> float:
    """Share of the actuator forces' variance (all columns, means removed) above ``f_c``
    Hz, from Welch periodograms (Hann, 1 s segments or the run); 0 for zero forces."""
    from scipy import signal

    u = np.asarray(u, float).reshape(len(u), -1)
    nper = int(min(len(u), round(fs)))
    f, p = signal.welch(u - u.mean(axis=0), fs=fs, nperseg=nper, axis=0)
    total = float(np.sum(p))
    return float(np.sum(p[f > f_c]) / total) if total > 0 else 0.0


def case_metrics(result, stroke_limit_m: float, lateral_stroke_limit_m: float = 0.04) -> dict:
    """The benchmark's figures of one run (plain floats, SI but kN / kW where named):
    :data:`METRICS` for a vertical run, :data:`SPATIAL_METRICS` for a spatial one."""
    a = result.arrays
    if result.model_name == "spatial":
        return spatial_case_metrics(result, stroke_limit_m, lateral_stroke_limit_m)
    fs = 1.0 / float(np.median(np.diff(a["t"])))
    m = result.metrics()
    aw3 = m["weighted_rms_Wb_3pt"].value  # the headline, as metrics() names it
    u = a["actuator_force"]
    power = result.actuator_power
    return {
        "weighted_rms_Wb_3pt": aw3,
        "weighted_rms_Wb": m["weighted_rms_Wb"].value,
        "sperling_vertical": m["sperling_vertical"].value,
        "sperling_vertical_ends": m["sperling_vertical_ends"].value,
        "carbody_acc_9985": m["carbody_acc_9985"].value,
        "wheel_rail_force_max_N": m["wheel_rail_force_max"].value,
        "wheel_load_reduction": m["wheel_load_reduction"].value,
        "actuator_force_rms_N": float(np.sqrt(np.mean(u**2))),
        "actuator_force_peak_N": float(np.max(np.abs(u))),
        "actuator_power_rms_W": float(np.sqrt(np.mean(power**2))),
        "actuator_power_peak_W": float(np.max(np.abs(power))),
        "stroke_use": float(np.max(np.abs(a["secondary_stroke"]))) / stroke_limit_m,
        "actuator_force_share_above_40hz": force_share_above(u, fs),
    }


def spatial_actuator_power(result) -> tuple[np.ndarray, np.ndarray]:
    """(lateral (n, 2), vertical (n, 4)) mechanical power of a spatial run's actuators, W
    (``SimulationResult.actuator_power``: the lateral exact, the vertical with the bogie's
    mean vertical stroke rate)."""
    power = result.actuator_power
    return power[:, LATERAL_ACTUATORS], power[:, VERTICAL_ACTUATORS]


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _peak(x) -> float:
    return float(np.max(np.abs(x)))


def spatial_case_metrics(result, stroke_limit_m: float,
                         lateral_stroke_limit_m: float = 0.04) -> dict:
    """:data:`SPATIAL_METRICS` of a spatial run (``result.metrics()`` and the arrays)."""
    a = result.arrays
    fs = 1.0 / float(np.median(np.diff(a["t"])))
    m = result.metrics()
    # the headlines, as metrics() names them (centre, above the front and the rear bogie)
    aw_lat = m["weighted_rms_Wd_lateral_3pt"].value
    aw_vert = m["weighted_rms_Wb_3pt"].value
    u = a["actuator_force"]
    p_lat, p_vert = spatial_actuator_power(result)
    h = m["wheelset_lateral_force"]
    return {
        "weighted_rms_Wd_lateral_3pt": aw_lat,
        "weighted_rms_Wb_3pt": aw_vert,
        "sperling_lateral": m["sperling_lateral"].value,
        "sperling_lateral_ends": m["sperling_lateral_ends"].value,
        "sperling_vertical": m["sperling_vertical"].value,
        "sperling_vertical_ends": m["sperling_vertical_ends"].value,
        "derailment_coefficient": _beyond_if_undefined(m["derailment_coefficient"]),
        "wheel_load_reduction": m["wheel_load_reduction"].value,
        "wheel_rail_force_max_N": m["wheel_rail_force_max"].value,
        "wheelset_lateral_force_max_N": h.value,
        "wheelset_lateral_force_use": h.value / h.limit,
        "bogie_lateral_acc_peak": m["bogie_lateral_acc_peak"].value,
        "lateral_stroke_use": _peak(a["secondary_lateral_stroke"]) / lateral_stroke_limit_m,
        "vertical_stroke_use": _peak(a["secondary_stroke"]) / stroke_limit_m,
        "actuator_lateral_force_rms_N": _rms(u[:, LATERAL_ACTUATORS]),
        "actuator_lateral_force_peak_N": _peak(u[:, LATERAL_ACTUATORS]),
        "actuator_lateral_power_rms_W": _rms(p_lat),
        "actuator_lateral_power_peak_W": _peak(p_lat),
        "actuator_vertical_force_rms_N": _rms(u[:, VERTICAL_ACTUATORS]),
        "actuator_vertical_force_peak_N": _peak(u[:, VERTICAL_ACTUATORS]),
        "actuator_vertical_power_rms_W": _rms(p_vert),
        "actuator_vertical_power_peak_W": _peak(p_vert),
        "actuator_force_share_above_40hz": force_share_above(u, fs),
    }


class _Watched:
    """A controller seen from the outside: the simulated time of its last call (where a run
    failed), everything else its own."""

    def __init__(self, controller):
        self.controller = controller
        self.t = None

    def __getattr__(self, name):
        return getattr(self.__dict__["controller"], name)

    def reset(self, seed=None):
        if hasattr(self.controller, "reset"):
            self.controller.reset(seed=seed)

    def __call__(self, m):
        self.t = m.get("t")
        return self.controller(m)


def check_control_rate(controller, suite: Suite) -> None:
    """Refuse a controller designed for another control rate than the suite's."""
    rate = getattr(controller, "control_rate_hz", None)
    if rate is not None and not math.isclose(float(rate), suite.control_rate_hz, rel_tol=1e-9):
        raise ValueError(f"controller {getattr(controller, 'name', type(controller).__name__)!r}"
                         f" was built for {float(rate):g} Hz; the suite {suite.name} controls "
                         f"at {suite.control_rate_hz:g} Hz")


def run_case(suite: Suite, scenario, controller, seed: int, watch: _Watched | None = None):
    """One run: the controller (behind the suite's actuator) on a scenario and seed;
    ``watch`` (a :class:`_Watched` around it) keeps the simulated time of its last call."""
    if isinstance(controller, PassiveController):
        ctl = None  # exactly the passive vehicle
    else:
        check_control_rate(controller, suite)
        ctl = LaggedActuator(watch if watch is not None else controller, suite.force_limit_N,
                             suite.control_rate_hz, suite.actuator_bandwidth_hz,
                             suite.actuator_rate_limit_N_per_s)
    # every physics step: the suite's scores (actuator power peaks, force spectra above
    # 40 Hz) are defined on the physics-rate record, whatever the scenarios' record_hz
    return vtgym.simulate(scenario, controller=ctl, seed=int(seed), record_hz="physics")


def failed_row(base: dict, error: BaseException, t_s) -> dict:
    """A run that did not finish: its reason (the error's type and message) and the
    simulated time of the controller's last call (None: before the run started)."""
    return {**base, "failed": f"{type(error).__name__}: {error}".replace("\n", " "),
            "failed_at_t_s": None if t_s is None else float(t_s)}


def completed(rows) -> list[dict]:
    """The rows of runs that finished."""
    return [r for r in rows if not r.get("failed")]


def failed_controllers(rows) -> set:
    return {r["controller"] for r in rows if r.get("failed")}


@single_blas_thread  # the same numbers in any process (a Ray worker, the driver)
def run_pair(suite: Suite, run: SuiteCase, name: str, spec: dict):
    """All seeds of one controller on one scenario of the suite: (rows, the plot case's
    result or None, wall time s). One task of :func:`run_benchmark` (serial or on Ray)."""
    t0 = time.time()
    sc = run.scenario
    rows, trace = [], None
    try:
        ctl = make_controller(name, spec, sc)
    except Exception as e:  # noqa: BLE001 - a failed row, the suite goes on
        ctl, build_error = None, e
    # learned (a stored policy, or a controller saying ``learned = True``) or classical:
    # the tables compare each controller with the best classical one
    learned = (bool(getattr(ctl, "learned", False)) if ctl is not None
               else isinstance(spec, dict) and spec.get("type") == "policy")
    for seed in suite.seeds:
        base = {"suite": suite.name, "version": suite.version, **run.row,
                "controller": name, "seed": int(seed),
                "controller_kind": "learned" if learned else "classical"}
        if ctl is None:
            rows.append(failed_row(base, build_error, None))
            continue
        watch = _Watched(ctl)
        try:
            r = run_case(suite, sc, ctl, seed, watch)
        except Exception as e:  # noqa: BLE001 - raise, NaN, shape, rate: a failed row
            rows.append(failed_row(base, e, watch.t))
            continue
        row = dict(base)
        row.update(case_metrics(r, suite.stroke_limit_m, suite.lateral_stroke_limit_m))
        rows.append(row)
        if _is_plot_case(suite, run, seed):
            trace = r
    return rows, trace, time.time() - t0


def _call(job):
    fn, task = job
    return fn(*task)


def process_executor(workers: int, log=print):
    """``executor(fn, tasks)``: ``fn(*task)`` on a pool of ``workers`` processes, results
    in the tasks' order (so the rows are those of a serial run, bit for bit: every run is
    on one BLAS thread). The workers are spawned (a fresh interpreter each, the parent's
    ``sys.path``, numba's caches loaded once per worker); tasks that cannot be sent to a
    process (a controller that does not pickle: a lambda, a local class) run here."""
    import concurrent.futures as cf
    import multiprocessing as mp
    import pickle

    def executor(fn, tasks):
        try:
            pickle.dumps(tasks)
        except Exception as e:  # noqa: BLE001 - any pickling error: run in-process
            log(f"[benchmark] the tasks do not pickle ({type(e).__name__}: {e}); running "
                f"them in this process")
            for task in tasks:
                yield fn(*task)
            return
        with cf.ProcessPoolExecutor(max_workers=workers,
                                    mp_context=mp.get_context("spawn")) as pool:
            yield from pool.map(_call, [(fn, task) for task in tasks])

    return executor


def run_benchmark(suite: Suite, controllers=None, specs=None, out_dir=None, plots=True,
                  log=print, cases=None, executor=None, workers: int = 1) -> list[dict]:
    """Run the suite; returns one row per (scenario, controller, seed) and, with
    ``out_dir``, writes ``benchmark.csv``, ``benchmark.md`` and the plots there.
    ``workers`` > 1: the (scenario, controller) pairs on that many processes
    (:func:`process_executor`; the same rows); ``executor``: another backend (Ray). A row's
    scenario columns are ``spectrum, speed_kmh`` (spectra x speeds) or ``case, speed_kmh``
    (a suite with ``cases``). ``cases``: only the scenarios of these names (see
    :meth:`Suite.runs`)."""
    specs = dict(specs if specs is not None else load_controller_specs())
    if isinstance(controllers, dict):  # {name: spec mapping, factory or instance}
        specs.update(controllers)
        controllers = list(controllers)
    specs = inline_parts(specs)  # a scheduled controller may name any of these
    names = list(controllers or suite.controllers)
    if "passive" not in names:
        names.insert(0, "passive")
    missing = [n for n in names if n not in specs]
    if missing:
        raise ValueError(f"unknown controller(s) {', '.join(missing)}; the specs file has "
                         f"{', '.join(specs)}")
    check_scheduled_specs(specs, names)  # a bad schedule fails here, not in every run
    runs = suite.runs()
    if cases is not None:
        known = [r.name for r in runs]
        unknown = [c for c in cases if c not in known]
        if unknown or not cases:
            raise ValueError(f"unknown case(s) {', '.join(unknown) or '(none given)'}; the "
                             f"suite {suite.name} has {', '.join(known)}")
        runs = [r for r in runs if r.name in set(cases)]
    # refuse a controller that cannot drive the suite's model before any run starts
    sc0 = runs[0].scenario
    for name in names:
        try:
            ctl = make_controller(name, specs[name], sc0)
        except Exception:  # noqa: BLE001 - recorded as its failed rows by run_pair
            continue
        check_controller_model(ctl, suite.model)
    rows, traces = [], {}
    pc = suite.plot_case or {}
    t0 = time.time()
    # every (scenario, controller) pair's seeds, one task each: run serially here or fanned
    # out by ``executor`` (agents/ray_backend.py) through the same function, so the rows
    # are the same numbers either way
    # without plots no run's trace is kept (nor, on a pool, sent back: ~80 MB a run)
    task_suite = suite if (plots and out_dir is not None) else replace(suite, plot_case={})
    tasks = [(task_suite, run, name, specs[name]) for run in runs for name in names]
    if not (isinstance(workers, int | np.integer) and workers >= 1):
        raise ValueError(f"run_benchmark: workers = {workers!r} must be an integer >= 1")
    if executor is None and workers > 1 and len(tasks) > 1:
        executor = process_executor(min(int(workers), len(tasks)), log)
    if executor is None:
        def results():
            for task in tasks:
                yield run_pair(*task)
    else:
        def results():
            yield from executor(run_pair, tasks)
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    n_tasks = len(tasks)
    for k, ((_, run, name, _), (pair_rows, trace, t_pair)) in enumerate(
            zip(tasks, results(), strict=True), start=1):
        rows.extend(pair_rows)
        elapsed = time.time() - t0
        progress = f"[{k}/{n_tasks}, ETA {elapsed / k * (n_tasks - k):.0f} s]"
        if out is not None:  # the rows so far, as they finish
            write_csv(rows, out / "benchmark.csv")
        if trace is not None:
            traces[name] = trace
        done = completed(pair_rows)
        for q in pair_rows:
            if q.get("failed"):
                t_at = q["failed_at_t_s"]
                log(f"[benchmark] FAILED {name} on {run.name}, seed {q['seed']}"
                    f"{'' if t_at is None else f' at t = {t_at:.4f} s'}: {q['failed']}")
        if not done:
            continue
        aw = np.mean([q["weighted_rms_Wb_3pt"] for q in done])
        if suite.cases is None:
            log(f"[benchmark] {progress} {run.row['spectrum']:>12s} {run.speed_kmh:5.0f} km/h  "
                f"{name:<18s} a_w {aw:.4f}  ({time.time() - t0:5.0f} s)")
        else:
            lat = ("" if "weighted_rms_Wd_lateral_3pt" not in done[0] else
                   f"a_w lat {np.mean([q['weighted_rms_Wd_lateral_3pt'] for q in done]):.4f}"
                   " ")
            log(f"[benchmark] {progress} {run.name:>18s} {run.speed_kmh:5.0f} km/h  {name:<22s} "
                f"{lat}a_w vert {aw:.4f}  ({t_pair:5.1f} s; total "
                f"{time.time() - t0:5.0f} s)")
    if out is not None:
        write_csv(rows, out / "benchmark.csv")
        (out / "benchmark.md").write_text(markdown_report(suite, rows, names, runs))
        write_json(suite, rows, names, out / "benchmark.json", time.time() - t0)
        if plots and "passive" in tabled(rows, names)[1]:
            plot_comparison(rows, names, out, f"{suite.name} v{suite.version}")
        if plots and traces:
            if suite.cases is None:
                plot_traces(traces, out, f"{pc.get('spectrum')}, {pc.get('speed_kmh'):g} km/h, "
                                         f"seed {pc.get('seed')}")
            else:
                run = next(r for r in runs if r.name == pc.get("case"))
                title = f"{run.title}, seed {pc.get('seed')}"
                if next(iter(traces.values())).model_name == "spatial":
                    plot_spatial_traces(traces, out, title)
                else:
                    plot_traces(traces, out, title)
        log(f"[benchmark] wrote {out / 'benchmark.md'}, {out / 'benchmark.csv'}")
    return rows


def _is_plot_case(suite: Suite, run: SuiteCase, seed) -> bool:
    pc = suite.plot_case or {}
    if pc.get("seed") != seed:
        return False
    if suite.cases is not None:
        return pc.get("case") == run.name
    return pc.get("spectrum") == run.row["spectrum"] and pc.get("speed_kmh") == run.speed_kmh


# ------------------------------------------------------------------------------ tables
def write_csv(rows, path):
    """The rows (a failed run's metric columns empty, its reason in ``failed``)."""
    fields = list(dict.fromkeys(k for r in rows for k in r))
    tmp = Path(path).with_suffix(".csv.part")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)  # whole, even if the suite is stopped while it writes


def run_metadata() -> dict:
    """What a table's numbers came from: versions, the commit, the machine, the date."""
    import datetime
    import os
    import platform
    import subprocess

    import numba

    commit = None
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent, timeout=10,
                                check=True).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        pass
    return {"vtgym_version": getattr(vtgym, "__version__", None), "git_commit": commit,
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "machine": platform.machine(),
            "processor": platform.processor() or None, "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")}


def write_json(suite: Suite, rows, names, path, wall_s: float | None = None) -> None:
    """The rows with the suite and run metadata (seeds, controllers, versions, commit,
    machine) for a paper's supplementary data."""
    import json
    from dataclasses import asdict

    # the suite's fields, as a YAML of it would give them (a suite of cases has no spectra
    # or speeds): report_from_json makes the tables again from them
    definition = {k: v for k, v in asdict(suite).items()
                  if suite.cases is None or k not in ("spectra", "speeds_kmh")}
    doc = {"suite": suite.name, "version": suite.version, "model": suite.model,
           "definition": definition,
           "seeds": [int(x) for x in suite.seeds], "controllers": list(names),
           "control_rate_hz": suite.control_rate_hz, "force_limit_N": suite.force_limit_N,
           "wall_s": wall_s, "metadata": run_metadata(),
           "n_runs": len(rows), "n_failed": len(rows) - len(completed(rows)), "rows": rows}
    Path(path).write_text(json.dumps(doc, indent=1, default=float))


def report_from_json(path) -> str:
    """``benchmark.md`` again from a run's ``benchmark.json`` (its rows, its controllers and
    the suite's definition it holds): the tables of a run without running it, as the
    documentation's pages are made (``docs/benchmarks/``)."""
    import json

    doc = json.loads(Path(path).read_text())
    suite = suite_from_dict(doc["definition"], f"{path}: definition")
    runs = suite.runs()
    keys = {tuple(r[c] for c in _scenario_columns(doc["rows"])) for r in doc["rows"]}
    runs = [r for r in runs if (r.name, r.speed_kmh) in keys or tuple(
        (r.row.get("spectrum"), r.speed_kmh)) in keys]
    return markdown_report(suite, doc["rows"], doc["controllers"], runs)


def _scenario_columns(rows) -> tuple:
    """The columns that identify a row's scenario: (case, speed) or (spectrum, speed)."""
    return ("case", "speed_kmh") if "case" in rows[0] else ("spectrum", "speed_kmh")


def _table_for(rows) -> tuple[dict, tuple, tuple]:
    """(metrics, relative, worst) of the rows' figures (vertical or spatial)."""
    return metrics_table("spatial" if "weighted_rms_Wd_lateral_3pt" in rows[0] else "vertical")


def _groups(rows) -> dict:
    """{(spectrum or case, speed, controller): its rows (one per seed)}."""
    cols = _scenario_columns(rows)
    groups = {}
    for r in rows:
        groups.setdefault((*(r[c] for c in cols), r["controller"]), []).append(r)
    return groups


def aggregate(rows, names) -> dict:
    """{(spectrum or case, speed, controller): {metric: mean over seeds}}."""
    metrics = _table_for(rows)[0]
    return {k: {m: float(np.mean([r[m] for r in g])) for m in metrics}
            for k, g in _groups(rows).items()}


def relative_to_passive(agg, relative=RELATIVE) -> dict:
    """{(spectrum or case, speed, controller): {metric: value / passive - 1}} for the
    ``relative`` metrics (RELATIVE, or SPATIAL_RELATIVE for a spatial suite)."""
    out = {}
    for key, vals in agg.items():
        ref = agg[(*key[:-1], "passive")]
        out[key] = {m: vals[m] / ref[m] - 1.0 for m in relative if m in vals and ref[m] != 0}
    return out


def tabled(rows, names) -> tuple[list, list]:
    """(rows, names) of the tables: the controllers whose every run finished (one with a
    failed run is left out of them and listed under the failures), their rows."""
    bad = failed_controllers(rows)
    names = [n for n in names if n not in bad]
    return [r for r in rows if r["controller"] in set(names)], names


def failures_markdown(rows) -> list[str]:
    """The failed runs, one line each (case, seed, time, reason)."""
    bad = [r for r in rows if r.get("failed")]
    if not bad:
        return []
    col = _scenario_columns(rows)[0]
    out = ["## Failed runs", "",
           "Left out of the tables above (every run of their controller); each with the "
           "simulated time of the controller's last call.", "",
           "| controller | case | speed (km/h) | seed | t (s) | reason |",
           "|---|---|---|---|---|---|"]
    for r in bad:
        t = "before the run" if r["failed_at_t_s"] is None else f"{r['failed_at_t_s']:.4f}"
        reason = str(r["failed"]).replace("|", "/")
        out.append(f"| {r['controller']} | {r[col]} | {r['speed_kmh']:g} | {r['seed']} | {t} | "
                   f"{reason} |")
    return out + [""]


def summary(rows, names) -> dict:
    """{controller: {metric: mean relative change over the suite's scenarios}}; the safety
    figures also as ``<metric>_worst`` (the largest change over the scenarios). Only the
    controllers whose every run finished (:func:`tabled`)."""
    rows, names = tabled(rows, names)
    metrics, relative, worst = _table_for(rows)
    agg = aggregate(rows, names)
    rel = relative_to_passive(agg, relative)
    spatial = metrics is SPATIAL_METRICS
    out = {}
    for c in names:
        cases = [d for k, d in rel.items() if k[-1] == c]
        absolute = [d for k, d in agg.items() if k[-1] == c]
        out[c] = {m: float(np.mean([d[m] for d in cases])) for m in relative}
        # worst case over the scenarios for the safety figures (the "no worse than" test)
        for m in worst:
            out[c][m + "_worst"] = float(np.max([d[m] for d in cases]))
        if not spatial:
            out[c]["actuator_force_rms_N"] = float(np.mean(
                [d["actuator_force_rms_N"] for d in absolute]))
            out[c]["actuator_force_peak_N"] = float(np.max(
                [d["actuator_force_peak_N"] for d in absolute]))
            out[c]["stroke_use_max"] = float(np.max([d["stroke_use"] for d in absolute]))
            out[c]["actuator_force_share_above_40hz_max"] = float(np.max(
                [d["actuator_force_share_above_40hz"] for d in absolute]))
            continue
        for m in ("actuator_lateral_force_rms_N", "actuator_vertical_force_rms_N",
                  "actuator_lateral_power_rms_W", "actuator_vertical_power_rms_W"):
            out[c][m] = float(np.mean([d[m] for d in absolute]))
        for m in ("actuator_lateral_force_peak_N", "actuator_vertical_force_peak_N",
                  "actuator_lateral_power_peak_W", "actuator_vertical_power_peak_W"):
            out[c][m] = float(np.max([d[m] for d in absolute]))
        for m in ("lateral_stroke_use", "vertical_stroke_use", "wheelset_lateral_force_use",
                  "derailment_coefficient", "wheel_load_reduction",
                  "actuator_force_share_above_40hz"):
            out[c][m + "_max"] = float(np.max([d[m] for d in absolute]))
    return out


def _pct(x):
    """A relative change in whole per cent, signed; a change that rounds to nothing is
    "0 %" (never "-0 %" or "+0 %")."""
    v = round(100 * float(x))
    return "0 %" if v == 0 else f"{v:+d} %"


# ------------------------------------------------------------------------------ statistics
# the tables' interval: a two-sided 95 % Student t interval over the seeds
CONFIDENCE = 0.95
STATS_NOTE = ("Values are the mean over the n seeds ± their standard deviation; brackets: "
              "the paired change against passive (each seed against passive on the same "
              "irregularity), mean ± the half-width of its 95 % t interval over the seeds; "
              "a winner is marked only where that interval of its paired difference against "
              "the runner-up excludes 0. The summary's changes are means over the cases.")


def t_half_width(values) -> float:
    """Half-width of the 95 % t interval of the mean of ``values`` (NaN for n < 2)."""
    from scipy import stats

    x = np.asarray(values, float)
    n = x.size
    if n < 2:
        return math.nan
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1) * x.std(ddof=1) / math.sqrt(n))


def _by_seed(rows, key, controller, metric) -> dict:
    cols = _scenario_columns(rows)
    return {r["seed"]: r[metric] for r in rows
            if tuple(r[c] for c in cols) == tuple(key) and r["controller"] == controller}


def paired_change(rows, key, controller, reference, metric) -> tuple[float, float, int]:
    """(mean, 95 % half-width, n) of the per-seed relative change of ``metric`` of
    ``controller`` against ``reference`` in scenario ``key``: x_c,s / x_ref,s - 1, each
    seed's pair on the same irregularity (the seeds both ran)."""
    a = _by_seed(rows, key, controller, metric)
    b = _by_seed(rows, key, reference, metric)
    seeds = [s for s in a if s in b and b[s] != 0]
    d = [a[s] / b[s] - 1.0 for s in seeds]
    if not d:
        return math.nan, math.nan, 0
    return float(np.mean(d)), t_half_width(d), len(d)


def primary_metric(rows) -> str:
    """The metric a suite ranks on: the lateral ride on the spatial model, else the
    vertical."""
    return ("weighted_rms_Wd_lateral_3pt" if "weighted_rms_Wd_lateral_3pt" in rows[0]
            else "weighted_rms_Wb_3pt")


def ranking(rows, key, names) -> dict:
    """The scenario's ranking on the primary metric: ``best`` (lowest mean of the
    controllers but passive), ``runner_up``, and ``separated``: whether the 95 % interval
    of their paired difference excludes 0 (only then is the best marked the winner)."""
    metric = primary_metric(rows)
    agg = aggregate(rows, names)
    cand = sorted((agg[(*key, c)][metric], c) for c in names
                  if c != "passive" and (*key, c) in agg)
    if len(cand) < 2:
        return {"best": cand[0][1] if cand else None, "runner_up": None, "separated": False}
    best, runner = cand[0][1], cand[1][1]
    mean, half, n = paired_change(rows, key, best, runner, metric)
    return {"best": best, "runner_up": runner, "separated": bool(n >= 2 and mean + half < 0),
            "change": mean, "half_width": half, "n": n}


def summary_markdown(rows, names) -> str:
    rows, names = tabled(rows, names)
    if "passive" not in names:
        return "(no table: the passive runs failed; see the failed runs)"
    s = summary(rows, names)
    if _table_for(rows)[0] is SPATIAL_METRICS:
        return _spatial_summary_markdown(s, names)
    lines = ["| controller | a_w Wb (3 pts) | W_z centre | a 99.85 % | max P (worst) | "
             "max dP/P (worst) | u RMS kN | u peak kN | stroke use max | u PSD > 40 Hz max |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in names:
        d = s[c]
        lines.append(f"| {c} | {_pct(d['weighted_rms_Wb_3pt'])} | "
                     f"{_pct(d['sperling_vertical'])} | {_pct(d['carbody_acc_9985'])} | "
                     f"{_pct(d['wheel_rail_force_max_N_worst'])} | "
                     f"{_pct(d['wheel_load_reduction_worst'])} | "
                     f"{d['actuator_force_rms_N'] / 1e3:.2f} | "
                     f"{d['actuator_force_peak_N'] / 1e3:.2f} | "
                     f"{d['stroke_use_max']:.2f} | "
                     f"{100 * d['actuator_force_share_above_40hz_max']:.2f} % |")
    return "\n".join(lines)


def _spatial_summary_markdown(s, names) -> str:
    lines = ["| controller | a_w lat. Wd (3 pts) | W_y centre | a_w vert. Wb (3 pts) | "
             "W_z centre | max Q/P (worst) | max dP/P (worst) | max H (worst) | "
             "bogie lat. acc. (worst) | u lat. RMS kN | u lat. peak kN | u vert. RMS kN | "
             "u vert. peak kN | Q/P max | H / Prud'homme max | lat. stroke use max | "
             "vert. stroke use max | u PSD > 40 Hz max |",
             "|---" * 18 + "|"]
    for c in names:
        d = s[c]
        lines.append(
            f"| {c} | {_pct(d['weighted_rms_Wd_lateral_3pt'])} | "
            f"{_pct(d['sperling_lateral'])} | {_pct(d['weighted_rms_Wb_3pt'])} | "
            f"{_pct(d['sperling_vertical'])} | {_pct(d['derailment_coefficient_worst'])} | "
            f"{_pct(d['wheel_load_reduction_worst'])} | "
            f"{_pct(d['wheelset_lateral_force_max_N_worst'])} | "
            f"{_pct(d['bogie_lateral_acc_peak_worst'])} | "
            f"{d['actuator_lateral_force_rms_N'] / 1e3:.2f} | "
            f"{d['actuator_lateral_force_peak_N'] / 1e3:.2f} | "
            f"{d['actuator_vertical_force_rms_N'] / 1e3:.2f} | "
            f"{d['actuator_vertical_force_peak_N'] / 1e3:.2f} | "
            f"{d['derailment_coefficient_max']:.3f} | {d['wheelset_lateral_force_use_max']:.3f} | "
            f"{d['lateral_stroke_use_max']:.2f} | {d['vertical_stroke_use_max']:.2f} | "
            f"{100 * d['actuator_force_share_above_40hz_max']:.2f} % |")
    return "\n".join(lines)


def _scenario_table(title, key, agg, rel, metrics, names, description="",
                    rows=None) -> list[str]:
    """One scenario's table: each cell the mean over the seeds ± their standard deviation,
    with the paired change against passive (mean ± 95 % half-width over the seeds); the
    primary metric's winner in bold where its paired difference against the runner-up
    separates them, and that metric's change against the best classical controller (the
    best other one for a classical row; learned ones, ``controller_kind``, are not
    compared against)."""
    out = [f"## {title}", ""]
    if description:
        out += [description, ""]
    cols = list(metrics)
    primary = primary_metric(rows) if rows else None
    rank = ranking(rows, key, names) if rows else {}
    head = [f"{metrics[m][0]} ({metrics[m][1]})" for m in cols]
    kinds = {r["controller"]: r.get("controller_kind", "classical") for r in rows or ()}
    if primary:
        head.insert(1, f"{metrics[primary][0]} vs best classical")
    out.append("| controller | n | " + " | ".join(head) + " |")
    out.append("|---" * (len(head) + 2) + "|")
    std = _spread(rows, names) if rows else {}
    for c in names:
        vals = agg[(*key, c)]
        n = len(_by_seed(rows, key, c, cols[0])) if rows else 1
        cells = []
        for m in cols:
            fmt = metrics[m][2]
            cell = fmt.format(vals[m])
            sd = std.get((*key, c), {}).get(m)
            if sd is not None and n >= 2:
                cell += " ± " + fmt.format(sd)
            if c != "passive" and m in rel[(*key, c)]:
                if rows and n >= 2:
                    mean, half, _ = paired_change(rows, key, c, "passive", m)
                    cell += f" ({_pct(mean)} ± {abs(round(100 * half))} %)"
                else:
                    cell += f" ({_pct(rel[(*key, c)][m])})"
            if m == primary and rank.get("separated") and c == rank["best"]:
                cell = f"**{cell}**"
            cells.append(cell)
        if primary:
            others = [o for o in names if o not in (c, "passive") and (*key, o) in agg
                      and kinds.get(o) != "learned"]
            if c == "passive" or not others:
                vs = "-"
            else:
                best = min(others, key=lambda o: agg[(*key, o)][primary])
                mean, half, k = paired_change(rows, key, c, best, primary)
                vs = (f"{_pct(mean)} ± {abs(round(100 * half))} % ({best})" if k >= 2
                      else f"{_pct(mean)} ({best})")
            cells.insert(1, vs)
        out.append(f"| {c} | {n} | " + " | ".join(cells) + " |")
    out.append("")
    if rank.get("best"):
        verdict = (f"Winner on {metrics[primary][0]}: **{rank['best']}** ({_pct(rank['change'])}"
                   f" ± {abs(round(100 * rank['half_width']))} % against {rank['runner_up']}, "
                   f"paired over {rank['n']} seeds)." if rank["separated"] else
                   f"No winner on {metrics[primary][0]}: the best, {rank['best']}, is not "
                   f"separated from {rank['runner_up']} by the 95 % interval of their paired "
                   f"difference over the seeds.")
        out += [verdict, ""]
    return out


def safety_limits(rows) -> dict:
    """{metric: (limit, source)} of the safety quantities in the rows' tables (the
    wheel-load reduction's limit at each scenario's speed: ``None`` here, see
    :func:`limits_markdown`)."""
    from vtgym.metrics import LIMITS

    out = {"wheel_rail_force_max_N": (LIMITS["wheel_rail_force_max"][0],
                                       LIMITS["wheel_rail_force_max"][2]),
           "wheel_load_reduction": (None, "GB/T 5599 by speed band")}
    if "derailment_coefficient" in rows[0]:
        out.update({
            "derailment_coefficient": (LIMITS["derailment_coefficient"][0],
                                       LIMITS["derailment_coefficient"][2]),
            "wheelset_lateral_force_use": (1.0, "Prud'homme: H <= 10 + P0/3 kN"),
            "bogie_lateral_acc_peak": (8.0, "hunting: 0.5-10 Hz peak >= 8 m/s^2 "
                                            "(metrics.md section 3)"),
            "lateral_stroke_use": (1.0, "the lateral bump stops' clearance"),
            "vertical_stroke_use": (1.0, "the suite's vertical stroke limit")})
    else:
        out["stroke_use"] = (1.0, "the suite's stroke limit")
    return out


# a safety figure above this share of its limit is flagged in the limits table
LIMIT_FLAG_SHARE = 0.9


def limits_markdown(rows, names) -> list[str]:
    """Every safety quantity as the worst over the seeds (absolute) of each scenario and
    controller, as a share of its limit; above 90 % of the limit flagged (!)."""
    from vtgym.metrics import wheel_load_reduction_limit

    limits = safety_limits(rows)
    metrics = _table_for(rows)[0]
    cols = _scenario_columns(rows)
    keys = list(dict.fromkeys(tuple(r[c] for c in cols) for r in rows))
    head = [f"{metrics[m][0]} ({metrics[m][1]})" for m in limits]
    out = ["## Limits: the worst over the seeds", "",
           "Each safety figure's largest value over the seeds, and in brackets its share of "
           f"the limit; (!) above {100 * LIMIT_FLAG_SHARE:.0f} % of it. Limits: "
           + "; ".join(f"{metrics[m][0]}: "
                       + ("by speed" if lim is None else
                          f"{float(metrics[m][2].format(lim)):g} {metrics[m][1]}")
                       + f" ({src})" for m, (lim, src) in limits.items()) + ".", "",
           "| case | speed (km/h) | controller | " + " | ".join(head) + " |",
           "|---" * (len(head) + 3) + "|"]
    for key in keys:
        speed = float(key[-1])
        for c in names:
            sel = [r for r in rows if tuple(r[k] for k in cols) == key
                   and r["controller"] == c]
            if not sel:
                continue
            cells = []
            for m, (lim, _) in limits.items():
                worst = max(r[m] for r in sel)
                if lim is None:
                    lim = wheel_load_reduction_limit(speed)[0]
                share = worst / lim
                flag = " (!)" if share > LIMIT_FLAG_SHARE else ""
                cells.append(f"{metrics[m][2].format(worst)} ({100 * share:.0f} %){flag}")
            out.append(f"| {key[0]} | {speed:g} | {c} | " + " | ".join(cells) + " |")
    return out + [""]


def _spread(rows, names) -> dict:
    """{(scenario..., controller): {metric: standard deviation over the seeds (ddof 1)}}."""
    metrics = _table_for(rows)[0]
    return {k: {m: float(np.std([r[m] for r in g], ddof=1)) for m in metrics}
            for k, g in _groups(rows).items() if len(g) >= 2}


def markdown_report(suite: Suite, rows, names, runs=None) -> str:
    failures = failures_markdown(rows)
    rows, names = tabled(rows, names)
    if "passive" not in names:
        return "\n".join([f"# Benchmark {suite.name} (version {suite.version})", "",
                          "No table: the passive runs failed.", "", *failures])
    report = _markdown_tables(suite, rows, names, runs)
    return report + ("\n" + "\n".join(failures) if failures else "")


def _markdown_tables(suite: Suite, rows, names, runs=None) -> str:
    runs = runs if runs is not None else suite.runs()
    metrics, relative, _ = _table_for(rows)
    agg = aggregate(rows, names)
    rel = relative_to_passive(agg, relative)
    if suite.cases is None:
        out = [f"# Benchmark {suite.name} (version {suite.version})", "",
               suite.description.strip(), "",
               f"{len(suite.seeds)} held-out irregularity seeds per scenario "
               f"({', '.join(str(s) for s in suite.seeds)}), {suite.duration_s:g} s each; "
               f"control at {suite.control_rate_hz:g} Hz; actuator limit "
               f"{suite.force_limit_N / 1e3:g} kN, bandwidth {suite.actuator_bandwidth_hz} Hz;"
               f" stroke use = max |stroke| / {1e3 * suite.stroke_limit_m:g} mm. " + STATS_NOTE, "",
               "## Summary: mean change against passive over all scenarios "
               "(safety figures: worst scenario)", "", summary_markdown(rows, names), ""]
        for run in runs:
            out += _scenario_table(run.title, (run.row["spectrum"], run.speed_kmh), agg, rel,
                                   metrics, names, rows=rows)
        out += limits_markdown(rows, names)
        out += ["Plots: `psd.png` (car-body acceleration PSD), `traces.png` (time traces), "
                "for the suite's plot case.", ""]
        return "\n".join(out)
    spatial = metrics is SPATIAL_METRICS
    strokes = (f"lateral stroke use = max |secondary lateral stroke| / "
               f"{1e3 * suite.lateral_stroke_limit_m:g} mm, vertical = max |secondary stroke| "
               f"/ {1e3 * suite.stroke_limit_m:g} mm" if spatial else
               f"stroke use = max |stroke| / {1e3 * suite.stroke_limit_m:g} mm")
    out = [f"# Benchmark {suite.name} (version {suite.version}, model {suite.model})", "",
           " ".join(suite.description.split()), "",
           f"{len(suite.seeds)} held-out irregularity seeds per case "
           f"({', '.join(str(s) for s in suite.seeds)}), {suite.duration_s:g} s each unless "
           f"the case says; control at {suite.control_rate_hz:g} Hz; actuator limit "
           f"{suite.force_limit_N / 1e3:g} kN, bandwidth {suite.actuator_bandwidth_hz} Hz; "
           f"{strokes}. " + STATS_NOTE, ""]
    if spatial:
        out += ["a_w: RMS of the Wd-weighted lateral (Wb-weighted vertical) car-body "
                "acceleration, quadratic mean over the centre and above the two bogies; W: "
                "Sperling (ends: the worse of above the bogies); Q/P: derailment coefficient "
                "(limit 0.8); H: wheelset lateral force against Prud'homme's 10 + P0/3 kN; "
                "bogie lat. acc.: 0.5-10 Hz peak (hunting: >= 8 m/s^2); actuators: lateral "
                "= 0, 1 (front, rear), vertical = 2..5; power = force x stroke rate (the "
                "vertical ones with the bogie's mean vertical stroke rate).", ""]
    out += ["## Cases", "", "| case | scenario | speed (km/h) | duration (s) | description |",
            "|---|---|---|---|---|"]
    by_name = {c["name"]: c for c in suite.cases}
    for run in runs:
        c = by_name[run.name]
        out.append(f"| {run.name} | {c.get('scenario') or suite.base_scenario} | "
                   f"{run.speed_kmh:g} | {run.scenario.duration_s:g} | "
                   f"{run.description or '-'} |")
    out += ["", "## Summary: mean change against passive over all cases "
            "(safety figures: worst case; absolute figures: worst case)", "",
            summary_markdown(rows, names), ""]
    for run in runs:
        out += _scenario_table(run.title, (run.name, run.speed_kmh), agg, rel, metrics, names,
                               rows=rows)
    out += limits_markdown(rows, names)
    out += ["Plots: `psd.png` (PSD of the car-body acceleration above the front bogie, "
            "lateral and vertical), `traces.png` (time traces: car-body lateral acceleration, "
            "Q/P of the leading wheelset, lateral actuator force and lateral stroke, front), "
            "for the suite's plot case." if spatial else
            "Plots: `psd.png` (car-body acceleration PSD), `traces.png` (time traces), "
            "for the suite's plot case.", ""]
    return "\n".join(out)


# ------------------------------------------------------------------------------ plots
def plot_comparison(rows, names, out: Path, title: str = "") -> Path:
    """``comparison.png``: per case, the ranking metric of every controller (passive
    first, drawn grey) as the mean over the seeds with the 95 % t interval of the mean as
    the error bar, each seed a dot; one panel per case."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rows, names = tabled(rows, names)
    metric = primary_metric(rows)
    header, unit = _table_for(rows)[0][metric][:2]
    cols = _scenario_columns(rows)
    keys = list(dict.fromkeys(tuple(r[c] for c in cols) for r in rows))
    n_col = min(3, len(keys))
    n_row = int(math.ceil(len(keys) / n_col))
    fig, axes = plt.subplots(n_row, n_col, figsize=(4.2 * n_col, 3.4 * n_row), squeeze=False)
    x = np.arange(len(names))
    for ax, key in zip(axes.flat, keys, strict=False):  # (panels beyond the cases: hidden)
        for i, c in enumerate(names):
            vals = np.array(list(_by_seed(rows, key, c, metric).values()), float)
            if vals.size == 0:
                continue
            half = t_half_width(vals) if vals.size >= 2 else 0.0
            colour = "0.55" if c == "passive" else f"C{i % 10}"
            ax.bar(i, vals.mean(), color=colour, alpha=0.75, width=0.7)
            ax.errorbar(i, vals.mean(), yerr=half, color="k", capsize=3, lw=1)
            ax.plot(np.full(vals.size, i), vals, "o", ms=2.5, color="k", alpha=0.6)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"{key[0]}, {float(key[-1]):g} km/h", fontsize=9)
        ax.set_ylabel(f"{header} ({unit})", fontsize=8)
        ax.grid(True, axis="y", alpha=0.3)
    for ax in list(axes.flat)[len(keys):]:
        ax.set_visible(False)
    n = max(len(_by_seed(rows, keys[0], names[0], metric)), 1)
    fig.suptitle((title + ": " if title else "") + f"mean over {n} seeds, 95 % t interval "
                 "of the mean, each seed a dot", fontsize=10)
    fig.tight_layout()
    path = out / "comparison.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_traces(results: dict, out: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    fig, ax = plt.subplots(figsize=(7, 4.5))
    top = 0.0
    for name, r in results.items():
        a = r.arrays
        fs = 1.0 / float(np.median(np.diff(a["t"])))
        f, p = welch(a["carbody_acc_front"], fs=fs, nperseg=min(len(a["t"]), int(4 * fs)))
        ax.loglog(f[1:], p[1:], label=name, lw=1.2)
        top = max(top, float(p[(f > 0.3) & (f < 100)].max()))
    ax.set_xlim(0.3, 100)
    ax.set_ylim(top * 1e-8, top * 5)  # the profile's short-wave cut-off leaves a deep floor
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of car-body acc. above front bogie ((m/s²)²/Hz)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "psd.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for name, r in results.items():
        a = r.arrays
        axes[0].plot(a["t"], a["carbody_acc_front"], lw=0.8, label=name)
        axes[1].plot(a["t"], a["wheel_rail_force"][:, 0] / 1e3, lw=0.6)
        axes[2].plot(a["t"], a["actuator_force"][:, 0] / 1e3, lw=0.8)
        axes[3].plot(a["t"], 1e3 * a["secondary_stroke"][:, 0], lw=0.8)
    for ax, lab in zip(axes, ("car-body acc. front (m/s²)", "wheel 1 force (kN)",
                              "actuator front (kN)", "stroke front (mm)"), strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out / "traces.png", dpi=110)
    plt.close(fig)


def plot_spatial_traces(results: dict, out: Path, title: str) -> None:
    """A spatial suite's plots: ``psd.png`` (car-body lateral and vertical acceleration PSD
    above the front bogie) and ``traces.png`` (car-body lateral acceleration, Q/P of the
    leading wheelset, lateral actuator force and lateral stroke, front)."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, lab in zip(axes, ("lateral", "vertical"), strict=True):
        top = 0.0
        for name, r in results.items():
            a = r.arrays
            fs = 1.0 / float(np.median(np.diff(a["t"])))
            sig = a["carbody_lateral_acc"][:, 1] if lab == "lateral" else a["carbody_acc_front"]
            f, p = welch(sig, fs=fs, nperseg=min(len(a["t"]), int(4 * fs)))
            ax.loglog(f[1:], p[1:], label=name, lw=1.2)
            top = max(top, float(p[(f > 0.3) & (f < 100)].max()))
        ax.set_xlim(0.3, 100)
        ax.set_ylim(top * 1e-8, top * 5)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"PSD of car-body {lab} acc. above front bogie ((m/s²)²/Hz)", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out / "psd.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for name, r in results.items():
        a = r.arrays
        axes[0].plot(a["t"], a["carbody_lateral_acc"][:, 1], lw=0.8, label=name)
        axes[1].plot(a["t"], a["derailment_coefficient"][:, 0, :].max(axis=1), lw=0.6)
        axes[2].plot(a["t"], a["actuator_force"][:, 0] / 1e3, lw=0.8)
        axes[3].plot(a["t"], 1e3 * a["secondary_lateral_stroke"][:, 0], lw=0.8)
    for ax, lab in zip(axes, ("car-body lat. acc. front (m/s²)", "Q/P wheelset 1 (max L/R)",
                              "lat. actuator front (kN)", "lat. stroke front (mm)"),
                       strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out / "traces.png", dpi=110)
    plt.close(fig)

# ------------------------------------------------------------------------------ CLI
def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("suite", nargs="?", default=None,
                    help="suite YAML or a shipped suite's name (default vertical_v1)")
    ap.add_argument("--controllers", help="comma-separated names (default: the suite's)")
    ap.add_argument("--controllers-file",
                    help="controller specs YAML added to the shipped "
                         "configs/agents/controllers.yaml (a name in both: yours); a spec's "
                         "type may be an import path 'package.module:Name' or an installed "
                         "'vtgym.controllers' entry point; its controllers run beside the "
                         "suite's unless --controllers names the set")
    ap.add_argument("--out", help="output folder (default runs/benchmark/<suite>)")
    ap.add_argument("--seeds", type=int, help="use only the suite's first N seeds (quick look)")
    ap.add_argument("--cases", help="comma-separated case names: run only these (a suite with "
                                    "cases: their names; spectra x speeds: e.g. china_hsr_300kmh)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--backend", choices=("serial", "ray"), default="serial",
                    help="serial (default: on --workers processes of this machine) or ray: "
                         "the runs as Ray tasks, one core each (the ray extra); the same "
                         "table")
    ap.add_argument("--workers", type=int, default=None,
                    help="with the serial backend, processes to run the pairs on (default: "
                         "the machine's cores; 1: in this process); the same table")
    ap.add_argument("--address", metavar="ray://HOST:PORT",
                    help="with --backend ray: the cluster to run on (default: a local Ray "
                         "on this machine's cores)")
    ap.add_argument("--report", metavar="BENCHMARK_JSON",
                    help="run nothing: write benchmark.md again from a run's benchmark.json "
                         "(into --out, default beside it)")


def run_from_args(args) -> int:
    if getattr(args, "report", None):
        try:
            text = report_from_json(args.report)
        except (ConfigError, ValueError, FileNotFoundError, KeyError) as e:
            print(f"vtgym benchmark --report: error: {e}", file=sys.stderr)
            return 2
        out = Path(args.out) if args.out else Path(args.report).parent
        out.mkdir(parents=True, exist_ok=True)
        (out / "benchmark.md").write_text(text)
        print(f"wrote {out / 'benchmark.md'}")
        return 0
    try:
        suite = load_suite(args.suite)
        if args.seeds is not None:
            if not 1 <= args.seeds <= len(suite.seeds):
                raise ConfigError(f"--seeds {args.seeds} must be in 1..{len(suite.seeds)}")
            suite = replace(suite, seeds=suite.seeds[:args.seeds])
        specs = load_controller_specs()
        names = args.controllers.split(",") if args.controllers else None
        by_default = names is None
        if by_default:
            names = list(suite.controllers)
        if args.controllers_file:
            own = load_controller_specs(args.controllers_file)
            specs.update(own)
            if by_default:
                names = list(dict.fromkeys([*names, *own]))
        if by_default and importlib.util.find_spec("stable_baselines3") is None:
            kept = [n for n in names if specs.get(n, {}).get("type") != "policy"]
            skipped = sorted(set(names) - set(kept))
            names = kept
            if skipped:
                print(f"vtgym benchmark: stable-baselines3 is not installed: skipping "
                      f"{', '.join(skipped)} (pip install -e '.[rl]')", file=sys.stderr)
        out = args.out or f"runs/benchmark/{suite.name}"
        cases = None
        if getattr(args, "cases", None):
            cases = [c.strip() for c in args.cases.split(",") if c.strip()]
        backend = getattr(args, "backend", "serial")
        if getattr(args, "address", None) and backend != "ray":
            raise ValueError("--address needs --backend ray")
        executor = None
        if backend == "ray":
            from .ray_backend import ray_executor

            executor = ray_executor(getattr(args, "address", None))
        workers = getattr(args, "workers", None)
        if workers is None:
            workers = os.cpu_count() or 1
        elif workers < 1:
            raise ValueError(f"--workers {workers} must be >= 1")
        rows = run_benchmark(suite, names, specs, out, plots=not args.no_plots, cases=cases,
                             executor=executor, workers=workers)
    except (ConfigError, ValueError, FileNotFoundError, ImportError) as e:
        print(f"vtgym benchmark: error: {e}", file=sys.stderr)
        return 2
    used = list(dict.fromkeys(r["controller"] for r in rows))
    print(summary_markdown(rows, used))
    n_failed = len(rows) - len(completed(rows))
    if n_failed:
        print(f"vtgym benchmark: {n_failed} of {len(rows)} runs failed (listed in "
              f"benchmark.md; their controllers are left out of the tables)", file=sys.stderr)
        return EXIT_RUNS_FAILED
    return 0


def register_cli(subparsers) -> None:
    """The ``vtgym benchmark`` subcommand (entry point ``vtgym.commands``: the library's CLI
    finds it without importing this package)."""
    bm = subparsers.add_parser(
        "benchmark", help="run controllers on a benchmark suite (tables, plots)",
        description="Every controller on a versioned suite of scenarios and held-out "
                    "irregularity seeds; writes benchmark.md, benchmark.csv, psd.png and "
                    "traces.png. Shipped suites: vertical_v1 (default), spatial_v1.")
    add_arguments(bm)
    bm.set_defaults(func=run_from_args)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_arguments(ap)
    return run_from_args(ap.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
