"""Behaviour cloning of classical teachers, by DAgger, as ARS's warm start (``ars.warm_start``).

ARS starts its linear residual at zero: the policy starts as its base. Where the base is far
from the best classical controller of some of the cases it trains on (the lateral LQG with
the strokes among its sensors: 13 % better than ``lqg_lateral`` on tangent track, twice the
modal skyhook's a_w in the benchmark's curve, where it lets the car body onto the bump
stops), random search has a long way to go through a space of a few hundred gains. A
warm start fits the policy, before the search, to the command of a teacher in each
training variant, a classical controller of ``configs/agents/controllers.yaml`` (``null``:
the base itself, a zero residual):

    M = argmin sum_k |clip((u_teacher,k - u_base,k) / (s F_max), -1, 1) - M phi_k|^2
        + ridge |M|^2

with ``phi_k`` the policy's features at step k (the normalised observation, gated or
not: :class:`agents.ars.LinearPolicy`), ``u_base`` the base's command and ``s F_max`` the
residual's force range. DAgger (Ross, Gordon & Bagnell 2011): the first rollouts run the
teacher (its label as the action), each further one the policy fitted so far, and the fit
is redone on all the data gathered: the teacher labels the states the student itself
reaches, not only the teacher's own. Teachers run beside the rollouts as observers on the
same measurements the base gets (a teacher's filter or integrator state follows the run).
"""

from __future__ import annotations

import copy
import fnmatch

import numpy as np

from vtgym.arrays import controller_forces

__all__ = ["WARM_START_KEYS", "censored_least_squares", "check_warm_start", "clone_teachers"]

WARM_START_KEYS = ("teachers", "dagger_iterations", "rollouts", "ridge", "ignore_observations",
                   "gated_labels")
# what the fit leaves out by default: the command's own past (the applied force, the
# filter's actuator-force states). A teacher's command is smooth, so "repeat the last
# action" fits its labels well and acts badly: the student's last action is its own, not
# the teacher's (causal confusion, de Haan, Jayaraman & Levine 2019)
DEFAULT_IGNORED = ("last_action*", "base_estimate_force*", "base_command*")


def check_warm_start(ws, n_variants: int) -> dict | None:
    """``ars.warm_start`` checked: ``teachers`` (one controller name or null per env
    variant), ``dagger_iterations`` >= 1, ``rollouts`` per variant and iteration >= 1,
    ``ridge`` >= 0 (in units of the features' mean square). Clear errors naming the key."""
    if ws is None:
        return None
    if not isinstance(ws, dict) or set(ws) - set(WARM_START_KEYS) or "teachers" not in ws:
        raise ValueError(f"ars.warm_start = {ws!r} must be a mapping with teachers and "
                         f"optionally {', '.join(WARM_START_KEYS[1:])}")
    teachers = ws["teachers"]
    if not (isinstance(teachers, list) and len(teachers) == n_variants
            and all(t is None or isinstance(t, (str, dict)) for t in teachers)):
        raise ValueError(f"ars.warm_start.teachers = {teachers!r} must list one controller "
                         f"(a name, a spec mapping, or null: the base) per env variant "
                         f"({n_variants})")
    from .registry import load_controller_specs

    specs = load_controller_specs()
    unknown = [t for t in teachers if isinstance(t, str)
               and (t not in specs or specs[t].get("type") == "policy")]
    unknown += [t for t in teachers if isinstance(t, dict) and t.get("type") == "policy"]
    if unknown:
        raise ValueError(f"ars.warm_start.teachers {unknown}: not classical controllers of "
                         "configs/agents/controllers.yaml")
    out = {"teachers": teachers, "dagger_iterations": int(ws.get("dagger_iterations", 3)),
           "rollouts": int(ws.get("rollouts", 2)), "ridge": float(ws.get("ridge", 1e-3)),
           "ignore_observations": list(ws.get("ignore_observations", DEFAULT_IGNORED)),
           "gated_labels": bool(ws.get("gated_labels", False))}
    if not all(isinstance(p, str) for p in out["ignore_observations"]):
        raise ValueError(f"ars.warm_start.ignore_observations = {ws['ignore_observations']!r} "
                         "must be a list of observation names (fnmatch patterns)")
    for key in ("dagger_iterations", "rollouts"):
        if out[key] < 1 or out[key] != ws.get(key, out[key]):
            raise ValueError(f"ars.warm_start.{key} = {ws.get(key)} must be a whole number >= 1")
    if not (np.isfinite(out["ridge"]) and out["ridge"] >= 0):
        raise ValueError(f"ars.warm_start.ridge = {ws['ridge']} must be >= 0 and finite")
    return out


