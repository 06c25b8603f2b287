"""Augmented Random Search (Mania, Guy & Recht 2018, "Simple random search provides a
competitive approach to reinforcement learning", ARS V2-t) for vtgym's suspension tasks.

A linear policy ``action = clip(M (obs - mean) / std, -1, 1)`` on the env's observation
(normalised by running statistics of the states visited). Each iteration perturbs ``M`` in
``n_directions`` random directions, both signs, and runs all ``2 n_directions`` policies at
once on the native vector env (one batched kernel call per control step), every one of them
on the same profiles, speeds and spectra (common random numbers: the difference of a
pair's returns is then the perturbation's effect, not the profile's); the ``top_directions``
best pairs step ``M`` along their return differences, scaled by the returns' spread.

Why it suits the suspension task: the classical optima are linear feedback laws (skyhook,
LQG's state feedback on filtered estimates), a linear residual on a classical base starts at
exactly the base (``M = 0``) and the return differences are measured on identical track,
where a Q-function learnt from one noisy per-step ride reward never became accurate enough
to improve on a tuned base (see the README's learning section).

Gated (``ars.gate``): ``action = clip(M [x, g x], -1, 1)`` with x the normalised observation
and g the running RMS of one observation over its standard deviation (``gate.observation``,
not centred: a curve's curvature gates 0 on tangent track; an exponential window of
``gate.window_s``): two linear laws blended by a measured roughness, so that one policy can
act as one law on smooth track and another on rough (a linear law common to both can only
average them). A saturating gate (``gate.full_at``, optionally ``gate.zero_below``) reads
the observation itself and weighs the second law clip((RMS - zero_below) / (full_at -
zero_below), 0, 1): a switch, e.g. off on tangent track and fully on in any curve. M starts
at zero: the gated policy starts as its base too.

Warm start (``ars.warm_start``, :mod:`agents.behaviour_cloning`): before the search, M is
fitted by DAgger to a classical teacher's command in each env variant (e.g. the base on
tangent track and the modal skyhook in a curve), so that the search starts from the best
classical law of each variant rather than from the base everywhere.

Stored policy: ``<out>/best_model.zip`` (an ``.npz`` archive: ``M``, ``obs_mean``,
``obs_std``; gated: ``gate_index``, ``gate_alpha``) with ``best_model.yaml`` (``algo: ARS``,
the env kwargs, the training config, the validation history), as the SB3 policies;
:class:`LinearPolicy` loads it.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import yaml

from vtgym.envs.core import EnvConfig, SuspensionCore

from .behaviour_cloning import check_warm_start, clone_teachers

ARS_DEFAULTS = {
    "n_directions": 8,         # random directions per iteration (2x as many rollouts)
    "top_directions": 4,       # the best pairs used in the update
    "step_size": 0.02,         # alpha
    "noise_std": 0.03,         # nu: perturbation of M, in action units per normalised obs
    "episode_s": 5.0,          # length of a training rollout
    "rollouts_per_iteration": 2,  # profiles per iteration (each seen by every policy)
    "termination_penalty": 1.0,  # reward per step lost to an early termination (passive ~1)
    # what a rollout scores: "reward", its mean reward per step; "log_cost", minus the log of
    # its mean cost per step (-reward), so that each profile counts by its ratio to the
    # others' (a 10 % lower cost scores the same on smooth and on rough track, as a
    # benchmark's geometric mean of ratios counts it; the squared-acceleration reward
    # otherwise lets the roughest profiles decide)
    "objective": "reward",
    # objective "ratio_to_reference": each profile's cost over the least cost of these
    # classical controllers (names in configs/agents/controllers.yaml) run on the same
    # profile, scored -(log r + hinge max(0, log r)): the benchmark's ratio to the best
    # classical controller of each case, the cases it loses weighed (1 + hinge) times
    "references": [],
    "hinge": 2.0,
    # a roughness-scheduled policy: {observation: <an observation name>, window_s: <s>}
    "gate": None,
    # behaviour cloning of a classical teacher per env variant before the search
    # (agents.behaviour_cloning: {teachers, dagger_iterations, rollouts, ridge}; null: M = 0)
    "warm_start": None,
}
OBJECTIVES = ("reward", "log_cost", "ratio_to_reference")


class ZeroPolicy:
    """A zero action (``predict``'s signature): the env's base controller alone."""

    def __init__(self, n_act: int):
        self.n_act = n_act

    def predict(self, obs, deterministic: bool = True):
        return np.zeros(self.n_act, np.float32), None


def reference_kwargs(env_kwargs: dict, name: str) -> dict:
    """The env kwargs of a reference run: the classical controller ``name`` as the whole
    command (a base with a zero residual), on the env's scenario, profiles and reward."""
    kw = {k: v for k, v in env_kwargs.items()
          if k not in ("estimator", "observe_base_state", "observe_base_command",
                       "base_skyhook_Ns_per_m", "residual_scale")}
    kw["base_controller"] = name
    return kw


def ratio_score(mean_reward, reference_reward, hinge: float):
    """-(log r + hinge max(0, log r)), r the policy's cost over the reference's."""
    log_r = (np.log(np.maximum(-np.asarray(mean_reward, float), 1e-12))
             - np.log(max(-float(reference_reward), 1e-12)))
    return -(log_r + hinge * np.maximum(log_r, 0.0))


def score(mean_reward, objective: str):
    """A rollout's score from its mean reward per step (``ARS_DEFAULTS['objective']``)."""
    r = np.asarray(mean_reward, float)
    if objective == "log_cost":
        return -np.log(np.maximum(-r, 1e-12))
    return r


class LinearPolicy:
    """``predict(obs) -> (action, None)`` of a stored ARS policy (SB3's call signature).

    Gated (``gate_index`` >= 0): the features are [x, g x], g the running RMS of
    z = obs_i / std_i, i = ``gate_index`` (not centred; update ``g^2 += gate_alpha (z^2 -
    g^2)`` per call, started at z^2); :meth:`reset_episode` starts a new episode's window.
    A saturating gate (``gate_full_at`` > 0): z = obs_i itself and the weight
    g = clip((RMS - gate_zero_below) / (gate_full_at - gate_zero_below), 0, 1), a switch
    from one law (0) to the other (1); split (``gate_split``): the features [(1 - g) x, g x],
    the two laws' gains apart (the same policies, another parametrisation: a search step on
    one law leaves the other where it is)."""

    def __init__(self, M, obs_mean, obs_std, gate_index: int = -1, gate_alpha: float = 0.0,
                 gate_full_at: float = 0.0, gate_zero_below: float = 0.0,
                 gate_split: bool = False):
        self.M = np.asarray(M, float)
        self.obs_mean = np.asarray(obs_mean, float)
        self.obs_std = np.asarray(obs_std, float)
        self.gate_index = int(gate_index)
        self.gate_alpha = float(gate_alpha)
        self.gate_full_at = float(gate_full_at)
        self.gate_zero_below = float(gate_zero_below)
        self.gate_split = bool(gate_split)
        self.reset_episode()

    @property
    def n_obs(self) -> int:
        return self.obs_mean.shape[0]

    @classmethod
    def load(cls, path) -> LinearPolicy:
        with np.load(path) as z:
            gate = ((int(z["gate_index"]), float(z["gate_alpha"]),
                     float(z["gate_full_at"]) if "gate_full_at" in z else 0.0,
                     float(z["gate_zero_below"]) if "gate_zero_below" in z else 0.0,
                     bool(z["gate_split"]) if "gate_split" in z else False)
                    if "gate_index" in z else (-1, 0.0, 0.0, 0.0))
            return cls(z["M"], z["obs_mean"], z["obs_std"], *gate)

    def save(self, path) -> None:
        extra = ({"gate_index": self.gate_index, "gate_alpha": self.gate_alpha,
                  **({"gate_full_at": self.gate_full_at,
                      "gate_zero_below": self.gate_zero_below}
                     if self.gate_full_at > 0 else {}),
                  **({"gate_split": True} if self.gate_split else {})}
                 if self.gate_index >= 0 else {})
        with open(path, "wb") as f:  # an .npz archive under the policy's .zip name
            np.savez(f, M=self.M, obs_mean=self.obs_mean, obs_std=self.obs_std, **extra)

    def reset_episode(self) -> None:
        self._gate_ms = None  # the gate's mean square: none before the episode's first call

    def predict(self, obs, deterministic: bool = True):
        obs = np.asarray(obs, float)
        x = (obs - self.obs_mean) / self.obs_std
        if self.gate_index >= 0:
            gate = (self.gate_index, self.gate_alpha, self.gate_full_at, self.gate_zero_below,
                    self.gate_split)
            self._gate_ms = gate_update(self._gate_ms, gate_input(obs, self.obs_std, gate),
                                        self.gate_alpha)
            x = gated_features(x, self._gate_ms, *gate[2:])
        a = np.clip(x @ self.M.T, -1.0, 1.0)
        return a.astype(np.float32), None


def gate_update(mean_square, x_gate, alpha: float):
    """The gate's running mean square after one more sample (the first starts it)."""
    x2 = np.asarray(x_gate, float) ** 2
    return x2 if mean_square is None else mean_square + alpha * (x2 - mean_square)


def gate_input(obs, obs_std, gate):
    """The gated observation as the gate reads it: over its standard deviation, or itself
    for a saturating gate (its ``full_at`` in the observation's own units)."""
    index, full_at = gate[0], gate[2]
    return obs[..., index] if full_at > 0 else obs[..., index] / obs_std[index]


def gate_weight(mean_square, full_at: float = 0.0, zero_below: float = 0.0,
                split: bool = False):
    """g = sqrt(mean_square); for a saturating gate (full_at > 0) the weight
    clip((g - zero_below) / (full_at - zero_below), 0, 1) (whether the features are split
    does not change it)."""
    g = np.sqrt(np.asarray(mean_square, float))
    if full_at <= 0:
        return g
    return np.clip((g - zero_below) / (full_at - zero_below), 0.0, 1.0)


def gated_features(x, mean_square, full_at: float = 0.0, zero_below: float = 0.0,
                   split: bool = False):
    """[x, g x] with g = :func:`gate_weight` (per row for a batch); ``split``: [(1 - g) x,
    g x]."""
    g = gate_weight(mean_square, full_at, zero_below)[..., None]
    return np.concatenate([(1.0 - g) * x if split else x, g * x], axis=-1)


GATE_KEYS = {"observation", "window_s"}  # a saturating gate: full_at[, zero_below][, split]
SATURATING_KEYS = {"full_at", "zero_below", "split", "base_when_full"}


def gate_settings(gate, observation_names, control_dt_s: float) -> tuple:
    """(index, alpha, full_at, zero_below[, split]) of ``ars.gate`` ({observation,
    window_s[, full_at[, zero_below][, split]]}) for an env's observation names and control
    step; (-1, 0, 0, 0) without a gate (full_at 0: not saturating). ``split: true`` (a
    saturating gate only) gives the policy the features [(1 - g) x, g x];
    ``base_when_full: true`` (with split) keeps the second law at zero through the search,
    so that where the gate is fully on the policy is its base (read by :func:`train_ars`).
    Clear errors naming the key."""
    if gate is None:
        return -1, 0.0, 0.0, 0.0
    if not (isinstance(gate, dict) and GATE_KEYS <= set(gate) <= GATE_KEYS | SATURATING_KEYS
            and ("zero_below" not in gate or "full_at" in gate)
            and ("split" not in gate or "full_at" in gate)):
        raise ValueError(f"ars.gate = {gate!r} must be a mapping with the keys observation "
                         "and window_s, optionally full_at, zero_below and split (these with "
                         "full_at) (or null)")
    for key in ("split", "base_when_full"):
        if not isinstance(gate.get(key, False), bool):
            raise ValueError(f"ars.gate.{key} = {gate[key]!r} must be true or false")
    if gate.get("base_when_full", False) and not gate.get("split", False):
        raise ValueError("ars.gate.base_when_full needs split: true (the second law's gains "
                         "apart, kept at zero)")
    names = list(observation_names)
    if gate["observation"] not in names:
        raise ValueError(f"ars.gate.observation = {gate['observation']!r}; allowed: the env's "
                         f"observation names {', '.join(names)}")
    window = float(gate["window_s"])
    if not (math.isfinite(window) and window >= control_dt_s):
        raise ValueError(f"ars.gate.window_s = {gate['window_s']} must be >= the control "
                         f"step {control_dt_s} s")
    full_at = float(gate.get("full_at", 0.0))
    zero_below = float(gate.get("zero_below", 0.0))
    if "full_at" in gate and not (math.isfinite(full_at) and full_at > 0):
        raise ValueError(f"ars.gate.full_at = {gate['full_at']} must be > 0 (the gated "
                         "observation's RMS at which the second law is fully on)")
    if not (math.isfinite(zero_below) and 0 <= zero_below < max(full_at, 1e-300)):
        raise ValueError(f"ars.gate.zero_below = {gate.get('zero_below')} must be in [0, "
                         f"full_at = {full_at}) (the RMS below which the second law is off)")
    out = (names.index(gate["observation"]), control_dt_s / window, full_at, zero_below)
    return out + (True,) if gate.get("split", False) else out


class RunningStats:
    """Mean and variance of the observations visited (Welford, batched)."""

    def __init__(self, dim: int):
        self.n = 0
        self.mean = np.zeros(dim)
        self.m2 = np.zeros(dim)

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, float).reshape(-1, self.mean.shape[0])
        n_b = x.shape[0]
        mean_b = x.mean(axis=0)
        m2_b = ((x - mean_b) ** 2).sum(axis=0)
        n = self.n + n_b
        delta = mean_b - self.mean
        self.mean = self.mean + delta * n_b / n
        self.m2 = self.m2 + m2_b + delta**2 * self.n * n_b / n
        self.n = n

    @property
    def std(self) -> np.ndarray:
        # constant observations (e.g. the speed within one profile) keep unit scale
        var = self.m2 / max(self.n - 1, 1)
        return np.where(var > 1e-12, np.sqrt(var), 1.0)


