"""Train an RL suspension controller: ``python -m agents.train --config configs/agents/X.yaml``.

Stable-Baselines3 (SAC, PPO, TD3) on the native vector env through the SB3 adapter, fully
seeded (``--backend rllib``: Ray RLlib's PPO and SAC, ``agents/rllib_train.py``); prints
progress; evaluates the deterministic policy every ``eval.every_steps`` on validation seeds
(mean episode reward over fixed profiles and speeds), keeps the best model and periodic
checkpoints in ``out_dir``, and writes ``<out_dir>/best_model.zip`` with a same-named
``.yaml`` holding the env kwargs and the training config.

A run shorter than the off-policy algorithms' ``learning_starts`` (SAC, TD3: random
actions until then) would train nothing; it is refused before anything is built. If no
validation ran during training (fewer steps than ``eval.every_steps``), the final model is
validated at the end, so ``best_model`` always carries a validation score.

``normalize_reward: true`` divides the rewards the learner sees by a running standard
deviation of the discounted return (SB3 ``VecNormalize``, observations untouched);
validation always scores the raw reward.

Learning curves: ``<out_dir>/learning_curve.csv`` (steps, wall time, the validation reward
per step, the mean training-episode reward per step over the episodes finished since the
last validation) and ``learning_curve.png``, written at every validation.
"""

from __future__ import annotations

import argparse
import inspect
import json
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from vtgym.config import load_yaml

ALGOS = ("SAC", "PPO", "TD3", "ARS")  # ARS: agents/ars.py (linear policy, random search)


def _make_vec_env(num_envs: int, seed: int, **env_kwargs):
    """The training env (SB3 VecEnv over the native batch); a seam for tests."""
    from vtgym.envs.sb3 import VerticalSuspensionSB3VecEnv

    return VerticalSuspensionSB3VecEnv(num_envs=num_envs, seed=seed, **env_kwargs)


def _make_eval_env(**env_kwargs):
    """The single validation env; a seam for tests."""
    from vtgym.envs import VerticalActiveSuspensionEnv

    return VerticalActiveSuspensionEnv(**env_kwargs)


def learning_starts(algo: str, algo_kwargs: dict) -> int:
    """Steps of random actions before an off-policy algorithm learns (0 for PPO): the
    config's ``algo_kwargs.learning_starts`` or the algorithm's own default."""
    if "learning_starts" in algo_kwargs:
        return int(algo_kwargs["learning_starts"])
    if algo == "ARS":
        return 0
    import stable_baselines3 as sb3

    param = inspect.signature(getattr(sb3, algo).__init__).parameters.get("learning_starts")
    return 0 if param is None or param.default is inspect.Parameter.empty else int(
        param.default)


def check_training_length(algo: str, steps: int, algo_kwargs: dict) -> None:
    """Refuse a run that would train nothing: ``steps`` <= ``learning_starts``."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}; allowed: {', '.join(ALGOS)}")
    if steps <= 0:
        raise ValueError(f"total timesteps = {steps} must be > 0")
    ls = learning_starts(algo, algo_kwargs)
    if steps <= ls:
        raise ValueError(
            f"total timesteps = {steps} is not more than learning_starts = {ls}: {algo} "
            f"acts randomly for its first {ls} steps (all envs together), so nothing would be "
            f"trained; give more steps (--timesteps / total_timesteps) or lower "
            f"algo_kwargs.learning_starts")


def eval_settings(cfg: dict) -> tuple:
    """(seeds, speeds km/h, spectra or None, every_steps) of a config's ``eval`` section."""
    ev = cfg.get("eval", {})
    seeds = ev.get("seeds", [900001])
    return (seeds, ev.get("speed_kmh", [300.0] * len(seeds)), ev.get("spectrum"),
            int(ev.get("every_steps", 50000)))


