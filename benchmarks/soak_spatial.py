"""Soak of the spatial vector env: a long bounded run under hard conditions, for crashes,
non-finite values and memory growth.

Two native vector envs of ``vtgym/SpatialActiveSuspension-v0`` (``ActiveSuspensionVectorEnv``),
one per autoreset mode (``same_step``, ``next_step``), each of ``--envs`` runs on the
``curve`` scenario (clothoid transitions, cant) with, drawn at every reset: the curve
radius, the speed, the vehicle (masses, inertias, stiffnesses, dampings over +-20 %) and
the wheel-rail pair (the default LMA/60N; S1002 at a tight gauge, high conicity; XP55; a
steep 1:4 cone). Actions alternate in blocks of ``--block`` steps between bang-bang
(every actuator at +-1, each switching at random moments) and uniform random, and between
the two envs; episodes are short (``--episode-s``) so that the runs reset (and redraw)
often. Every step's observations and rewards are checked for non-finite values; the
resident memory (``VmRSS`` of /proc/self/status) is sampled every block, after a warm-up
block per env that compiles and allocates what stays.

Run: ``python benchmarks/soak_spatial.py [--steps 100000] [--envs 8]`` (``--steps``: vector
steps, all envs and both modes together; each advances ``--envs`` runs). It prints its
figures: steps, env-steps/s, episodes ended, non-finite counts, RSS at the start (after the
warm-up), at the end and the maximum. Exit status 1 if any value was non-finite.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

# the wheel-rail pairs drawn per run: the default pair, a high-conicity one (S1002 at a
# tight gauge: the spatial benchmark's high_conicity case), another profile, a steep cone
CONTACT_CHOICES = (
    {},
    {"wheel_profile": "S1002", "back_to_back_m": 1.360, "track_gauge_m": 1.430},
    {"wheel_profile": "XP55"},
    {"wheel_profile": "cone:0.25"},
)
# vehicle parameters drawn per run, each over +-20 % of hs_passenger's
VEHICLE_SPREAD = 0.2
VEHICLE_PARAMETERS = ("carbody_mass_kg", "bogie_mass_kg", "primary_stiffness_N_per_m",
                      "secondary_damping_Ns_per_m", "primary_lateral_stiffness_N_per_m",
                      "secondary_lateral_damping_Ns_per_m", "yaw_damper_damping_Ns_per_m",
                      "anti_roll_stiffness_Nm_per_rad")


def rss_mib() -> float:
    """This process's resident set now (VmRSS), MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def vehicle_ranges(track: str) -> dict:
    from vtgym.config import load_scenario

    sc = load_scenario("curve", overrides={"model": "spatial", "track": track})
    out = {}
    for name in VEHICLE_PARAMETERS:
        section = sc.vehicle.spatial if hasattr(sc.vehicle.spatial, name) else sc.vehicle
        value = float(getattr(section, name))
        out[name] = ((1 - VEHICLE_SPREAD) * value, (1 + VEHICLE_SPREAD) * value)
    return out


def make_env(mode: str, n_envs: int, track: str, episode_s: float):
    from vtgym.envs import ActiveSuspensionVectorEnv

    return ActiveSuspensionVectorEnv(
        num_envs=n_envs, autoreset_mode=mode, model="spatial", scenario="curve", track=track,
        speed_range_kmh=(200.0, 350.0), curve_radius_range_m=(4000.0, 10000.0),
        vehicle_ranges=vehicle_ranges(track), contact_choices=CONTACT_CHOICES,
        control_dt_s=0.005, episode_s=episode_s, velocity_estimates=True)


