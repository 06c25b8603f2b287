"""Peak memory of a long run: ``vtgym simulate --duration S --record-hz HZ --quiet`` in a
child process, its peak resident set (``ru_maxrss``) and wall time.

Run: ``python benchmarks/bench_memory.py [--duration 3600] [--record-hz 200]`` (the
README's figure: an hour at 300 km/h; about 2.5 min here).
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated s")
    ap.add_argument("--record-hz", type=float, default=200.0)
    args = ap.parse_args()
    if not args.duration > 0:
        ap.error(f"--duration {args.duration}: must be > 0 s")
    cmd = [sys.executable, "-m", "vtgym.cli", "simulate", "--duration", str(args.duration),
           "--record-hz", str(args.record_hz), "--quiet"]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode:
        sys.exit(f"vtgym simulate failed:\n{out.stderr[-2000:]}")
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # Linux: kB
    print(f"vtgym simulate --duration {args.duration:g} --record-hz {args.record_hz:g}: peak "
          f"resident {peak_mb:.0f} MiB ({peak_mb * 2**20 / 1e9:.2f} GB), wall {wall:.0f} s")
    for line in out.stdout.splitlines():
        if line.startswith(("wall time", "wheel-rail force", "weighted_rms_Wb")):
            print("  " + line)


if __name__ == "__main__":
    main()
