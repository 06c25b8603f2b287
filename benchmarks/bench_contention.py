"""The native vector env under load: env-steps/s of 8 envs, quiet, beside one busy process,
and inside an SB3 PPO loop (torch's threads in the same process), for each way the batch
may step: serial (``VTGYM_PARALLEL=never``), parallel over numba's threads (``always``) and
the measured choice between them (``auto``, the default: vtgym.runtime.ParallelChoice).

Each figure is the best of ``--rounds`` runs of ``--steps`` control steps, each mode in a
fresh process (numba's threads and torch's are process-wide), the modes interleaved round
by round so that all see the same load. The busy competitor is a pure-Python loop in its
own process, started before the round and stopped after it.

Run: ``python benchmarks/bench_contention.py [--models vertical,spatial] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

MODES = ("never", "always", "auto")
LOADS = ("quiet", "one busy process", "SB3 PPO")

_CHILD = r"""
import json, os, sys, time
import numpy as np
model, load, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
from vtgym.envs import ENV_IDS
kw = dict(next(k for k in ENV_IDS.values() if k["model"] == model))
kw.update(episode_s=60.0 if model == "vertical" else 12.0, control_dt_s=0.005)
if load == "SB3 PPO":
    import torch
    from stable_baselines3 import PPO
    from vtgym.envs.sb3 import SuspensionSB3VecEnv
    venv = SuspensionSB3VecEnv(num_envs=8, seed=0, **kw)
    n = 8 * 128
    agent = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=1, seed=0, device="cpu")
    agent.learn(n)  # compilation, the threads' start
    t0 = time.perf_counter()
    agent.learn(steps)
    dt = time.perf_counter() - t0
    print(json.dumps({"env_steps_per_s": steps / dt, "wall_s": dt,
                      "torch_threads": torch.get_num_threads()}))
else:
    from vtgym.envs import ActiveSuspensionVectorEnv
    env = ActiveSuspensionVectorEnv(num_envs=8, autoreset_mode="same_step", **kw)
    env.reset(seed=0)
    a = np.random.default_rng(0).uniform(-1, 1, (steps, 8, env.core.n_actuators)).astype(np.float32)
    for k in range(50):
        env.step(a[k])
    t0 = time.perf_counter()
    for k in range(steps):
        env.step(a[k])
    dt = time.perf_counter() - t0
    choice = env.core._parallel_choice
    print(json.dumps({"env_steps_per_s": 8 * steps / dt, "wall_s": dt,
                      "cost_us": [1e6 * c for c in choice.cost_s]}))
"""


def run_child(model: str, load: str, mode: str, steps: int) -> dict:
    env = dict(os.environ, VTGYM_PARALLEL=mode)
    busy = None
    if load == "one busy process":
        busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        time.sleep(0.2)
    try:
        out = subprocess.run([sys.executable, "-c", _CHILD, model, load, str(steps)], env=env,
                             capture_output=True, text=True, check=True)
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", default="vertical,spatial")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=0,
                    help="control steps per run (default: 4000 vertical, 1500 spatial; "
                         "SB3: env steps, 8 times these)")
    ap.add_argument("--loads", default=",".join(LOADS))
    args = ap.parse_args()
    loads = [x.strip() for x in args.loads.split(",")]
    bad = [x for x in loads if x not in LOADS]
    if bad:
        raise SystemExit(f"--loads {','.join(bad)}: allowed {', '.join(LOADS)}")
    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    print(f"# {os.cpu_count()} CPUs; numba threads {threads}; best of {args.rounds} rounds, "
          "each mode in a fresh process")
    for model in [m.strip() for m in args.models.split(",")]:
        steps = args.steps or (4000 if model == "vertical" else 1500)
        best = {(ld, m): 0.0 for ld in loads for m in MODES}
        spread = {(ld, m): [] for ld in loads for m in MODES}
        for _ in range(args.rounds):
            for ld in loads:
                for m in MODES:
                    n = 8 * steps if ld == "SB3 PPO" else steps
                    r = run_child(model, ld, m, n)
                    spread[(ld, m)].append(r["env_steps_per_s"])
                    best[(ld, m)] = max(best[(ld, m)], r["env_steps_per_s"])
        print(f"\n{model}, 8 envs, env-steps/s (best; range over rounds)")
        print("| load | " + " | ".join(f"{m}" for m in MODES) + " | auto / never |")
        print("|---|" + "---|" * (len(MODES) + 1))
        for ld in loads:
            cells = [f"{best[(ld, m)]:,.0f} ({min(spread[(ld, m)]):,.0f}-"
                     f"{max(spread[(ld, m)]):,.0f})" for m in MODES]
            ratio = np.array(spread[(ld, 'auto')]) / np.array(spread[(ld, 'never')])
            print(f"| {ld} | " + " | ".join(cells)
                  + f" | {ratio.min():.2f}-{ratio.max():.2f} |")


if __name__ == "__main__":
    main()
