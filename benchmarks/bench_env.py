"""Environment speed: control steps per second for batches of 1, 8, 64 at the default
control step (2 ms = 20 physics steps), the share of the physics kernel in it (the rest is
the env's overhead: actuator, reward, observation, autoreset), and reset costs (the median
of five resets, each on new seeds).

Run: ``python benchmarks/bench_env.py [--model spatial] [--sizes 1,8]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from vtgym.envs import ENV_IDS, ActiveSuspensionEnv, ActiveSuspensionVectorEnv

RESETS = 5


def measure(n_envs: int, steps: int, model: str = "vertical") -> dict:
    defaults = next(kw for kw in ENV_IDS.values() if kw["model"] == model)
    kw = {**defaults, "episode_s": 60.0 if model == "vertical" else 12.0}  # no episode ends
    # same-step autoreset: the mode every earlier figure was measured in (no episode ends
    # here, but next-step's per-step check of the runs to reset is other work)
    env = (ActiveSuspensionEnv(**kw) if n_envs == 1
           else ActiveSuspensionVectorEnv(num_envs=n_envs, autoreset_mode="same_step", **kw))
    env.reset(seed=0)
    core = env.core
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, n_envs, core.n_actuators)).astype(np.float32)
    if n_envs == 1:
        acts = acts[:, 0]
    for k in range(20):
        env.step(acts[k])
    # the env's physics as the env runs it (recording only the vehicle's channels where
    # its task reads no track channel; older commits: always all)
    physics_kw = ({"vehicle_only": True} if getattr(core, "_record_every", 1) < 0 else {})
    best_env, best_kernel = np.inf, np.inf
    t_env, t_kernel = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(steps):
            env.step(acts[k])
        best_env = min(best_env, time.perf_counter() - t0)
        # the physics alone: the same number of kernel calls on the same model (its
        # profile built to the end first: the env builds it as it goes, these calls don't)
        extend = getattr(core.model, "extend_profiles", None)  # older commits: none
        if extend is not None:
            extend(float(getattr(core.model, "distance_m", 0.0)))
        t0 = time.perf_counter()
        for _ in range(steps):
            core.model.step(core.n_sub, 1, core.rec, **physics_kw)
        best_kernel = min(best_kernel, time.perf_counter() - t0)
    # the overhead from paired samples (an env step, then a kernel step, alternately: both
    # see the same load on a shared machine); the median of the pairs
    for k in range(steps):
        t0 = time.perf_counter()
        env.step(acts[k])
        t1 = time.perf_counter()
        core.model.step(core.n_sub, 1, core.rec, **physics_kw)
        t2 = time.perf_counter()
        t_env.append(t1 - t0)
        t_kernel.append(t2 - t1)
    ratio = np.array(t_kernel) / np.array(t_env)
    # reset: the median of a few (each with new seeds, so each builds new profiles; one
    # sample alone is at the mercy of the machine's load)
    t_resets = []
    for r in range(RESETS):
        rngs = [np.random.default_rng(r * n_envs + i) for i in range(n_envs)]
        t0 = time.perf_counter()
        core.reset_envs(range(n_envs), rngs)
        t_resets.append(time.perf_counter() - t0)
    t_reset = float(np.median(t_resets))
    return {"env_steps_per_s": n_envs * steps / best_env,
            "overhead": 1 - float(np.median(ratio)),
            "overhead_range": (1 - float(np.percentile(ratio, 75)),
                               1 - float(np.percentile(ratio, 25))),
            "rtf": n_envs * steps * core.control_dt / best_env,
            "reset_per_env_ms": 1e3 * t_reset / n_envs}


def recording_modes(n_envs: int, steps: int, rounds: int = 15) -> tuple[float, float]:
    """µs per env step with every channel recorded and with the vehicle's alone (what the
    env does when its task reads no track channel), two envs stepped alternately in one
    process (both see the same load)."""
    defaults = next(kw for kw in ENV_IDS.values() if kw["model"] == "vertical")
    kw = {**defaults, "episode_s": 600.0}
    envs = []
    for every in (1, -1):
        env = (ActiveSuspensionEnv(**kw) if n_envs == 1
               else ActiveSuspensionVectorEnv(num_envs=n_envs, autoreset_mode="same_step",
                                              **kw))
        env.reset(seed=0)
        env.core._record_every = every
        envs.append(env)
    a = np.zeros(envs[0].action_space.shape, np.float32)
    for env in envs:
        for _ in range(20):
            env.step(a)
    best = [np.inf, np.inf]
    for _ in range(rounds):
        for i, env in enumerate(envs):
            t0 = time.perf_counter()
            for _ in range(steps):
                env.step(a)
            best[i] = min(best[i], (time.perf_counter() - t0) / steps)
    return 1e6 * best[0], 1e6 * best[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="vertical", choices=("vertical", "spatial"))
    ap.add_argument("--sizes", default=None, help="batch sizes, e.g. 1,8 (default 1,8,64; "
                                                  "spatial 1,8)")
    ap.add_argument("--recording", action="store_true",
                    help="also time the env step recording every channel against the "
                         "vehicle's channels alone (vertical)")
    args = ap.parse_args()
    try:
        sizes = ([int(n) for n in args.sizes.split(",")] if args.sizes else
                 ([1, 8, 64] if args.model == "vertical" else [1, 8]))
    except ValueError:
        ap.error(f"--sizes {args.sizes!r}: comma-separated whole numbers >= 1, e.g. 1,8")
    if min(sizes) < 1:
        ap.error(f"--sizes {args.sizes!r}: every batch size must be >= 1")
    steps_for = {"vertical": {1: 2000, 8: 400, 64: 60}, "spatial": {1: 300, 8: 60, 64: 8}}
    env_id = next(i for i, kw in ENV_IDS.items() if kw["model"] == args.model)
    print(f"{env_id} (model {args.model})")
    for n in sizes:
        steps = steps_for[args.model].get(n, max(8, 2000 // n))
        r = measure(n, steps, args.model)
        print(f"n_envs = {n:3d}: {r['env_steps_per_s']:8.0f} env-steps/s "
              f"({r['rtf']:5.1f}x real time summed), env overhead {100 * r['overhead']:4.1f} % "
              f"of the step (quartiles of paired steps {100 * r['overhead_range'][0]:.1f}-"
              f"{100 * r['overhead_range'][1]:.1f} %), reset {r['reset_per_env_ms']:.1f} ms "
              f"per env (new profile, static solve, pre-roll)")
    if args.model == "vertical" and args.recording:
        for n in (1, 8):
            full, vehicle = recording_modes(n, 300 if n == 1 else 60)
            print(f"n_envs = {n:3d}: {full:6.1f} us per env step recording every channel, "
                  f"{vehicle:6.1f} us the vehicle's alone (interleaved in one process)")


if __name__ == "__main__":
    main()