def evaluate(model, env_kwargs: dict, seeds, speeds, spectra=None, contacts=None,
             per_episode=False):
    """Mean per-step reward of the deterministic policy over (seed, speed[, spectrum[,
    contact]]) episodes (``spectra``: each episode's irregularity spectrum, ``contacts``
    its wheel-rail pair, an index into the env's ``contact_choices``; None: the env's
    draw); ``per_episode``: each episode's mean reward per step instead (a list)."""
    env = _make_eval_env(**{k: v for k, v in env_kwargs.items() if k != "speed_range_kmh"},
                         speed_kmh=max(speeds))
    rewards = []
    spectra = [None] * len(seeds) if spectra is None else list(spectra)
    if len(spectra) != len(seeds):
        raise ValueError(f"eval.spectrum has {len(spectra)} entries for {len(seeds)} seeds")
    contacts = [None] * len(seeds) if contacts is None else list(contacts)
    if len(contacts) != len(seeds):
        raise ValueError(f"eval.contact has {len(contacts)} entries for {len(seeds)} seeds")
    for seed, v, spectrum, contact in zip(seeds, speeds, spectra, contacts, strict=True):
        options = {"speed_kmh": float(v)}
        if spectrum is not None:
            options["spectrum"] = str(spectrum)
        if contact is not None:
            options["contact"] = int(contact)
        obs, _ = env.reset(seed=int(seed), options=options)
        if hasattr(model, "reset_episode"):  # a stateful policy (a gated ARS policy's window)
            model.reset_episode()
        done = False
        total, n = 0.0, 0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            total += r
            n += 1
            done = term or trunc
        rewards.append(total / n)
    return [float(r) for r in rewards] if per_episode else float(np.mean(rewards))


def init_policy(model, algo: str, init: dict) -> None:
    """``policy_init``: ``zero_mean`` starts the actor at a zero action (a residual policy
    then starts as its base controller), ``initial_std`` (SAC) its exploration's standard
    deviation (before the tanh squashing, i.e. about the action's for small actions)."""
    import torch

    unknown = set(init) - {"zero_mean", "initial_std"}
    if unknown:
        raise ValueError(f"policy_init: unknown key(s) {sorted(unknown)}; allowed: zero_mean, "
                         f"initial_std")
    if algo not in ("SAC", "TD3"):
        if init:
            raise ValueError(f"policy_init applies to SAC and TD3, not {algo}")
        return  # PPO's policy has no separate actor
    actor = model.actor
    with torch.no_grad():
        if algo == "SAC":
            if init.get("zero_mean"):
                actor.mu.weight.zero_()
                actor.mu.bias.zero_()
            if init.get("initial_std") is not None:
                std = float(init["initial_std"])
                if not std > 0:
                    raise ValueError(f"policy_init.initial_std = {std} must be > 0")
                actor.log_std.weight.zero_()
                actor.log_std.bias.fill_(float(np.log(std)))
        elif algo == "TD3":
            if init.get("initial_std") is not None:
                raise ValueError("policy_init.initial_std is SAC's; TD3 explores with "
                                 "action_noise_std")
            if init.get("zero_mean"):
                last = [m for m in actor.mu if isinstance(m, torch.nn.Linear)][-1]
                last.weight.zero_()
                last.bias.zero_()
                model.actor_target.load_state_dict(actor.state_dict())


def write_learning_curve(rows, out: Path, title: str = "",
                         score: str = "reward_per_step") -> None:
    """``learning_curve.csv`` and ``learning_curve.png`` in ``out`` from
    (steps, wall_s, validation score, training score) rows; ``score`` names what they are
    (the mean reward per step, or ARS's ``log_cost`` objective)."""
    import csv

    with open(out / "learning_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["steps", "wall_s", f"validation_{score}", f"training_{score}"])
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    a = np.array(rows, float).reshape(-1, 4)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(a[:, 0], a[:, 2], "o-", label="validation (deterministic, fixed seeds)")
    ax.plot(a[:, 0], a[:, 3], "s--", label="training episodes (stochastic)")
    ax.set_xlabel("env steps")
    ax.set_ylabel(score.replace("_", " "))
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=110)
    plt.close(fig)


BACKENDS = ("sb3", "rllib")


def backend_of(cfg: dict, backend: str | None = None) -> str:
    """The training backend: the command line's, else the config's ``backend``, else sb3
    (ARS is vtgym's own, on the sb3 path)."""
    b = str(backend or cfg.get("backend", "sb3")).lower()
    if b not in BACKENDS:
        raise ValueError(f"backend = {b!r}; allowed: {', '.join(BACKENDS)}")
    return b


