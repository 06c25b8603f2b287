"""Gymnasium interface: one env class and one native vector env over any registered model
(``model=``); ``vtgym/VerticalActiveSuspension-v0`` is the vertical model's,
``vtgym/SpatialActiveSuspension-v0`` the spatial model's. The task (reward terms, costs) is
the model's (:mod:`vtgym.envs.tasks`).

Actions: Box(-1, 1, (n_enabled_actuators,)) per env, the model's actuators in order
(vertical: the front and rear bogie actuators; spatial: lateral front and rear, vertical
left/right front and rear; ``actuators=`` enables a subset) as a fraction of
``force_limit_N`` (default 10 kN), through the actuator model (first-order lag at
``actuator_bandwidth_hz`` with a rate limit, or ideal). One env step = ``control_dt_s``
(default 2 ms, 500 Hz) = 20 physics steps of 1e-4 s.

Observations (float32, scaled to order one; names in ``env.unwrapped.observation_names``):
the model's sensors (vertical: car-body accelerations at the centre and above each bogie,
bogie accelerations, secondary strokes and rates; spatial: lateral, vertical, roll and yaw
car-body accelerations, bogie lateral and yaw accelerations, lateral and vertical strokes
and rates), speed, last action, for the spatial task the design curvature and cant ahead;
optionally velocity estimates, noise (``obs_noise``) and delay (``obs_delay_steps``), the
privileged full vehicle state (``privileged_obs``) and a preview of the rail profile ahead
(``preview_m``, ``preview_points``).

Reward: the sum of the task's terms (all in ``info``), each -w * signal / reference, the
references the passive vehicle's values on the task's default scenario, so passive scores
about -1 per step there. Vertical: reward_ride (Wb, streaming EN 12299 filter at the
physics rate, three car-body points), reward_wheel_load ((P - P0)/P0)^2, reward_effort
(u/u_max)^2, reward_stroke (beyond 80 % of the bump-stop travel). Spatial: also
reward_ride_lateral (Wd), reward_derailment (Q/P), reward_axle_force (H against
Prud'homme's limit); its vertical ride term is reward_ride_vertical. ``info["cost"]`` (for
constrained RL) is 1 on a step with wheel unloading above ``unloading_limit``, a wheel off
the rail, a stroke at the bump stops and, spatial, Q/P above ``derailment_limit``, H above
``axle_force_limit`` of Prud'homme's limit, Q/P above Nadal's flange-climb limit.

``terminated``: divergence, a wheel off the rail for longer than ``max_airborne_s``, Q/P
above Nadal's limit for longer than ``max_flange_climb_s``, or (if
``terminate_on_bump_stop``) a bump-stop hit. ``truncated``: the episode's end
(``episode_s``, default 10 s).

Horizon and time: ``env.spec.max_episode_steps`` of a made env is its own horizon,
``episode_s / control_dt_s`` steps (5000 by default); the registered spec holds none, so
``gym.make`` wraps no ``TimeLimit`` that could disagree with an ``episode_s`` or
``control_dt_s`` given to it (the env truncates itself). ``env.unwrapped.dt`` is the
control step in seconds (as MuJoCo's envs have it).

Rendering (``render_mode="rgb_array"`` or ``"human"``): ``metadata["render_fps"]`` is set
per env to ``1 / dt``, so a video of one frame a step (Gymnasium's ``RecordVideo``) runs in
simulated time; a new picture is drawn at most ``render_draw_hz`` (25) times per simulated
second, ``render()`` returning the last one in between (a matplotlib drawing costs tens of
ms: one a step would be 500 a simulated second).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..arrays import describe_value
from ..runtime import notice_if_slow
from .core import OBS_BOUND, EnvConfig, SuspensionCore

__all__ = ["ActiveSuspensionEnv", "ActiveSuspensionVectorEnv", "VerticalActiveSuspensionEnv",
           "VerticalActiveSuspensionVectorEnv"]


def _render_fps(control_dt: float):
    """Frames per second of a video with one frame per control step: 1 / dt (an int where
    it is one, e.g. 500 at 2 ms)."""
    fps = 1.0 / control_dt
    return int(round(fps)) if abs(fps - round(fps)) < 1e-9 * fps else fps


def _spec_with_horizon(spec, episode_steps: int):
    """``spec`` with ``max_episode_steps`` the env's own horizon where it holds none (the
    one ``gym.make``/``gym.make_vec`` set on the unwrapped env: the registered spec has
    none, see the module docstring)."""
    if spec is None or spec.max_episode_steps is not None:
        return spec
    return dataclasses.replace(spec, max_episode_steps=int(episode_steps))


def _spaces(core):
    act = spaces.Box(-1.0, 1.0, shape=(core.n_actuators,), dtype=np.float32)
    # scaled observations are of order one; the bound only catches runaway values
    obs = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(core.obs_dim,), dtype=np.float32)
    return act, obs


class _ControlStepAndHorizon:
    """``dt`` (the control step, one ``step``, s, as MuJoCo's envs have it) and a ``spec``
    whose ``max_episode_steps`` is the env's own horizon (``episode_s / control_dt_s``
    steps), whatever spec ``gym.make`` or ``gym.make_vec`` hands it; for the env and the
    vector env alike (both hold their task as ``self.core``)."""

    @property
    def dt(self) -> float:
        return self.core.control_dt

    @property
    def spec(self):
        return self.__dict__.get("_spec")

    @spec.setter
    def spec(self, spec) -> None:
        self._spec = _spec_with_horizon(spec, self.core.episode_steps)


class ActiveSuspensionEnv(_ControlStepAndHorizon, gym.Env):
    """Active suspension of a rail vehicle on an elastic track; ``model`` names the coupled
    model (default: the scenario's); every other kwarg is an :class:`EnvConfig` field."""

    # render_fps: the default control step's (2 ms); each env sets its own 1 / dt
    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 500}
    render_draw_hz = 25.0  # new pictures per simulated second (render() between: the last)

    def __init__(self, render_mode: str | None = None, **kwargs):
        self.config = EnvConfig.from_kwargs(**kwargs)
        with notice_if_slow(f"setting up the env ({self.config.model or 'scenario'} model)"):
            self.core = SuspensionCore(self.config, n_envs=1)
        self.core.interface_name = type(self).__name__  # named when an input is refused
        self.action_space, self.observation_space = _spaces(self.core)
        self.observation_names = self.core.observation_names()
        self.metadata = {**type(self).metadata, "render_fps": _render_fps(self.dt)}
        self.render_mode = render_mode
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs = self.core.reset_envs([0], [self.np_random], options)
        self._needs_reset = False
        return obs[0], {}

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        obs, reward, term, trunc, info = self.core.step_single(action)
        if term or trunc:
            self._needs_reset = True
        if self.render_mode is not None:
            self._get_renderer().record()
            if self.render_mode == "human":
                self.render()
        return obs, reward, term, trunc, info

    def get_state(self) -> dict:
        """A snapshot of the run (physics, actuator, filters, generator) for planners."""
        return self.core.get_state(0) | {"needs_reset": self._needs_reset}

    def set_state(self, state: dict) -> None:
        """Put the run back to a snapshot of :meth:`get_state` (of this env's
        configuration); any other dict is refused with a ValueError naming the key."""
        who = f"{type(self).__name__}.set_state"
        if not (isinstance(state, dict) and isinstance(state.get("needs_reset"), bool)):
            raise ValueError(f"{who}: the state must be a dict from get_state() with its "
                             f"'needs_reset' flag (a bool), got {describe_value(state)}")
        self.core.set_state(0, {k: v for k, v in state.items() if k != "needs_reset"})
        self._needs_reset = state["needs_reset"]

    def render(self):
        """The run's picture (an RGB array; ``"human"``: drawn in a window, None): a new
        one when ``1 / render_draw_hz`` of simulated time has passed since the last (or the
        run was reset), else the last again."""
        if self.render_mode is None:
            return None
        return self._get_renderer().frame(1.0 / self.render_draw_hz)

    def _get_renderer(self):
        from .render import Renderer
        if getattr(self, "_renderer", None) is None:
            self._renderer = Renderer(self.core, 0, human=self.render_mode == "human")
        return self._renderer

    def close(self):
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None