def check_ars_settings(ars: dict) -> dict:
    """The config's ``ars:`` block over the defaults; clear errors naming the key."""
    unknown = set(ars) - set(ARS_DEFAULTS)
    if unknown:
        raise ValueError(f"ars: unknown key(s) {sorted(unknown)}; allowed: "
                         f"{', '.join(ARS_DEFAULTS)}")
    s = {**ARS_DEFAULTS, **ars}
    if not (int(s["n_directions"]) == s["n_directions"] and s["n_directions"] >= 1):
        raise ValueError(f"ars.n_directions = {s['n_directions']} must be a whole number >= 1")
    if not (1 <= s["top_directions"] <= s["n_directions"]):
        raise ValueError(f"ars.top_directions = {s['top_directions']} must be in "
                         f"[1, n_directions = {s['n_directions']}]")
    if s["objective"] not in OBJECTIVES:
        raise ValueError(f"ars.objective = {s['objective']!r}; allowed: "
                         f"{', '.join(OBJECTIVES)}")
    refs = s["references"]
    if not (isinstance(refs, list) and all(isinstance(r, str) for r in refs)):
        raise ValueError(f"ars.references = {refs!r} must be a list of controller names")
    if refs:
        from .registry import load_controller_specs

        specs = load_controller_specs()
        unknown = [r for r in refs if r not in specs or specs[r].get("type") == "policy"]
        if unknown:
            raise ValueError(f"ars.references {unknown}: not classical controllers of "
                             "configs/agents/controllers.yaml; allowed: "
                             + ", ".join(n for n, sp in specs.items()
                                         if sp.get("type") != "policy"))
    if (s["objective"] == "ratio_to_reference") != bool(refs):
        raise ValueError("ars.objective ratio_to_reference needs ars.references (controller "
                         "names), and ars.references that objective")
    gate = s["gate"]
    if gate is not None and not (isinstance(gate, dict)
                                 and GATE_KEYS <= set(gate) <= GATE_KEYS | SATURATING_KEYS):
        raise ValueError(f"ars.gate = {gate!r} must be a mapping with the keys observation "
                         "and window_s, optionally full_at and zero_below (or null)")
    if not (float(s["hinge"]) >= 0 and math.isfinite(float(s["hinge"]))):
        raise ValueError(f"ars.hinge = {s['hinge']} must be >= 0")
    for key in ("step_size", "noise_std", "episode_s"):
        if not float(s[key]) > 0:
            raise ValueError(f"ars.{key} = {s[key]} must be > 0")
    if not (int(s["rollouts_per_iteration"]) == s["rollouts_per_iteration"]
            and s["rollouts_per_iteration"] >= 1):
        raise ValueError(f"ars.rollouts_per_iteration = {s['rollouts_per_iteration']} must "
                         "be a whole number >= 1")
    return s