def check_config(cfg: dict, steps: int, backend: str) -> None:
    """Refuse a config's algorithm and length for its backend before anything is built."""
    algo = str(cfg["algo"]).upper()
    if backend == "rllib":
        from .rllib_train import check_rllib_settings

        check_rllib_settings(algo, dict(cfg.get("rllib") or {}))
        if steps < 1:
            raise ValueError(f"total timesteps = {steps} must be >= 1")
    else:
        check_training_length(algo, steps, cfg.get("algo_kwargs", {}))


def train(config: dict, total_timesteps: int | None = None, out_dir: str | None = None,
          config_path: str | None = None, backend: str | None = None,
          address: str | None = None):
    cfg = dict(config)
    algo = str(cfg["algo"]).upper()
    steps = int(total_timesteps if total_timesteps is not None else cfg["total_timesteps"])
    backend = backend_of(cfg, backend)
    check_config(cfg, steps, backend)
    out = Path(out_dir or cfg.get("out_dir", "runs/" + algo.lower()))
    out.mkdir(parents=True, exist_ok=True)
    if backend == "rllib":
        from .rllib_train import train_rllib

        return train_rllib(cfg, steps, out, config_path, evaluate, write_learning_curve,
                           address=address)
    if address is not None:
        raise ValueError("--address needs --backend rllib (Ray)")
    if algo == "ARS":
        from .ars import train_ars

        return train_ars(cfg, steps, out, config_path, evaluate, write_learning_curve)
    return train_sb3(cfg, steps, out, config_path, steps_given=total_timesteps is not None)


