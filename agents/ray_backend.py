"""Ray as the engine for vtgym's independent runs: ``vtgym benchmark SUITE --backend ray
[--address ray://HOST:10001]`` and ``python -m agents.tune --backend ray``.

:func:`ray_executor` maps a function over tasks as Ray tasks (one CPU each) and yields the
results in the tasks' order, so a benchmark's table is the serial run's, number for number:
every task runs the same function on the same inputs (the benchmark's ``run_pair``: one
controller's seeds on one scenario). Locally Ray starts on the machine's cores; with an
address it joins the cluster (every node needs vtgym installed, and the policy files the
controllers name at the same paths).

Numba in the workers: each worker process loads the compiled kernels from numba's on-disk
cache (the first process to need a kernel compiles and caches it; Ray keeps worker
processes for later tasks, which then pay nothing); every worker runs numba and BLAS on
one thread (``vtgym.envs.rllib.worker_env_vars``), so n workers on n cores do not run n x n
threads.
"""

from __future__ import annotations

__all__ = ["ray_executor", "BACKENDS"]

BACKENDS = ("serial", "ray")


def ray_executor(address: str | None = None, threads_per_worker: int = 1,
                 num_cpus: int | None = None):
    """``executor(fn, tasks)``: ``fn(*task)`` for each task as Ray tasks, results yielded in
    order as they arrive in order. Raises ImportError naming the extra without Ray."""
    try:
        import ray
    except ImportError as e:
        raise ImportError("--backend ray needs Ray: pip install -e '.[ray]'") from e
    from .rllib_train import init_ray

    init_ray(address, threads_per_worker, num_cpus=num_cpus)

    def executor(fn, tasks):
        remote = ray.remote(num_cpus=1)(fn)
        refs = [remote.remote(*task) for task in tasks]
        for ref in refs:
            yield ray.get(ref)

    return executor
