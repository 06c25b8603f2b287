"""Stable-Baselines3 ``VecEnv`` over the native vector env (no subprocesses: one kernel).

SB3 expects same-step reset with the last observation of a finished episode in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` for time-limit
ends; the adapter builds the native env in same-step autoreset (Gymnasium's SAME_STEP mode;
the native env's default is Gymnasium's NEXT_STEP), so it only reshapes its outputs.
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .suspension import ActiveSuspensionVectorEnv

__all__ = ["SuspensionSB3VecEnv", "VerticalSuspensionSB3VecEnv"]


class SuspensionSB3VecEnv(VecEnv):
    """``VecEnv`` of ``num_envs`` runs; kwargs go to the env (as for ``gym.make``), with
    ``model`` naming the coupled model (default: the scenario's, vertical)."""

    def __init__(self, num_envs: int = 8, seed: int | None = None, **env_kwargs):
        mode = env_kwargs.pop("autoreset_mode", "same_step")
        if mode not in ("same_step", AutoresetMode.SAME_STEP):
            raise ValueError(f"{type(self).__name__}: autoreset_mode = {mode!r}; SB3's VecEnv "
                             f"resets a run in the step that ends it: only 'same_step'")
        self.venv = ActiveSuspensionVectorEnv(num_envs=num_envs, autoreset_mode="same_step",
                                              **env_kwargs)
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._seed = seed
        self._actions = None
        self.venv.core.interface_name = f"{type(self).__name__}(num_envs={num_envs})"

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None  # the next resets continue the seeded generators
        return obs

    def step_async(self, actions):
        self._actions = actions  # checked (shape, dtype, finite) by the env's step

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        dones = term | trunc
        infos = []
        for i in range(self.num_envs):
            d = {k: v[i] for k, v in info.items()
                 if isinstance(v, np.ndarray) and not k.startswith("_") and k != "final_obs"}
            d.pop("final_info", None)
            if dones[i]:
                d["terminal_observation"] = info["final_obs"][i]
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            infos.append(d)
        return obs, rew.astype(np.float32), dones, infos

    def seed(self, seed=None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        fn = getattr(self.venv, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return list(self.venv.render() or [])


# the vertical env's adapter under its established name (same class: the model is a kwarg)
VerticalSuspensionSB3VecEnv = SuspensionSB3VecEnv