class _Teachers:
    """One teacher controller per run of a core, built for each run's speed as the base is
    (``vtgym.envs.core.design_speed_kmh``); ``None`` labels the base itself."""

    def __init__(self, core, name):
        self.core, self.name = core, name
        self._designs = {}
        self.controllers = [None] * core.n_envs

    def reset(self):
        if self.name is None:
            return
        from vtgym.envs.core import design_speed_kmh

        from .registry import load_controller_specs, make_controller

        spec = (load_controller_specs()[self.name] if isinstance(self.name, str)
                else self.name)
        label = self.name if isinstance(self.name, str) else "teacher"
        for b in range(self.core.n_envs):
            kmh = design_speed_kmh(3.6 * float(self.core.model.speed[b]))
            if kmh not in self._designs:
                sc = self.core.scenario.replace(speed_kmh=float(kmh))
                self._designs[kmh] = make_controller(label, spec, sc)
            ctl = self._designs[kmh]
            self.controllers[b] = c = copy.deepcopy(ctl)
            if hasattr(c, "reset"):
                c.reset()

    def command_sent(self) -> None:
        """After a step: each teacher with a filter (``command_sent``) learns the command
        the run actually sent (the student's), which its next prediction uses; a filter that
        predicted with its own unsent command would drift from the run's state."""
        if self.name is None:
            return
        core = self.core
        for b, c in enumerate(self.controllers):
            if hasattr(c, "command_sent"):
                forces = np.zeros(len(core.model.actuator_names))
                forces[np.asarray(core.active)] = core.last_action[b] * core.force_limit
                c.command_sent(forces)

    def targets(self, scale_N: float) -> np.ndarray:
        """The residual each run's teacher asks for, in action units (n_envs, n_act)."""
        core = self.core
        base = core.base_command  # N, the active actuators
        if self.name is None:
            return np.zeros_like(base)
        ms = core.measurements(range(core.n_envs))
        out = np.empty_like(base)
        for b in range(core.n_envs):
            m = dict(ms[b])
            u = controller_forces(self.controllers[b], self.controllers[b](m),
                                  core.model.actuator_names, m["t"])[core.active]
            out[b] = (u - base[b]) / scale_N
        return np.clip(out, -1.0, 1.0)


