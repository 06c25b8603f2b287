"""A trained RL policy as a measurement-dict controller (for ``vtgym.simulate`` and the
benchmark): it rebuilds, from the measurement, exactly the observation the policy saw in
``vtgym/VerticalActiveSuspension-v0`` (same scales, same velocity estimator, same order).

Policies are stored as an SB3 ``.zip`` with a same-named ``.yaml`` holding ``algo`` and the
env kwargs (``env``) it was trained with (``agents/train.py`` writes both).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vtgym.config import load_yaml
from vtgym.control import CurvePreview, LeakyIntegrator, ObservationLayout, finalise_observation
from vtgym.envs.core import EnvConfig, make_base_controller, select_actuators
from vtgym.envs.tasks import task_for_model
from vtgym.physics import model_class

__all__ = ["PolicyController", "load_policy_meta", "POLICY_ALGOS"]

# SB3's, ARS (agents/ars.py) and RLlib's exported policies (agents/rllib_train.py)
POLICY_ALGOS = ("SAC", "PPO", "TD3", "ARS", "RLLIB_PPO", "RLLIB_SAC")



def load_policy_meta(path) -> tuple[Path, dict]:
    """(zip path, metadata dict) of a stored policy; clear errors for missing files."""
    path = Path(path)
    zip_path = path if path.suffix == ".zip" else path.with_suffix(".zip")
    meta_path = zip_path.with_suffix(".yaml")
    if not zip_path.is_file():
        raise FileNotFoundError(f"policy file {zip_path} not found")
    if not meta_path.is_file():
        raise FileNotFoundError(f"policy metadata {meta_path} not found (the .yaml written "
                                "next to the .zip by agents/train.py)")
    meta = load_yaml(meta_path.read_text())
    if not isinstance(meta, dict) or "algo" not in meta or "env" not in meta:
        raise ValueError(f"{meta_path}: needs the keys 'algo' and 'env'")
    return zip_path, meta


class PolicyController:
    """``controller(measurement) -> forces`` from a stored SB3 policy.

    A residual policy (env option ``base_skyhook_Ns_per_m``) gets the same skyhook command
    added, from the same velocity estimates. The controller must be called at the env's
    control rate (``1 / control_dt_s``); the
    first calls check it. Returns the commanded forces of all the model's actuators (action
    times the force limit; zero for actuators the env did not enable): wrap it in
    :class:`agents.controllers.LaggedActuator` for the env's actuator dynamics.

    ``scenario``: the scenario it runs on (its curve gives the curve-preview observations of
    the spatial task; default: the training env's).
    """

    def __init__(self, path, deterministic: bool = True, name: str | None = None,
                 scenario=None):
        zip_path, meta = load_policy_meta(path)
        algo = str(meta["algo"]).upper()
        if algo not in POLICY_ALGOS:
            raise ValueError(f"{zip_path}: algo = {algo!r}; allowed: {', '.join(POLICY_ALGOS)}")
        if algo == "ARS":  # a linear policy (agents/ars.py): numpy only
            from .ars import LinearPolicy

            self.model = LinearPolicy.load(zip_path)
            n_obs = self.model.M.shape[1]
        elif algo.startswith("RLLIB_"):  # exported by agents/rllib_train.py: numpy only
            from .rllib_train import MLPPolicy

            self.model = MLPPolicy.load(zip_path)
            n_obs = self.model.n_obs
        else:
            try:
                import stable_baselines3 as sb3
            except ImportError as e:
                raise ImportError("RL policies need stable-baselines3 and torch: "
                                  "pip install torch==2.13.0 && pip install -e '.[rl]'") from e
            self.model = getattr(sb3, algo).load(zip_path, device="cpu")
            n_obs = self.model.observation_space.shape[0]
        env_kw = {k: v for k, v in meta["env"].items()}
        self.config = cfg = EnvConfig.from_kwargs(**env_kw)
        if cfg.privileged_obs or cfg.preview_m > 0 or cfg.obs_delay_steps:
            raise ValueError(f"{zip_path}: privileged, preview and delayed observations "
                             "have no measurement-dict equivalent")
        self.scenario = cfg.resolve_scenario()
        self.force_limit = float(cfg.force_limit_N if cfg.force_limit_N is not None
                                 else self.scenario.control.actuator_force_limit_N)
        self.control_dt = float(cfg.control_dt_s)
        self.deterministic = deterministic
        self.name = name or f"rl_{algo.lower()}"
        self.meta = meta
        model_cls = model_class(self.scenario.model)
        self.models = (model_cls.name,)
        self.control_rate_hz = 1.0 / self.control_dt
        self.active = select_actuators(model_cls, cfg.actuators)
        self.n_model_actuators = len(model_cls.actuators)
        # the env's own observation assembly and velocity estimator (vtgym.control)
        self.obs_layout = ObservationLayout(model_cls, cfg.velocity_estimates,
                                            actuators=[model_cls.actuators[i].name
                                                       for i in self.active])
        self._velocity = LeakyIntegrator(cfg.velocity_highpass_hz, self.control_dt,
                                         n=len(self.obs_layout.velocity_idx))
        names = self.obs_layout.all_velocity_names
        self._skyhook_velocity = [names.index(model_cls.actuators[i].velocity_estimate)
                                  for i in self.active]
        task = task_for_model(model_cls.name)
        self._curve_ahead = (np.asarray(cfg.curve_preview_m, float) if task.curve_preview
                             else np.zeros(0))
        run_sc = scenario if scenario is not None else self.scenario
        self.curve_preview = CurvePreview(self._curve_ahead,
                                          run_sc.speed_m_per_s * run_sc.duration_s + 50.0)
        self.curve_preview.set_curve(0, run_sc.curve)
        self.base_skyhook = float(cfg.base_skyhook_Ns_per_m)
        # a residual policy on a classical controller: the same controller, for this run
        self._base = (None if cfg.base_controller is None
                      else make_base_controller(cfg.base_controller, run_sc.replace(**{
                          "control.control_rate_hz": self.control_rate_hz})))
        self.observe_base = bool(cfg.observe_base_command)
        dim = (self.obs_layout.dim + 2 * len(self._curve_ahead)
               + (len(self.active) if self.observe_base else 0))
        if n_obs != dim:
            raise ValueError(f"{zip_path}: the policy takes {n_obs} observations, its env "
                             f"config gives {dim}")
        self.reset()

    @property
    def v_est(self) -> np.ndarray:
        """Velocity estimates (the model's ``estimated_velocities``), m/s."""
        return self._velocity.state

    def reset(self, seed=None):
        self._velocity.reset()
        if getattr(self, "_base", None) is not None:
            self._base.reset()
        self.last_action = np.zeros(len(self._skyhook_velocity))
        self._t_last = None

    def observation(self, m, base_command=None) -> np.ndarray:
        """The env observation for measurement ``m`` (advances the velocity estimator);
        ``base_command`` (N, enabled actuators) for a policy that observes its base's."""
        t = float(m["t"])
        rows = np.asarray(m["channels"], float)[None, :]
        if self._t_last is not None:
            if abs(t - self._t_last - self.control_dt) > 1e-6:
                raise ValueError(f"the policy was trained at control_dt_s = {self.control_dt} "
                                 f"but is called every {t - self._t_last:.6g} s: set "
                                 f"control.control_rate_hz = {1 / self.control_dt:g}")
            self._velocity.update(rows[:, self.obs_layout.velocity_idx][0])
        self._t_last = t
        obs = self.obs_layout.assemble(rows, np.array([float(m["speed"])]),
                                       self.last_action[None, :], self.v_est[None, :])
        if len(self._curve_ahead):
            obs = np.concatenate([obs, self.curve_preview.rows([0], [float(m["x_lead"])])],
                                 axis=1)
        if self.observe_base:
            obs = np.concatenate([obs, np.asarray(base_command, float)[None, :]
                                  / self.force_limit], axis=1)
        return finalise_observation(obs)[0]

    def __call__(self, m) -> np.ndarray:
        # the base's command first (one call per step, from this measurement)
        base = (None if self._base is None
                else np.asarray(self._base(m), float).reshape(-1)[self.active])
        action, _ = self.model.predict(self.observation(m, base),
                                       deterministic=self.deterministic)
        a = np.asarray(action, float).reshape(-1)
        if self.base_skyhook > 0 or self._base is not None:  # a residual policy
            a = self.config.residual_scale * a
            if self.base_skyhook > 0:  # the env's built-in skyhook plus it
                a = a - self.base_skyhook * self.v_est[self._skyhook_velocity] / \
                    self.force_limit
            if base is not None:  # a classical controller plus it
                a = a + base / self.force_limit
        a = np.clip(a, -1.0, 1.0)
        self.last_action = a
        forces = np.zeros(self.n_model_actuators)
        forces[self.active] = a * self.force_limit
        return forces