def train_sb3(cfg: dict, steps: int, out: Path, config_path: str | None,
              steps_given: bool = False) -> Path:
    """An SB3 algorithm (``cfg["algo"]``) on the config's vector env, validated every
    ``eval.every_steps`` (the best policy kept, the learning curve written as it goes)."""
    algo = str(cfg["algo"]).upper()
    seed = int(cfg.get("seed", 0))
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    env_kwargs = dict(cfg.get("env", {}))
    torch.manual_seed(seed)
    # one thread by default: the env batch is small, and extra threads only contend
    torch.set_num_threads(int(cfg.get("torch_threads", 1)))
    venv = _make_vec_env(int(cfg.get("n_envs", 4)), seed, **env_kwargs)
    if cfg.get("normalize_reward"):
        # the learner sees rewards divided by a running std of the discounted return (the
        # policy's inputs are unchanged, so the stored policy needs no statistics)
        from stable_baselines3.common.vec_env import VecNormalize

        gamma = float(cfg.get("algo_kwargs", {}).get("gamma", 0.99))
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma)
    seeds, speeds, spectra, every = eval_settings(cfg)
    ckpt = int(cfg.get("checkpoint_every_steps", 10**9))

    class Progress(BaseCallback):
        def __init__(self):
            super().__init__()
            self.best = -np.inf
            self.t0 = time.time()
            self.next_eval = every
            self.next_ckpt = ckpt
            self.history = []
            self.curve = []  # (steps, wall_s, validation, training episodes' reward/step)
            self._ret = None
            self._len = None
            self._episodes = []

        def _track_episodes(self):
            r = np.asarray(self.locals["rewards"], float)
            d = np.asarray(self.locals["dones"], bool)
            if self._ret is None:
                self._ret, self._len = np.zeros_like(r), np.zeros_like(r)
            self._ret += r
            self._len += 1
            for i in np.nonzero(d)[0]:
                self._episodes.append(self._ret[i] / self._len[i])
                self._ret[i] = self._len[i] = 0.0

        def _on_step(self) -> bool:
            n = self.num_timesteps
            self._track_episodes()
            if n >= self.next_eval:
                self.next_eval += every
                score = evaluate(self.model, env_kwargs, seeds, speeds, spectra)
                self.history.append((n, score))
                train_mean = float(np.mean(self._episodes)) if self._episodes else np.nan
                self._episodes = []
                self.curve.append((n, time.time() - self.t0, score, train_mean))
                write_learning_curve(self.curve, out, f"{algo}, seed {seed}")
                tag = ""
                if score > self.best:
                    self.best = score
                    self.model.save(out / "best_model")
                    tag = "  (best)"
                print(f"[{algo}] {n:9d} steps  {time.time() - self.t0:7.0f} s  "
                      f"validation reward/step {score:+.4f}{tag}", flush=True)
            if n >= self.next_ckpt:
                self.next_ckpt += ckpt
                self.model.save(out / f"checkpoint_{n}")
            return True

    algo_kwargs = dict(cfg.get("algo_kwargs", {}))
    if cfg.get("action_noise_std") is not None:  # TD3: Gaussian exploration, scaled
        from stable_baselines3.common.noise import NormalActionNoise

        n_act = venv.action_space.shape[0]
        algo_kwargs["action_noise"] = NormalActionNoise(
            np.zeros(n_act), float(cfg["action_noise_std"]) * np.ones(n_act))
    model = getattr(sb3, algo)("MlpPolicy", venv, seed=seed, device="cpu", verbose=0,
                               **algo_kwargs)
    init_policy(model, algo, cfg.get("policy_init") or {})
    cb = Progress()
    t0 = time.time()
    model.learn(total_timesteps=steps, callback=cb)
    wall = time.time() - t0
    model.save(out / "final_model")
    if not cb.history:  # no validation ran during training: validate the final model
        score = evaluate(model, env_kwargs, seeds, speeds, spectra)
        cb.history.append((int(model.num_timesteps), score))
        cb.curve.append((int(model.num_timesteps), time.time() - cb.t0, score,
                         float(np.mean(cb._episodes)) if cb._episodes else np.nan))
        write_learning_curve(cb.curve, out, f"{algo}, seed {seed}")
        cb.best = score
        model.save(out / "best_model")
        print(f"[{algo}] {model.num_timesteps:9d} steps  (final model) validation "
              f"reward/step {score:+.4f}", flush=True)
    elif not (out / "best_model.zip").exists():
        model.save(out / "best_model")
    meta = {"algo": algo, "seed": seed, "total_timesteps": steps, "wall_time_s": wall,
            "env": env_kwargs, "training_config": cfg, "validation": cb.history,
            "command": f"python -m agents.train --config {config_path or '<config.yaml>'} "
                       f"--seed {seed}" + (f" --timesteps {steps}" if steps_given else "")}
    (out / "best_model.yaml").write_text(yaml.safe_dump(json.loads(json.dumps(meta))))
    print(f"[{algo}] done: {steps} steps in {wall:.0f} s; best validation reward/step "
          f"{cb.best:+.4f}; saved {out / 'best_model.zip'}")
    return out / "best_model.zip"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", required=True)
    ap.add_argument("--timesteps", type=int, help="override total_timesteps")
    ap.add_argument("--out", help="override out_dir")
    ap.add_argument("--seed", type=int, help="override seed")
    ap.add_argument("--backend", choices=BACKENDS,
                    help="sb3 (Stable-Baselines3 and ARS, default) or rllib (Ray RLlib, "
                         "the ray extra); default: the config's 'backend' key")
    ap.add_argument("--address", metavar="ray://HOST:PORT",
                    help="the Ray cluster to run on (backend rllib; default: a local Ray "
                         "on this machine's cores)")
    args = ap.parse_args(argv)
    try:
        cfg = load_yaml(Path(args.config).read_text())
    except OSError as exc:
        print(f"{ap.prog}: error: --config {args.config}: {exc}", file=sys.stderr)
        return 2
    if args.seed is not None:
        cfg["seed"] = args.seed
    try:
        backend = backend_of(cfg, args.backend)
        steps = int(args.timesteps if args.timesteps is not None else cfg["total_timesteps"])
        check_config(cfg, steps, backend)
        if args.address is not None and backend != "rllib":
            raise ValueError("--address needs --backend rllib (Ray)")
    except (KeyError, ValueError, AttributeError) as exc:
        where = "--timesteps" if args.timesteps is not None else f"--config {args.config}"
        print(f"{ap.prog}: error: {where}: {exc}", file=sys.stderr)
        return 2
    if backend == "rllib":
        try:
            import ray  # noqa: F401
        except ImportError:
            print(f"{ap.prog}: error: --backend rllib needs Ray: pip install -e '.[ray]'",
                  file=sys.stderr)
            return 2
    train(cfg, args.timesteps, args.out, config_path=args.config, backend=backend,
          address=args.address)
    return 0


if __name__ == "__main__":
    sys.exit(main())
