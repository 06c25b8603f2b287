"""Gymnasium environments of vtgym (registered on ``import vtgym``).

Registering takes only gymnasium's registry: the env classes (and the physics, numba and
scipy under them) are imported when first used (``gym.make`` through the entry points, or
an attribute of this package), so that ``import vtgym`` stays cheap."""

import importlib

from gymnasium.envs.registration import register, registry

ENV_ID = "vtgym/VerticalActiveSuspension-v0"
SPATIAL_ENV_ID = "vtgym/SpatialActiveSuspension-v0"
# id -> its default kwargs: the model it runs and its default scenario (each id: the one
# env class, the one vector env, that model's task)
ENV_IDS = {
    ENV_ID: {"model": "vertical"},
    SPATIAL_ENV_ID: {"model": "spatial", "scenario": "spatial"},
}

for _id, _kwargs in ENV_IDS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="vtgym.envs.suspension:ActiveSuspensionEnv",
            vector_entry_point="vtgym.envs.suspension:ActiveSuspensionVectorEnv",
            kwargs=dict(_kwargs),
            disable_env_checker=False,
            # no max_episode_steps: gym.make would wrap a TimeLimit of that many steps
            # whatever episode_s and control_dt_s it is given; the env truncates itself
            # and its spec reports its horizon (vtgym.envs.suspension)
        )

# the package's classes, imported on first use
_LAZY = {"EnvConfig": "core", "SuspensionCore": "core", "VerticalSuspensionCore": "core",
         "ActiveSuspensionEnv": "suspension", "ActiveSuspensionVectorEnv": "suspension",
         "VerticalActiveSuspensionEnv": "suspension",
         "VerticalActiveSuspensionVectorEnv": "suspension"}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["ENV_ID", "SPATIAL_ENV_ID", "ENV_IDS", "EnvConfig", "SuspensionCore",
           "VerticalSuspensionCore",
           "ActiveSuspensionEnv", "ActiveSuspensionVectorEnv", "VerticalActiveSuspensionEnv",
           "VerticalActiveSuspensionVectorEnv"]
