"""Start-up: what a user waits for before vtgym does anything, each in a fresh process
(best and median of ``--rounds``): ``import vtgym``, ``vtgym --version``, and, for
reference, the imports vtgym's start-up cannot avoid (gymnasium's registry) and those it
defers (numba, scipy.signal).

    python benchmarks/bench_startup.py [--rounds 7]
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args(argv)
    for name, cmd in PROBES.items():
        times = [wall(cmd) for _ in range(a.rounds)]
        print(f"{name:45s} best {min(times):.3f} s  median {statistics.median(times):.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