class BangBang:
    """Every actuator at +-1, each flipping with probability ``p_switch`` per step."""

    def __init__(self, shape, rng, p_switch: float = 0.05):
        self.rng, self.p = rng, p_switch
        self.a = rng.choice([-1.0, 1.0], size=shape).astype(np.float32)

    def __call__(self):
        flip = self.rng.random(self.a.shape) < self.p
        self.a[flip] *= -1.0
        return self.a


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=100_000,
                    help="vector steps in all (both modes), each of --envs runs")
    ap.add_argument("--envs", type=int, default=8, help="runs per vector env")
    ap.add_argument("--block", type=int, default=1000,
                    help="steps per block (one env, one kind of action; RSS sampled after)")
    ap.add_argument("--episode-s", type=float, default=2.0, help="episode length, s")
    ap.add_argument("--track", default="rigid",
                    help="track preset: rigid (35 DOF) or ballasted (the elastic track)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.steps < 2 * args.block or args.block < 1 or args.envs < 1:
        ap.error("--steps must be at least two blocks (a warm-up per env), --block and "
                 "--envs >= 1")
    print(f"soak: {args.envs} envs, {args.steps} vector steps, blocks of {args.block}, "
          f"curve scenario on {args.track} track, episodes {args.episode_s:g} s, "
          f"{len(CONTACT_CHOICES)} wheel-rail pairs, {len(VEHICLE_PARAMETERS)} vehicle "
          f"parameters +-{VEHICLE_SPREAD:.0%}", flush=True)
    rng = np.random.default_rng(args.seed)
    t_build = time.perf_counter()
    envs = {mode: make_env(mode, args.envs, args.track, args.episode_s)
            for mode in ("same_step", "next_step")}
    for k, env in enumerate(envs.values()):
        env.reset(seed=args.seed + 1000 * k)
    print(f"soak: envs built and reset in {time.perf_counter() - t_build:.1f} s "
          f"(RSS {rss_mib():.0f} MiB)", flush=True)
    first = next(iter(envs.values()))
    n_act = first.single_action_space.shape[0]
    names = first.observation_names
    bound = np.asarray(first.single_observation_space.high, float)
    # steps at which each observation component sat at its box's bound (clipped)
    at_bound = np.zeros(len(names), dtype=np.int64)
    bang = {m: BangBang((args.envs, n_act), rng) for m in envs}
    stats = {m: {"steps": 0, "ended": 0, "terminated": 0, "nonfinite_obs": 0,
                 "nonfinite_reward": 0, "reward_min": np.inf, "reward_max": -np.inf,
                 "obs_absmax": 0.0} for m in envs}
    n_blocks = args.steps // args.block
    modes = list(envs)
    samples = []  # (steps so far, RSS MiB) after each block past the warm-up
    t0 = time.perf_counter()
    t_warm = None
    done_steps = 0
    for b in range(n_blocks):
        mode = modes[b % 2]
        kind = "bang-bang" if (b // 2) % 2 == 0 else "random"
        env, s = envs[mode], stats[mode]
        for _ in range(args.block):
            a = (bang[mode]() if kind == "bang-bang"
                 else rng.uniform(-1.0, 1.0, (args.envs, n_act)).astype(np.float32))
            obs, reward, term, trunc, _ = env.step(a)
            s["steps"] += 1
            finite_obs = np.isfinite(obs)
            if not finite_obs.all():
                s["nonfinite_obs"] += int((~finite_obs).sum())
            finite_r = np.isfinite(reward)
            if not finite_r.all():
                s["nonfinite_reward"] += int((~finite_r).sum())
            s["ended"] += int(np.count_nonzero(term | trunc))
            s["terminated"] += int(np.count_nonzero(term))
            r = reward[finite_r]
            if r.size:
                s["reward_min"] = min(s["reward_min"], float(r.min()))
                s["reward_max"] = max(s["reward_max"], float(r.max()))
            o = np.abs(obs[finite_obs])
            if o.size:
                s["obs_absmax"] = max(s["obs_absmax"], float(o.max()))
            at_bound += np.count_nonzero(np.abs(obs) >= bound, axis=0)
        done_steps += args.block
        if b == 1:  # each env has run a block: compiled, its buffers allocated
            t_warm = time.perf_counter()
            warm_steps = done_steps
        if b >= 1:
            samples.append((done_steps, rss_mib()))
        if b % max(n_blocks // 20, 1) == 0 or b == n_blocks - 1:
            el = time.perf_counter() - t0
            print(f"soak: {done_steps}/{n_blocks * args.block} steps, {el:.0f} s, RSS "
                  f"{rss_mib():.0f} MiB, non-finite "
                  f"{sum(x['nonfinite_obs'] + x['nonfinite_reward'] for x in stats.values())}",
                  flush=True)
    wall = time.perf_counter() - t0
    rss = np.array([r for _, r in samples])
    steps_after_warm = done_steps - warm_steps
    rate = (steps_after_warm * args.envs / (time.perf_counter() - t_warm)
            if steps_after_warm else float("nan"))
    print(f"\nsoak figures ({done_steps} vector steps x {args.envs} envs = "
          f"{done_steps * args.envs} env-steps, {done_steps * 0.005:g} s simulated per run)")
    print(f"  wall time            {wall:.0f} s ({rate:.0f} env-steps/s after the warm-up)")
    for mode, s in stats.items():
        print(f"  {mode:<10} steps {s['steps']:>7}  episodes ended {s['ended']:>5} "
              f"(terminated {s['terminated']})  non-finite obs {s['nonfinite_obs']} / "
              f"reward {s['nonfinite_reward']}  reward [{s['reward_min']:.3g}, "
              f"{s['reward_max']:.3g}]  max |obs| {s['obs_absmax']:.3g}")
    # the growth over the second half against the first: a leak grows steadily
    half = len(rss) // 2
    print(f"  RSS after warm-up    start {rss[0]:.1f} MiB  end {rss[-1]:.1f} MiB  max "
          f"{rss.max():.1f} MiB  (min {rss.min():.1f}; mean of the first half "
          f"{rss[:half].mean() if half else rss[0]:.1f}, of the second "
          f"{rss[half:].mean():.1f}; {len(rss)} samples)")
    clipped = [(names[i], int(at_bound[i])) for i in np.argsort(-at_bound) if at_bound[i]]
    print(f"  observations at their bound (+-{bound.max():g}, clipped): "
          + (", ".join(f"{n} {c} times" for n, c in clipped[:8]) or "none")
          + (f" and {len(clipped) - 8} more" if len(clipped) > 8 else ""))
    nonfinite = sum(s["nonfinite_obs"] + s["nonfinite_reward"] for s in stats.values())
    print(f"  non-finite values    {nonfinite}")
    return 1 if nonfinite else 0


if __name__ == "__main__":
    sys.exit(main())
