"""RLlib adapter: vtgym's envs for RLlib's new API stack (``SingleAgentEnvRunner``).

RLlib builds its env runners' envs with ``gym.make_vec``; with
``gym_env_vectorize_mode="vector_entry_point"`` and ``config.environment(env=env_creator)``
it calls ``env_creator(env_config | {"num_envs": n})``, which returns vtgym's **native**
vector env (one compiled kernel for the runner's n envs) with next-step autoreset (the
mode RLlib's episode bookkeeping expects, and the native env's default: asked for
explicitly all the same). ``env_config`` holds the env's kwargs (any
``EnvConfig`` field, ``model``, ``scenario``...); RLlib's own keys (worker index...) are
not passed on.

Numba in Ray workers: the kernels are compiled once into numba's on-disk cache (the
package's ``__pycache__``, or ``NUMBA_CACHE_DIR``) and every later worker process loads
them; :func:`worker_env_vars` gives the environment a worker should start with (threads
per worker, so workers do not oversubscribe the cores).

Requires the ``ray`` extra (``pip install "vtgym[ray]"``); this module imports nothing
from Ray itself.
"""

from __future__ import annotations

from .suspension import ActiveSuspensionEnv, ActiveSuspensionVectorEnv

__all__ = ["env_creator", "worker_env_vars", "RLLIB_AUTORESET_MODE"]

RLLIB_AUTORESET_MODE = "next_step"


def env_creator(env_config=None):
    """The env RLlib asks for: the native vector env when ``num_envs`` is in
    ``env_config`` (RLlib's vector entry point), else the single env."""
    kw = {k: v for k, v in dict(env_config or {}).items()}
    n = kw.pop("num_envs", None)
    if n is None:
        kw.pop("autoreset_mode", None)
        return ActiveSuspensionEnv(**kw)
    kw.setdefault("autoreset_mode", RLLIB_AUTORESET_MODE)
    return ActiveSuspensionVectorEnv(num_envs=int(n), **kw)


def worker_env_vars(threads_per_worker: int = 1) -> dict:
    """Environment variables for Ray workers running vtgym: numba (and torch's OpenMP)
    threads per worker, so n workers on n cores do not run n x n threads."""
    t = str(int(threads_per_worker))
    return {"NUMBA_NUM_THREADS": t, "OMP_NUM_THREADS": t, "MKL_NUM_THREADS": t}