def clone_teachers(cores, n_steps, settings, stats, gate_features, rng,
                   gate_weight=None) -> np.ndarray:
    """The warm-start M (n_act, n_features) by DAgger (module doc). ``cores``: one
    :class:`vtgym.envs.core.SuspensionCore` per env variant; ``n_steps``: each variant's
    rollout length; ``stats``: the observation statistics (updated with each iteration's
    visits before its fit); ``gate_features(obs, gate_ms) -> (phi, gate_ms)``: the
    policy's features of one step of every run (the gate's window carried in gate_ms).
    ``settings["gated_labels"]``: each label times the policy's own gate weight
    ``gate_weight(gate_ms)`` (n_runs,) at that step, so that the teacher's law is taught
    as the gated part switches it on (base + w (teacher - base): with a saturating gate,
    the base where w = 0, the teacher where w = 1)."""
    n_act = cores[0].n_actuators
    names = cores[0].observation_names()
    used = np.array([not any(fnmatch.fnmatchcase(nm, p) for p in settings["ignore_observations"])
                     for nm in names])
    teachers = [_Teachers(c, t) for c, t in zip(cores, settings["teachers"], strict=True)]
    M = None
    rollouts = []  # (observations (steps, runs, n_obs), labels (steps, runs, n_act))
    for it in range(settings["dagger_iterations"]):
        fresh = []
        for core, teacher, n in zip(cores, teachers, n_steps, strict=True):
            scale = float(core.cfg.residual_scale) * float(core.force_limit)
            for _ in range(settings["rollouts"]):
                rngs = [np.random.default_rng(int(rng.integers(2**63)))
                        for _ in range(core.n_envs)]
                obs = core.reset_envs(range(core.n_envs), rngs=rngs)
                teacher.reset()
                gate_ms, seen, labels = None, [], []
                for _ in range(n):
                    phi, gate_ms = gate_features(obs, gate_ms)
                    y = teacher.targets(scale)
                    if settings["gated_labels"]:
                        y = y * np.asarray(gate_weight(gate_ms), float).reshape(-1, 1)
                    labels.append(y)
                    seen.append(obs.copy())
                    # the first iteration runs the teacher (its label acts), the others
                    # the policy fitted so far
                    a = y if M is None else np.clip(phi @ M.T, -1.0, 1.0)
                    obs, _, term, _, _ = core.step(a.astype(np.float32))
                    teacher.command_sent()
                    if np.any(term):
                        break
                fresh.append((np.stack(seen), np.stack(labels)))
        stats.update(np.concatenate([o.reshape(-1, o.shape[-1]) for o, _ in fresh]))
        rollouts += fresh
        phi, y = _design_matrix(rollouts, gate_features)
        keep = np.tile(used, phi.shape[1] // len(used))  # [x, g x]: both copies
        M = np.zeros((n_act, phi.shape[1]))
        M[:, keep] = censored_least_squares(phi[:, keep], y, settings["ridge"])
        rms = float(np.sqrt(np.mean((np.clip(phi @ M.T, -1.0, 1.0) - y) ** 2)))
        print(f"[ARS] warm start: DAgger iteration {it + 1} of "
              f"{settings['dagger_iterations']}: {len(y)} labelled steps, the policy's RMS "
              f"error {rms:.4f} against the labels' RMS {float(np.sqrt(np.mean(y**2))):.4f} "
              "(action units)", flush=True)
    return M


def censored_least_squares(phi, y, ridge: float, sweeps: int = 20) -> np.ndarray:
    """M minimising |clip(phi M^T, -1, 1) - y|^2 + ridge |M|^2 (ridge relative to the
    features' mean square), for labels clipped to [-1, 1]: a label at a bound says only
    "this far or further" (the teacher saturated its actuator), so a prediction beyond it
    on its side costs nothing. Solved by refitting with those labels replaced by the
    prediction (each sweep lowers the censored loss; plain least squares first)."""
    # no intercept: the policy has none (it acts on the observation less its running
    # mean), so the fit is of what the policy can do, a teacher's steady part included
    gram = phi.T @ phi
    lam = ridge * np.trace(gram) / gram.shape[0]
    chol = np.linalg.cholesky(gram + lam * np.eye(gram.shape[0]))

    def solve(target):
        return np.linalg.solve(chol.T, np.linalg.solve(chol, phi.T @ target)).T

    M = solve(y)
    at_bound = np.abs(y) >= 1.0 - 1e-12
    for _ in range(sweeps):
        pred = phi @ M.T
        beyond = at_bound & (pred * np.sign(y) > 1.0)
        if not beyond.any():
            break
        M = solve(np.where(beyond, pred, y))
    return M


def _design_matrix(rollouts, gate_features):
    """Every labelled step's features under the current statistics (each rollout's gate
    window from its start) and its label."""
    phi, y = [], []
    for obs, labels in rollouts:
        gate_ms = None
        for o, lab in zip(obs, labels, strict=True):
            f, gate_ms = gate_features(o, gate_ms)
            phi.append(f)
            y.append(lab)
    return np.concatenate(phi), np.concatenate(y)
