"""Run a benchmark script on the working tree and on another commit, alternately, in the
same minutes (this machine is shared and noisy: figures only compare within one run).

    python benchmarks/compare.py [--rev HEAD~1] [--rounds 2] bench_vertical.py [-- ARGS]

The other commit is checked out as a detached git worktree in a temporary folder and put
first on ``PYTHONPATH``, so its ``vtgym`` package is the one imported, with its own presets
(its ``configs/`` linked in as ``vtgym/presets``, which the import finds before the
editable install's mapping to the working tree's). The script is taken from the working
tree; it must only use API both commits have. Each round runs both, the output of every
run is printed in full, labelled with the commit.

``--concurrent`` runs the two at the same time instead, each pinned to one core (single-
threaded: numba, OpenMP and BLAS at one thread), the cores swapped every round: on a
shared machine whose load comes and goes within a minute, both then meet the same load.
For single-core figures (e.g. ``bench_kernel.py``); it needs two cores.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _git(*args) -> str:
    return subprocess.run(["git", "-C", str(REPO), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", default="HEAD~1", help="the commit to compare with (HEAD~1)")
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds (2)")
    ap.add_argument("--concurrent", action="store_true",
                    help="run both at once, one per core, the cores swapped each round")
    ap.add_argument("script", help="a script in benchmarks/, e.g. bench_vertical.py")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="its arguments (after --)")
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error(f"--rounds {a.rounds} must be >= 1")
    script = (REPO / "benchmarks" / a.script).resolve()
    if not script.is_file():
        ap.error(f"script {a.script!r}: no such file in benchmarks/")
    try:
        sha = _git("rev-parse", "--short", a.rev)
    except subprocess.CalledProcessError:
        ap.error(f"--rev {a.rev!r} is not a commit of this repository")
    head = _git("rev-parse", "--short", "HEAD")
    dirty = " + uncommitted changes" if _git("status", "--porcelain", "--untracked-files=no") \
        else ""
    args = [x for x in a.args if x != "--"]
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if a.concurrent and len(cpus) < 2:
        ap.error(f"--concurrent needs two cores to run on; this process may use {len(cpus)}")
    with tempfile.TemporaryDirectory(prefix="vtgym_rev_") as tmp:
        tree = Path(tmp) / "tree"
        _git("worktree", "add", "--detach", str(tree), sha)
        presets = tree / "vtgym" / "presets"
        if not presets.exists():  # the commit's presets, not the working tree's
            presets.symlink_to(tree / "configs", target_is_directory=True)
        runs = ((f"{sha} ({a.rev})", tree), (f"{head}{dirty} (working tree)", REPO))
        try:
            for r in range(a.rounds):
                if a.concurrent:
                    _concurrent_round(r, runs, cpus[:2], script, args, tmp)
                    continue
                for label, path in runs:
                    env = dict(os.environ, PYTHONPATH=str(path))
                    print(f"===== round {r + 1}, {label}: {a.script} {' '.join(args)}",
                          flush=True)
                    subprocess.run([sys.executable, str(script), *args], env=env, cwd=tmp,
                                   check=False)
        finally:
            _git("worktree", "remove", "--force", str(tree))
    return 0


def _concurrent_round(r: int, runs, cpus, script: Path, args, cwd) -> None:
    """Both runs at once, run i on core cpus[(i + r) % 2], one thread each; their
    outputs printed after both end."""
    one_thread = {k: "1" for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS",
                                   "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    procs = []
    for i, (label, path) in enumerate(runs):
        cpu = cpus[(i + r) % 2]
        env = dict(os.environ, PYTHONPATH=str(path), **one_thread)
        procs.append((label, cpu, subprocess.Popen(
            [sys.executable, str(script), *args], env=env, cwd=cwd, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            preexec_fn=lambda cpu=cpu: os.sched_setaffinity(0, {cpu}))))
    for label, cpu, proc in procs:
        out, _ = proc.communicate()
        print(f"===== round {r + 1}, {label}, on core {cpu} alongside the other: "
              f"{script.name} {' '.join(args)}", flush=True)
        print(out, end="", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