def ars_update(M, delta, r_plus, r_minus, top: int, step_size: float) -> np.ndarray:
    """ARS's step: the ``top`` directions with the best max(r+, r-) move ``M`` along
    (r+ - r-) delta, divided by the standard deviation of their 2 top returns."""
    order = np.argsort(-np.maximum(r_plus, r_minus))[:top]
    sigma_r = np.std(np.concatenate([r_plus[order], r_minus[order]]))
    if not sigma_r > 0:
        return M
    step = np.einsum("k,kij->ij", r_plus[order] - r_minus[order], delta[order])
    return M + step_size / (top * sigma_r) * step


def policy_features(obs, stats, gate, gate_ms):
    """A linear policy's features of one step of every run: (obs - mean) / std, gated
    ([x, g x], the gate's running mean square ``gate_ms`` updated) where ``gate`` says."""
    x = (obs - stats.mean) / stats.std
    gate_index, gate_alpha = gate[:2]
    if gate_index >= 0:
        gate_ms = gate_update(gate_ms, gate_input(obs, stats.std, gate), gate_alpha)
        x = gated_features(x, gate_ms, *gate[2:])
    return x, gate_ms


def rollout(core, policies_M, obs_stats, options, n_steps, penalty, collect=None,
            gate=(-1, 0.0, 0.0, 0.0)):
    """Run every policy ``policies_M[b]`` (n_envs, n_act, n_features) on env b from the same
    reset ``options``; returns each one's mean reward per step (terminated runs score
    ``-penalty`` for the steps they lost). ``collect``: a list the visited observations
    are appended to. ``gate``: (index, alpha) of a gated policy (:class:`LinearPolicy`)."""
    n = core.n_envs
    envs = np.arange(n)
    obs = core.reset_envs(envs, options=options)
    total = np.zeros(n)
    alive = np.ones(n, dtype=bool)
    gate_ms = None
    for _ in range(n_steps):
        if collect is not None:
            collect.append(obs[alive].copy())
        x, gate_ms = policy_features(obs, obs_stats, gate, gate_ms)
        a = np.clip(np.einsum("bij,bj->bi", policies_M, x), -1.0, 1.0)
        a[~alive] = 0.0
        obs, r, term, trunc, _ = core.step(a)
        total += np.where(alive, r, -penalty)
        alive &= ~np.asarray(term, bool)
        if not alive.any():
            break
    return total / n_steps


