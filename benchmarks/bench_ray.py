"""What Ray buys on this machine: the benchmark's wall time serially and as Ray tasks on 1
and 2 workers, RLlib PPO's sampling throughput with 1 and 2 env runners, and what a worker
pays for numba (the first task in a fresh worker process against the later ones).

Run: ``python benchmarks/bench_ray.py [--quick]`` (needs the ``ray`` extra). Prints the
figures and, from them, an estimate for a 64-core cluster (stated as one).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import numpy as np


def _suite(quick: bool):
    from agents.benchmark import load_suite

    s = load_suite("vertical_v1")
    return replace(s, seeds=s.seeds[:1 if quick else 2], plot_case={},
                   speeds_kmh=s.speeds_kmh[:2 if quick else 3])


def bench_benchmark(quick: bool) -> dict:
    import ray

    from agents.benchmark import run_benchmark
    from agents.ray_backend import ray_executor
    from agents.registry import load_controller_specs

    suite, specs = _suite(quick), load_controller_specs()
    names = ["skyhook", "groundhook", "lqg"]
    n_pairs = len(suite.runs()) * (len(names) + 1)
    out = {"n_runs": n_pairs * len(suite.seeds), "n_tasks": n_pairs}
    t0 = time.perf_counter()
    serial = run_benchmark(suite, names, specs, log=lambda *_: None)
    out["serial_s"] = time.perf_counter() - t0
    for workers in (1, 2):
        ray.shutdown()
        executor = ray_executor(num_cpus=workers)
        run_benchmark(replace(suite, seeds=suite.seeds[:1], speeds_kmh=suite.speeds_kmh[:1]),
                      ["skyhook"], specs, log=lambda *_: None, executor=executor)  # warm
        t0 = time.perf_counter()
        rows = run_benchmark(suite, names, specs, log=lambda *_: None, executor=executor)
        out[f"ray_{workers}_s"] = time.perf_counter() - t0
        assert [r["weighted_rms_Wb_3pt"] for r in rows] == [r["weighted_rms_Wb_3pt"]
                                                            for r in serial]
    ray.shutdown()
    return out


def bench_worker_compile() -> dict:
    """A fresh worker's first simulate (kernel load from numba's cache) and a later one."""
    import ray

    from agents.rllib_train import init_ray

    ray.shutdown()
    init_ray(None, 1, num_cpus=1)

    @ray.remote(num_cpus=1)
    def run():
        import vtgym

        t0 = time.perf_counter()
        vtgym.simulate("default", duration=0.05, seed=0)
        return time.perf_counter() - t0, os.getpid()

    first = ray.get(run.remote())
    later = [ray.get(run.remote()) for _ in range(3)]
    ray.shutdown()
    return {"first_s": first[0], "later_s": float(np.median([t for t, _ in later])),
            "same_process": all(pid == first[1] for _, pid in later)}


def bench_rllib(quick: bool) -> dict:
    import ray

    from agents.rllib_train import _algo_config, check_rllib_settings, init_ray

    env = {"speed_range_kmh": [200.0, 350.0], "control_dt_s": 0.005, "episode_s": 10.0,
           "velocity_estimates": True}
    out = {}
    for runners in (1, 2):
        ray.shutdown()
        init_ray(None, 1, num_cpus=2)
        s = check_rllib_settings("PPO", {
            "num_env_runners": runners, "num_envs_per_env_runner": 8,
            "rollout_fragment_length": 256, "model": {"fcnet_hiddens": [64, 64]},
            "training": {"train_batch_size": 4096, "minibatch_size": 512, "num_epochs": 4}})
        algo = _algo_config("PPO", s, env, 0).build_algo()
        algo.train()  # warm
        n_iter = 2 if quick else 4
        t0 = time.perf_counter()
        steps0 = None
        sample_s, learn_s = [], []
        for _ in range(n_iter):
            r = algo.train()
            n = r["env_runners"]["num_env_steps_sampled_lifetime"]
            steps0 = n if steps0 is None else steps0
            timers = r.get("timers", {})
            sample_s.append(timers.get("env_runner_sampling_timer", np.nan))
            learn_s.append(timers.get("learner_update_timer", np.nan))
        wall = time.perf_counter() - t0
        out[runners] = {"steps_per_s": 4096 * n_iter / wall,
                        "sample_s": float(np.nanmean(sample_s)),
                        "learn_s": float(np.nanmean(learn_s))}
        algo.stop()
    ray.shutdown()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    cores = os.cpu_count()
    print(f"machine: {cores} cores")
    c = bench_worker_compile()
    print(f"numba in a Ray worker: first simulate in a fresh worker {c['first_s']:.2f} s "
          f"(kernels loaded from the on-disk cache), later tasks {c['later_s']:.3f} s "
          f"(same worker process reused: {c['same_process']})")
    b = bench_benchmark(args.quick)
    print(f"benchmark, {b['n_runs']} runs of 10 s in {b['n_tasks']} tasks: serial "
          f"{b['serial_s']:.1f} s; Ray 1 worker {b['ray_1_s']:.1f} s, 2 workers "
          f"{b['ray_2_s']:.1f} s ({b['serial_s'] / b['ray_2_s']:.2f}x the serial run)")
    per_task = b["ray_1_s"] / b["n_tasks"]
    full_tasks = 6 * 8  # vertical_v1: 6 scenarios x 8 controllers, 3 seeds a task
    print(f"  estimate, 64 cores: vertical_v1's {full_tasks} tasks of ~{per_task * 1.5:.1f} s "
          f"(3 seeds) each run at once: ~{per_task * 1.5 + 5:.0f} s wall (one task plus Ray's "
          f"start), against ~{full_tasks * per_task * 1.5 / 60:.1f} min serially here")
    r = bench_rllib(args.quick)
    for n, d in r.items():
        print(f"RLlib PPO, {n} env runner(s) x 8 envs: {d['steps_per_s']:.0f} env-steps/s "
              f"(sampling {d['sample_s']:.2f} s, learner {d['learn_s']:.2f} s per 4096 steps)")
    d2 = r[2]
    sampling_rate_per_runner = 4096 / d2["sample_s"] / 2 if d2["sample_s"] > 0 else np.nan
    print(f"  estimate, 64 cores: 63 env runners at ~{sampling_rate_per_runner:.0f} "
          f"env-steps/s each sample ~{63 * sampling_rate_per_runner:.0f} env-steps/s; the "
          f"single CPU learner ({4096 / d2['learn_s']:.0f} steps/s of SGD at 4 epochs) "
          f"then bounds PPO: more learners (num_learners) or a GPU learner needed")


if __name__ == "__main__":
    main()
