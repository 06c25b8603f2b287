"""No observation component is a clock or an unbounded quantity: every scenario preset,
60 s of random actions on both env ids with the privileged state, nothing at the Box's
bound and nothing drifting. (A wheelset's spin angle was observed: it fell ~0.027 a step
and sat at the bound, -100, from 7.3 s on.)"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

import vtgym
from vtgym.config import ConfigError
from vtgym.envs import ENV_IDS

EPISODE_S = 60.0
# The drift test looks at the run's second half: by 30 s every preset's own event is
# behind it (the curve preset's curve, 2230 m from 50 m on, ends at 26.8 s at 300 km/h;
# the defects and the transition zone lie in the first 100 m). A first-10-s against
# last-10-s comparison of |obs| would flag physics instead of clocks: on the hunting
# preset (480 km/h, high conicity) the wheelsets' vertical rates grow 70-370x as hunting
# sets in, then stay bounded.
SETTLED_S = 30.0
# the fitted linear change of a component over the settled 30 s, in the observation's
# units (scaled to order one): at most 0.13 in every preset here (the secondary strokes,
# moved by the random forces); a clock moves by its slope x 30 s (the spin angle: ~400)
MAX_DRIFT = 0.5
# no component near the Box's bound (+-100: the clip that hid the spin angle); at most
# 10.2 here (a wheelset's spin-rate perturbation while hunting at 480 km/h)
MAX_ABS = 50.0

PRESETS = vtgym.list_presets("scenarios")


def _cases():
    for env_id in ENV_IDS:
        for preset in PRESETS:
            yield pytest.param(env_id, preset,
                               id=f"{env_id.split('/')[1].split('Active')[0]}-{preset}")


def _make(env_id, preset, **kwargs):
    """The env on ``preset``, or None where the env refuses the preset for its model (the
    curve preset on the vertical model: no track alignment)."""
    try:
        return gym.make(env_id, scenario=preset, **kwargs).unwrapped
    except ConfigError as exc:
        assert "model" in str(exc), exc  # a refusal must name the model to choose
        return None


def _rollout(env, n_steps, seed=0):
    obs, _ = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(
        -1.0, 1.0, (n_steps,) + env.action_space.shape).astype(np.float32)
    out = np.empty((n_steps + 1, obs.size), np.float32)
    out[0] = obs
    for k in range(n_steps):
        obs, _, term, trunc, _ = env.step(actions[k])
        out[k + 1] = obs
        assert not term, f"terminated at step {k}"
        assert not trunc or k == n_steps - 1
    return out


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_the_privileged_observation_begins_with_the_plain_one(env_id):
    """The plain observation is the privileged one's first components, bit for bit (same
    seed, same actions): the long test below runs the privileged env alone."""
    plain = gym.make(env_id, episode_s=0.2).unwrapped
    privileged = gym.make(env_id, episode_s=0.2, privileged_obs=True).unwrapped
    a, b = _rollout(plain, 100), _rollout(privileged, 100)
    assert np.array_equal(a, b[:, :a.shape[1]])
    assert privileged.observation_names[:a.shape[1]] == plain.observation_names
    # no spin angle (it grows with the rolling), its rate kept
    names = privileged.observation_names
    assert not any(n.endswith("_spin_disp") for n in names)
    if env_id == "vtgym/SpatialActiveSuspension-v0":
        assert [n for n in names if n.endswith("_spin_vel")] == [
            f"wheelset{i}_spin_vel" for i in range(1, 5)]


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "preset"), list(_cases()))
def test_no_observation_is_a_clock_or_unbounded(env_id, preset):
    """60 s of uniform random actions, the privileged state observed (the plain
    observation is its prefix): every component finite, far from the bound, and without
    a linear trend over the settled half."""
    env = _make(env_id, preset, privileged_obs=True, episode_s=EPISODE_S)
    if env is None:
        return
    t0 = time.perf_counter()
    obs = _rollout(env, env.unwrapped.core.episode_steps)
    names = env.observation_names
    assert np.all(np.isfinite(obs))
    peak = np.abs(obs).max(axis=0)
    high = {names[i]: float(peak[i]) for i in np.nonzero(peak >= MAX_ABS)[0]}
    assert not high, f"components near the bound {env.observation_space.high[0]}: {high}"
    settled = obs[int(round(SETTLED_S / env.dt)):].astype(np.float64)
    t = np.arange(len(settled)) * env.dt
    tc = t - t.mean()
    slope = tc @ (settled - settled.mean(axis=0)) / (tc @ tc)
    drift = np.abs(slope) * (t[-1] - t[0])
    drifting = {names[i]: float(drift[i]) for i in np.nonzero(drift > MAX_DRIFT)[0]}
    assert not drifting, f"components with a trend over {SETTLED_S:g}-{EPISODE_S:g} s: " \
                         f"{drifting}"
    print(f"{env_id} {preset}: {len(obs) - 1} steps in {time.perf_counter() - t0:.1f} s, "
          f"max |obs| {peak.max():.3g}, max drift {drift.max():.3g}")