def env_variants(cfg: dict, rollout_s: float) -> list[dict]:
    """The env kwargs of each training variant: the config's ``env`` alone, or with each
    mapping of ``env_variants`` over it (e.g. the tangent track, then a curve scenario);
    a variant's ``episode_s`` is its rollout length (default ``ars.episode_s``)."""
    base = dict(cfg.get("env", {}))
    variants = cfg.get("env_variants") or [{}]
    if not isinstance(variants, list) or not all(isinstance(v, dict) for v in variants):
        raise ValueError("env_variants must be a list of mappings of env kwargs")
    out = []
    for v in variants:
        kw = {**base, **{k: x for k, x in v.items() if k != "eval"}}
        kw["episode_s"] = float(v.get("episode_s", rollout_s))
        out.append(kw)
    return out


EVAL_KEYS = ("seeds", "speed_kmh", "spectrum", "contact")


def variant_eval(cfg: dict, j: int) -> tuple:
    """(seeds, speeds, spectra, contacts) of variant j's validation episodes: its own
    ``env_variants[j].eval`` (the keys of the config's ``eval``, and ``contact``: the
    wheel-rail pair of each episode, an index into ``contact_choices``) over the config's
    ``eval``."""
    from .train import eval_settings

    seeds, speeds, spectra, _ = eval_settings(cfg)
    contacts = cfg.get("eval", {}).get("contact")
    variants = cfg.get("env_variants") or [{}]
    own = variants[j].get("eval") if j < len(variants) else None
    if own is not None:
        unknown = set(own) - set(EVAL_KEYS)
        if unknown:
            raise ValueError(f"env_variants[{j}].eval: unknown key(s) {sorted(unknown)}; "
                             f"allowed: {', '.join(EVAL_KEYS)}")
        seeds = own.get("seeds", seeds)
        speeds = own.get("speed_kmh", [300.0] * len(seeds) if "seeds" in own else speeds)
        spectra, contacts = own.get("spectrum", spectra), own.get("contact", contacts)
    return seeds, speeds, spectra, contacts


