"""Start-up: what a user waits for before vtgym does anything, each in a fresh process
(best and median of ``--rounds``): ``import vtgym``, ``vtgym --version``, and, for
reference, the imports vtgym's start-up cannot avoid (gymnasium's registry) and those it
defers (numba, scipy.signal); then the spatial model's set-up by phase in a fresh process
(with the numba cache warm): the imports, the vehicle, the contact tables, the track, the
stability check (``SpatialModel.setup_s``) and the first reset (the static solve).

    python benchmarks/bench_startup.py [--rounds 7] [--scenario spatial]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

PROBES = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "import vtgym": [sys.executable, "-c", "import vtgym"],
    "vtgym --version": [sys.executable, "-m", "vtgym.cli", "--version"],
    "import gymnasium.envs.registration (needed)": [
        sys.executable, "-c", "import gymnasium.envs.registration"],
    "import numba (deferred)": [sys.executable, "-c", "import numba"],
    "import scipy.signal (deferred)": [sys.executable, "-c", "import scipy.signal"],
}


def wall(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


# the spatial set-up, by phase, in a fresh process (prints one JSON line)
SETUP_PROBE = """
import json, sys, time
t0 = time.perf_counter()
import vtgym
from vtgym.physics import make_model
t_import = time.perf_counter() - t0
cfg = vtgym.load_scenario(sys.argv[1])
t1 = time.perf_counter()
model = make_model(cfg, n_envs=1, distance_m=cfg.speed_m_per_s * 1.0)
t_build = time.perf_counter() - t1
model.set_excitation(cfg, 0)
t2 = time.perf_counter()
model.reset()
t_reset = time.perf_counter() - t2
out = {"imports": t_import, **model.setup_s, "model built (all)": t_build,
       "first reset (statics)": t_reset, "total": time.perf_counter() - t0}
print(json.dumps(out))
"""


def setup_phases(scenario: str, rounds: int) -> dict:
    import json

    runs = []
    for _ in range(rounds):
        res = subprocess.run([sys.executable, "-c", SETUP_PROBE, scenario], check=True,
                             capture_output=True, text=True)
        runs.append(json.loads(res.stdout.strip().splitlines()[-1]))
    return {k: [r[k] for r in runs] for k in runs[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--scenario", default="spatial", help="the spatial set-up's scenario")
    a = ap.parse_args(argv)
    for name, cmd in PROBES.items():
        times = [wall(cmd) for _ in range(a.rounds)]
        print(f"{name:45s} best {min(times):.3f} s  median {statistics.median(times):.3f} s")
    phases = setup_phases(a.scenario, max(1, min(a.rounds, 3)))
    print(f"model set-up of scenario {a.scenario!r} by phase (fresh processes):")
    for name, times in phases.items():
        print(f"  {name:30s} best {min(times):.3f} s  median {statistics.median(times):.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
