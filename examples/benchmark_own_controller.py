"""Benchmark your own controller against the shipped ones, without editing vtgym.

    python examples/benchmark_own_controller.py            # one case, one seed (seconds)
    python examples/benchmark_own_controller.py --full     # the whole vertical_v1 suite

The same controller from the command line: put the class in a module on PYTHONPATH and
name it in a specs file, ``{mine: {type: "my_module:StrokeRateSkyhook", gain_Ns_per_m:
1.0e6}}``, then ``vtgym benchmark --controllers-file mine.yaml``.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from vtgym.agents.benchmark import load_suite, run_benchmark, summary_markdown
from vtgym.agents.registry import load_controller_specs


class StrokeRateSkyhook:
    """A skyhook on the car body's velocity above each bogie (``carbody_vel``, the
    simulator's value: replace it with your estimator), with a force limit."""

    models = ("vertical",)

    def __init__(self, gain_Ns_per_m: float = 1.0e6, control_rate_hz: float = 200.0,
                 force_limit_N: float = 1.0e4):
        self.gain = float(gain_Ns_per_m)
        self.control_rate_hz = float(control_rate_hz)  # the benchmark checks it
        self.limit = float(force_limit_N)
        self.name = "stroke_rate_skyhook"

    @classmethod
    def from_scenario(cls, scenario, **params):
        params.setdefault("control_rate_hz", scenario.control.control_rate_hz)
        params.setdefault("force_limit_N", scenario.control.actuator_force_limit_N)
        return cls(**params)

    def reset(self, seed=None):
        pass

    def __call__(self, measurement) -> np.ndarray:
        v = np.asarray(measurement["carbody_vel"], float)  # front, rear; up +
        return np.clip(-self.gain * v, -self.limit, self.limit)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="the whole vertical_v1 suite")
    args = ap.parse_args(argv)
    suite = load_suite("vertical_v1")
    if not args.full:
        suite = replace(suite, speeds_kmh=suite.speeds_kmh[1:2], spectra=suite.spectra[:1],
                        seeds=suite.seeds[:1], duration_s=5.0, plot_case={})
    controllers = {"passive": {"type": "passive"},
                   "skyhook": load_controller_specs()["skyhook"],  # the shipped spec
                   "mine": StrokeRateSkyhook}  # a factory: built for each case's scenario
    rows = run_benchmark(suite, controllers=controllers)
    print(summary_markdown(rows, list(controllers)))


if __name__ == "__main__":
    main()