def training_cores(cfg: dict, s: dict):
    """Each env variant's kwargs, its batched core (2 n_directions runs) and its rollout
    length in steps; the variants must share one policy's spaces (a clear error if not)."""
    variants = env_variants(cfg, float(s["episode_s"]))
    cores = [SuspensionCore(EnvConfig.from_kwargs(**kw), n_envs=2 * int(s["n_directions"]))
             for kw in variants]
    n_obs, n_act = cores[0].obs_dim, cores[0].n_actuators
    for j, c in enumerate(cores[1:], start=1):
        if (c.obs_dim, c.n_actuators) != (n_obs, n_act):
            raise ValueError(f"env_variants[{j}] gives {c.obs_dim} observations and "
                             f"{c.n_actuators} actions, env gives {n_obs} and {n_act}: the "
                             "variants must share one policy's spaces")
    n_steps = [int(round(kw["episode_s"] / c.control_dt)) for kw, c in
               zip(variants, cores, strict=True)]
    return variants, cores, n_steps


def write_policy_meta(out: Path, cfg: dict, steps: int, wall_s: float, iterations: int,
                      history: list, config_path: str | None) -> None:
    """``best_model.yaml`` beside the stored policy: the env kwargs, the training config,
    the validation history and the command that trains it."""
    seed = int(cfg.get("seed", 0))
    meta = {"algo": "ARS", "seed": seed, "total_timesteps": steps, "wall_time_s": wall_s,
            "iterations": iterations, "env": dict(cfg.get("env", {})),
            "training_config": cfg, "validation": history,
            "command": f"python -m agents.train --config {config_path or '<config.yaml>'} "
                       f"--seed {seed}"}
    (out / "best_model.yaml").write_text(yaml.safe_dump(json.loads(json.dumps(meta))))


