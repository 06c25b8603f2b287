"""The models' compiled kernels alone: microseconds per physics step over many short bursts.

Each burst is one ``model.step`` call (1000 vertical or 100 spatial steps, no recording)
on the default (vertical) or ``spatial`` scenario, the run reset before it leaves its
profile; the figures are the minimum, the 10th percentile and the median of the bursts
over ``--seconds`` of wall time, and the real-time factor at the minimum. On a shared
machine the minimum is what the code can do, the median what the machine gave it; made
for ``benchmarks/compare.py --concurrent``, which runs two commits at the same time, one
on each core, so that both meet the same load.

Run: ``python benchmarks/bench_kernel.py [--model vertical|spatial|both] [--seconds 15]``.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import vtgym

BURST_STEPS = {"vertical": 1000, "spatial": 100}
SCENARIO = {"vertical": "default", "spatial": "spatial"}


def bursts(model_name: str, seconds: float) -> np.ndarray:
    """Microseconds per physics step of each burst."""
    m = vtgym.make_model(vtgym.load_scenario(SCENARIO[model_name]))
    n = BURST_STEPS[model_name]
    m.reset()
    m.step(n, 0)  # compiled (or loaded from the cache) before the clock starts
    samples = []
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        if m.x_lead[0] > 100.0:  # keep within the profile built at reset
            m.reset()
        t0 = time.perf_counter()
        m.step(n, 0)
        samples.append((time.perf_counter() - t0) / n * 1e6)
    return np.asarray(samples), float(m.dt)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", choices=("vertical", "spatial", "both"), default="both")
    ap.add_argument("--seconds", type=float, default=15.0,
                    help="wall time of bursts per model (default 15)")
    a = ap.parse_args(argv)
    if not a.seconds > 0:
        ap.error(f"--seconds {a.seconds}: must be > 0")
    names = ("vertical", "spatial") if a.model == "both" else (a.model,)
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"vtgym from {vtgym.__file__.rsplit('/vtgym/', 1)[0]}")
    for name in names:
        us, dt = bursts(name, a.seconds)
        lo, p10, med = us.min(), np.percentile(us, 10), np.median(us)
        print(f"{name} kernel ({SCENARIO[name]} scenario, dt = {dt:g} s): min {lo:.3f} "
              f"p10 {p10:.3f} median {med:.3f} us a physics step over {us.size} bursts; "
              f"{dt * 1e6 / lo:.1f}x real time at the minimum, {dt * 1e6 / med:.1f}x at the "
              f"median")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