_AUTORESET_MODES = {"same_step": AutoresetMode.SAME_STEP, "samestep": AutoresetMode.SAME_STEP,
                    "next_step": AutoresetMode.NEXT_STEP, "nextstep": AutoresetMode.NEXT_STEP,
                    AutoresetMode.SAME_STEP: AutoresetMode.SAME_STEP,
                    AutoresetMode.NEXT_STEP: AutoresetMode.NEXT_STEP}


class ActiveSuspensionVectorEnv(_ControlStepAndHorizon, VectorEnv):
    """Native batched version: one compiled kernel advances all runs (threads over runs).

    Autoreset (``autoreset_mode``, declared in ``metadata["autoreset_mode"]``):

    * ``"next_step"`` (default: Gymnasium's, which its vector wrappers such as
      ``NormalizeObservation`` require; RLlib expects it too): the step that ends a run
      returns its last observation; the next step resets it, ignores its action and returns
      the reset observation with reward 0 and neither flag (the batch kernel advances all
      runs, so a run being reset is stepped from a snapshot and put back).
    * ``"same_step"`` (what Stable-Baselines3 expects: :mod:`vtgym.envs.sb3` asks for it):
      a run that ends is reset inside the step that ended it; its last observation and info
      are in ``info["final_obs"]`` and ``info["final_info"]`` (masks ``_final_obs``,
      ``_final_info``).

    ``dt``, ``spec.max_episode_steps`` and ``metadata["render_fps"]`` as on the single env
    (``max_episode_steps=``, which ``gym.make_vec`` passes from a spec that holds one, must
    be the env's horizon); ``render()`` gives one picture per run.

    Env i of a batch reset with ``seed=s`` follows the single env reset with ``seed=s + i``,
    across its autoresets too.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 500,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    render_draw_hz = ActiveSuspensionEnv.render_draw_hz

    def __init__(self, num_envs: int = 1, render_mode: str | None = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, **kwargs):
        mode = _AUTORESET_MODES.get(autoreset_mode if isinstance(autoreset_mode, AutoresetMode)
                                    else str(autoreset_mode).lower())
        if mode is None:
            raise ValueError(f"autoreset_mode = {autoreset_mode!r}; allowed: 'same_step', "
                             f"'next_step' (or gymnasium.vector.AutoresetMode.SAME_STEP / "
                             f"NEXT_STEP)")
        self.autoreset_mode = mode
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.num_envs = int(num_envs)
        with notice_if_slow(f"setting up a vector env of {self.num_envs} runs"):
            self.core = SuspensionCore(self.config, n_envs=self.num_envs)
        self.core.interface_name = f"{type(self).__name__}(num_envs={self.num_envs})"
        self.single_action_space, self.single_observation_space = _spaces(self.core)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.observation_names = self.core.observation_names()
        if max_episode_steps is not None and max_episode_steps != self.core.episode_steps:
            raise ValueError(
                f"{type(self).__name__}: max_episode_steps = {max_episode_steps!r}, but "
                f"this env truncates its runs after episode_s / control_dt_s = "
                f"{self.core.episode_steps} steps; set the horizon with episode_s")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode,
                         "render_fps": _render_fps(self.dt)}
        self.render_mode = render_mode
        self._renderers = None  # one per run, built by the first render()
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._reset_next = np.zeros(self.num_envs, dtype=bool)  # next_step: ended last step

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is not None:
            seeds = list(seed) if isinstance(seed, (list, tuple)) else [
                seed + i for i in range(self.num_envs)]
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        with notice_if_slow(f"resetting {self.num_envs} runs (static solves, pre-rolls)"):
            obs = self.core.reset_envs(range(self.num_envs), self._rngs, options)
        self._reset_next[:] = False
        return obs, {}

    def step(self, actions):
        if self._renderers is not None:  # the traces of the pictures (after the step)
            out = self._step(actions)
            for r in self._renderers:
                r.record()
            return out
        return self._step(actions)

    def _step(self, actions):
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._step_next_step(actions)
        obs, reward, term, trunc, info = self.core.step(actions)
        if self.core.n_done:  # counted by the compiled step (term | trunc, any(): ~2 us)
            done = term | trunc
            idx = np.nonzero(done)[0]
            final_obs = np.empty(self.num_envs, dtype=object)
            for i in idx:
                final_obs[i] = obs[i].copy()
            info["final_obs"] = final_obs
            info["_final_obs"] = done.copy()
            info["final_info"] = {k: v.copy() for k, v in info.items()
                                  if isinstance(v, np.ndarray) and k not in ("final_obs",)}
            info["_final_info"] = done.copy()
            obs = obs.copy()
            obs[idx] = self.core.reset_envs(idx, None, None)
        return obs, reward, term, trunc, info  # reward: a float64 copy (core.step)

    def _step_next_step(self, actions):
        core = self.core
        idx = np.nonzero(self._reset_next)[0]
        if idx.size:
            reset_obs = core.reset_envs(idx, None, None)
            snapshots = [core.get_state(int(i)) for i in idx]
        obs, reward, term, trunc, info = core.step(actions)  # reward: a copy
        if idx.size:
            for i, state in zip(idx, snapshots, strict=True):
                core.set_state(int(i), state)  # the reset state, as if not stepped
            obs = obs.copy()
            obs[idx] = reset_obs
            reward[idx] = 0.0
            term[idx] = False
            trunc[idx] = False
        self._reset_next = term | trunc
        return obs, reward, term, trunc, info

    def render(self):
        """One picture per run (RGB arrays), each drawn anew as the single env's
        (``render_draw_hz``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderers is None:
            from .render import Renderer
            self._renderers = [Renderer(self.core, i) for i in range(self.num_envs)]
        return tuple(r.frame(1.0 / self.render_draw_hz) for r in self._renderers)

    def close_extras(self, **kwargs: Any):
        for r in self.__dict__.get("_renderers") or ():  # (none if __init__ raised)
            r.close()
        self._renderers = None


class VerticalActiveSuspensionEnv(ActiveSuspensionEnv):
    """:class:`ActiveSuspensionEnv` on the vertical model (the registered
    ``vtgym/VerticalActiveSuspension-v0``)."""

    def __init__(self, render_mode: str | None = None, **kwargs):
        kwargs.setdefault("model", "vertical")
        super().__init__(render_mode=render_mode, **kwargs)


class VerticalActiveSuspensionVectorEnv(ActiveSuspensionVectorEnv):
    """:class:`ActiveSuspensionVectorEnv` on the vertical model."""

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **kwargs):
        kwargs.setdefault("model", "vertical")
        super().__init__(num_envs=num_envs, render_mode=render_mode, **kwargs)