def checked_warm_start(ws, cores, gate) -> dict | None:
    """``ars.warm_start`` checked whole before any rollout: its keys and values, the
    saturating gate gated labels need, and each teacher built once for its variant's
    scenario (a bad spec fails here, not minutes into training)."""
    warm = check_warm_start(ws, len(cores))
    if warm is None:
        return None
    if warm["gated_labels"] and gate[2] <= 0:
        raise ValueError("ars.warm_start.gated_labels needs a saturating ars.gate (full_at): "
                         "the labels are weighed by the gate's 0..1")
    from .registry import load_controller_specs, make_controller

    for j, (core, teacher) in enumerate(zip(cores, warm["teachers"], strict=True)):
        if teacher is None:
            continue
        spec = load_controller_specs()[teacher] if isinstance(teacher, str) else teacher
        try:
            make_controller(f"warm_start.teachers[{j}]", spec, core.scenario)
        except Exception as exc:
            raise ValueError(f"ars.warm_start.teachers[{j}] = {teacher!r}: {exc}") from exc
    return warm


def warm_start(warm, cores, n_steps, stats, gate, rng, M):
    """The checked ``ars.warm_start``'s policy (:mod:`agents.behaviour_cloning`), or M."""
    if warm is None:
        return M
    return clone_teachers(cores, n_steps, warm, stats,
                          lambda obs, ms: policy_features(obs, stats, gate, ms), rng,
                          lambda ms: gate_weight(ms, *gate[2:]))


def train_ars(cfg: dict, steps: int, out: Path, config_path: str | None, evaluate,
              write_learning_curve) -> Path:
    """ARS on the config's env (``agents.train``'s ``algo: ARS``); with ``env_variants``,
    every iteration runs the perturbed policies on each variant (its own profiles)."""
    s = check_ars_settings(dict(cfg.get("ars") or {}))
    seed = int(cfg.get("seed", 0))
    rng = np.random.default_rng(seed)
    n_dir, top = int(s["n_directions"]), int(s["top_directions"])
    variants, cores, n_steps = training_cores(cfg, s)
    n_obs, n_act = cores[0].obs_dim, cores[0].n_actuators
    # the reference controllers of each variant (objective ratio_to_reference), one run each
    ref_names = list(s["references"])
    ref_cores = [[SuspensionCore(EnvConfig.from_kwargs(**reference_kwargs(kw, name)), n_envs=1)
                  for name in ref_names] for kw in variants]
    stats = RunningStats(n_obs)
    gate = gate_settings(s["gate"], cores[0].observation_names(), cores[0].control_dt)
    base_when_full = bool((s["gate"] or {}).get("base_when_full", False))
    warm = checked_warm_start(s["warm_start"], cores, gate)
    n_feat = 2 * n_obs if gate[0] >= 0 else n_obs
    M = np.zeros((n_act, n_feat))
    from .train import eval_settings

    every = eval_settings(cfg)[3]
    spectra_train = [list(c.cfg.spectrum_choices or [None]) for c in cores]
    history, curve = [], []
    t0 = time.time()
    best, n_done, next_eval, it = -np.inf, 0, 0, 0
    train_means = []
    eval_kwargs = [{**kw, "episode_s": float(cfg.get("env", {}).get("episode_s", 10.0))}
                   if j == 0 else kw for j, kw in enumerate(variants)]

    def write_meta():
        write_policy_meta(out, cfg, steps, time.time() - t0, it, history, config_path)

    ref_validation = {}  # variant: each validation episode's least reference cost

    def episode_scores(j, kw, policy):
        ev = variant_eval(cfg, j)
        r = np.asarray(evaluate(policy, kw, *ev, per_episode=True))
        if not ref_names:
            return score(r, s["objective"])
        if j not in ref_validation:
            per_ref = [evaluate(ZeroPolicy(n_act), reference_kwargs(kw, name), *ev,
                                per_episode=True) for name in ref_names]
            ref_validation[j] = np.max(np.array(per_ref), axis=0)  # the least cost
        return np.array([ratio_score(x, ref, float(s["hinge"]))
                         for x, ref in zip(r, ref_validation[j], strict=True)])

    def validate():
        nonlocal best
        policy = LinearPolicy(M, stats.mean, stats.std, *gate)
        # every variant's validation episodes, each variant weighing the same, each
        # episode scored as the rollouts are (ars.objective)
        value = float(np.mean([np.mean(episode_scores(j, kw, policy))
                               for j, kw in enumerate(eval_kwargs)]))
        history.append((n_done, value))
        tr = float(np.mean(train_means)) if train_means else np.nan
        train_means.clear()
        curve.append((n_done, time.time() - t0, value, tr))
        write_learning_curve(curve, out, f"ARS, seed {seed}",
                             "reward_per_step" if s["objective"] == "reward"
                             else s["objective"])
        tag = ""
        if value > best:
            best = value
            policy.save(out / "best_model.zip")
            write_meta()  # the best policy is usable (benchmark, simulate) mid-run
            tag = "  (best)"
        print(f"[ARS] {n_done:9d} steps  {time.time() - t0:7.0f} s  iteration {it:4d}  "
              f"validation {s['objective']} {value:+.4f}{tag}", flush=True)

    def run_all(Ms, collect):
        """Each variant's rollouts of the policies Ms: mean reward per step of each."""
        nonlocal n_done
        returns = np.zeros(2 * n_dir)
        for core, refs, n, sp in zip(cores, ref_cores, n_steps, spectra_train, strict=True):
            for _ in range(int(s["rollouts_per_iteration"])):
                opts = _draw_options(rng, core, sp)
                r = rollout(core, Ms, stats, opts, n, s["termination_penalty"],
                            collect=collect, gate=gate)
                n_done += 2 * n_dir * n
                if refs:  # the same profile under each reference controller
                    best_ref = max(float(rollout(rc, np.zeros((1, n_act, rc.obs_dim)),
                                                 RunningStats(rc.obs_dim), opts, n,
                                                 s["termination_penalty"])[0])
                                   for rc in refs)
                    n_done += len(refs) * n
                    returns += ratio_score(r, best_ref, float(s["hinge"]))
                else:
                    returns += score(r, s["objective"])
        return returns / (len(cores) * int(s["rollouts_per_iteration"]))

    # the observation statistics start from rollouts of the unperturbed policy
    seen = []
    run_all(np.zeros((2 * n_dir, n_act, n_feat)), seen)
    stats.update(np.concatenate(seen))
    M = warm_start(warm, cores, n_steps, stats, gate, rng, M)
    validate()
    next_eval = n_done + every
    while n_done < steps:
        it += 1
        delta = rng.standard_normal((n_dir, n_act, n_feat))
        if base_when_full:  # the second law searched never: the base where the gate is on
            delta[:, :, n_feat // 2:] = 0.0
        Ms = np.concatenate([M + s["noise_std"] * delta, M - s["noise_std"] * delta])
        seen = []
        returns = run_all(Ms, seen)
        M = ars_update(M, delta, returns[:n_dir], returns[n_dir:], top, s["step_size"])
        # V2: the state statistics grow with every iteration's visits (M acts on the
        # normalised observation, so M's meaning drifts slowly, as in the paper)
        stats.update(np.concatenate(seen))
        train_means.append(float(returns.mean()))
        if n_done >= next_eval or n_done >= steps:
            next_eval += every
            validate()
    wall = time.time() - t0
    LinearPolicy(M, stats.mean, stats.std, *gate).save(out / "final_model.zip")
    write_meta()
    print(f"[ARS] done: {n_done} steps ({it} iterations) in {wall:.0f} s; best validation "
          f"{s['objective']} {best:+.4f}; saved {out / 'best_model.zip'}")
    return out / "best_model.zip"


def _draw_options(rng, core, spectra) -> dict:
    """One training profile, the same for every policy of the batch (common random
    numbers): a seed at or above 2**32 (never a validation or benchmark seed), a speed in
    the env's range, a spectrum among its choices, and where the env varies them a
    wheel-rail pair (``contact_choices``) and a curve radius (``curve_radius_range_m``)."""
    cfg = core.cfg
    lo, hi = cfg.speed_range_kmh or (core._speed_nominal * 3.6,) * 2
    opts = {"profile_seed": int(rng.integers(2**32, 2**62)),
            "speed_kmh": float(rng.uniform(lo, hi))}
    sp = spectra[int(rng.integers(len(spectra)))]
    if sp is not None:
        opts["spectrum"] = str(sp)
    if cfg.contact_choices is not None:
        opts["contact"] = int(rng.integers(len(cfg.contact_choices)))
    if cfg.curve_radius_range_m is not None:
        opts["curve_radius_m"] = float(rng.uniform(*cfg.curve_radius_range_m))
    return opts
