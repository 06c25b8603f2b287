"""What a Gymnasium user relies on without reading vtgym's docs: Gymnasium's own vector
wrappers on ``gym.make_vec`` as made (next-step autoreset, Gymnasium's default), while the
SB3 adapter keeps same-step; the horizon in ``env.spec.max_episode_steps`` and the control
step in ``env.unwrapped.dt``; a recorded video that runs in simulated time."""

from __future__ import annotations

import sys
import types

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers import vector as vw

from vtgym.envs import ENV_ID, ENV_IDS, SPATIAL_ENV_ID, ActiveSuspensionVectorEnv

DT = 0.002  # the default control step
HORIZON = 4  # steps of the short episodes below
SHORT = {"episode_s": HORIZON * DT}
N_ENVS = 4
N_STEPS = 11  # two episodes, each followed by its reset step (next-step), and one more


def _identity(obs):
    return obs


# Gymnasium 1.x's vector wrappers that apply to a Box observation and action: each, and
# what it does to the raw step (obs, reward) of an unwrapped twin (None: not compared)
WRAPPERS = {
    "NormalizeObservation": (vw.NormalizeObservation, None),
    "TransformObservation": (lambda e: vw.TransformObservation(e, lambda o: 2.0 * o),
                             lambda o, r: (2.0 * o, r)),
    "DtypeObservation": (lambda e: vw.DtypeObservation(e, np.float64),
                         lambda o, r: (o.astype(np.float64), r)),
    "RescaleObservation": (lambda e: vw.RescaleObservation(e, -1.0, 1.0),
                           lambda o, r: (o / 100.0, r)),  # the Box is +-100
    "FlattenObservation": (vw.FlattenObservation, lambda o, r: (o, r)),
    "RecordEpisodeStatistics": (vw.RecordEpisodeStatistics, lambda o, r: (o, r)),
    "NormalizeReward": (vw.NormalizeReward, None),
    "ClipReward": (lambda e: vw.ClipReward(e, -0.5, 0.5),
                   lambda o, r: (o, np.clip(r, -0.5, 0.5))),
    "TransformReward": (lambda e: vw.TransformReward(e, lambda r: 3.0 * r),
                        lambda o, r: (o, 3.0 * r)),
    "ClipAction": (vw.ClipAction, lambda o, r: (o, r)),  # actions in [-1, 1] below
    "DictInfoToList": (vw.DictInfoToList, lambda o, r: (o, r)),
}


def _actions(space_shape, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (N_STEPS,) + space_shape).astype(np.float32)


# Gymnasium's own Box arithmetic in DtypeObservation and RescaleObservation warns
@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:.*precision lowered by casting to float32")
@pytest.mark.parametrize("env_id", list(ENV_IDS))
@pytest.mark.parametrize("name", list(WRAPPERS))
def test_gymnasium_vector_wrappers_step_through_an_autoreset(env_id, name):
    """Each wrapper on ``gym.make_vec(id, num_envs=4)`` as made (it was a bare
    AssertionError: the native env defaulted to same-step): two episodes and their resets,
    the wrapped step the twin's transformed (same seed, same actions)."""
    make, transform = WRAPPERS[name]
    env = make(gym.make_vec(env_id, num_envs=N_ENVS, **SHORT))
    twin = gym.make_vec(env_id, num_envs=N_ENVS, **SHORT)
    assert twin.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = env.reset(seed=5)
    raw, _ = twin.reset(seed=5)
    actions = _actions(twin.action_space.shape)
    truncations, raw_rewards, infos = [], [], []
    for a in actions:
        obs, reward, term, trunc, info = env.step(a)
        raw, raw_reward, raw_term, raw_trunc, _ = twin.step(a)
        assert np.array_equal(term, raw_term) and np.array_equal(trunc, raw_trunc)
        assert obs.shape == (N_ENVS,) + env.single_observation_space.shape
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        if transform is not None:
            want_obs, want_reward = transform(raw, raw_reward)
            assert np.allclose(obs, want_obs, rtol=1e-6, atol=1e-6)
            assert np.allclose(reward, want_reward, rtol=1e-6, atol=1e-9)
        truncations.append(trunc.copy())
        raw_rewards.append(raw_reward)
        infos.append(info)
    # next-step: episodes of 4 steps, each followed by a reset step (reward 0, no flag)
    ended = [k for k, t in enumerate(truncations) if t.all()]
    assert ended == [HORIZON - 1, 2 * HORIZON]
    assert not np.any(truncations[HORIZON]) and np.all(raw_rewards[HORIZON] == 0.0)
    if name == "RecordEpisodeStatistics":
        for k, first in zip(ended, (0, HORIZON + 1), strict=True):
            ep = infos[k]["episode"]
            assert infos[k]["_episode"].all()
            assert np.array_equal(ep["l"], np.full(N_ENVS, HORIZON))
            assert np.allclose(ep["r"], np.sum(raw_rewards[first:k + 1], axis=0), rtol=1e-5)
    if name == "DictInfoToList":
        assert isinstance(infos[0], list) and len(infos[0]) == N_ENVS
    env.close()
    twin.close()


def test_the_native_vector_env_defaults_to_next_step_and_names_the_mode():
    venv = ActiveSuspensionVectorEnv(num_envs=2, **SHORT)
    assert venv.autoreset_mode == AutoresetMode.NEXT_STEP
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    same = ActiveSuspensionVectorEnv(num_envs=2, autoreset_mode="same_step", **SHORT)
    assert same.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert type(venv).metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP


def test_the_sb3_adapter_resets_in_the_step_that_ends_a_run():
    pytest.importorskip("stable_baselines3")
    from vtgym.envs.sb3 import SuspensionSB3VecEnv

    venv = SuspensionSB3VecEnv(num_envs=2, seed=0, **SHORT)
    assert venv.venv.autoreset_mode == AutoresetMode.SAME_STEP
    obs = venv.reset()
    a = np.zeros((2, 2), np.float32)
    for _ in range(HORIZON - 1):
        obs, rew, dones, infos = venv.step(a)
        assert not dones.any()
    obs, rew, dones, infos = venv.step(a)
    assert dones.all()
    for i in range(2):
        assert infos[i]["TimeLimit.truncated"] is True
        assert not np.array_equal(infos[i]["terminal_observation"], obs[i])
    assert venv.venv.core.steps.tolist() == [0, 0]  # reset within that step
    # the observation returned is the reset one: what a fresh reset with the next seed of
    # each run's generator gives is not known here, but the run's time is back at zero
    assert np.all(venv.venv.core.model.t == 0.0)
    with pytest.raises(ValueError, match="only 'same_step'"):
        SuspensionSB3VecEnv(num_envs=2, autoreset_mode="next_step", **SHORT)


def test_the_rllib_adapter_keeps_next_step():
    from vtgym.envs.rllib import env_creator

    venv = env_creator({"num_envs": 2, **SHORT})
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP


# ---------------------------------------------------------------------- horizon and dt
@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_the_spec_carries_the_env_s_own_horizon_and_the_env_its_dt(env_id):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == 5000  # 10 s at 2 ms
    assert env.unwrapped.dt == DT
    # gym.make adds no TimeLimit: the env truncates itself at episode_s, whatever it is
    assert not any(isinstance(w, gym.wrappers.TimeLimit) for w in _wrappers(env))
    assert gym.spec(env_id).max_episode_steps is None  # see vtgym.envs.suspension
    env = gym.make(env_id, episode_s=0.05, control_dt_s=0.005)
    assert env.spec.max_episode_steps == 10 and env.unwrapped.dt == 0.005
    assert env.unwrapped.metadata["render_fps"] == 200
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, np.float32)
    flags = [env.step(a)[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]  # truncated at exactly max_episode_steps


def test_an_env_made_again_from_its_spec_truncates_at_the_same_step():
    env = gym.make(ENV_ID, episode_s=0.02)  # 10 steps
    again = gym.make(env.spec)  # the spec's max_episode_steps: a TimeLimit of 10 steps
    assert again.spec.max_episode_steps == 10
    again.reset(seed=0)
    a = np.zeros(2, np.float32)
    flags = [again.step(a)[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]
    # a shorter TimeLimit asked for at make: the spec says so and the episode ends there
    short = gym.make(ENV_ID, max_episode_steps=3)
    assert short.spec.max_episode_steps == 3
    short.reset(seed=0)
    assert [short.step(a)[3] for _ in range(3)] == [False, False, True]


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_the_vector_env_s_spec_and_dt(env_id):
    venv = gym.make_vec(env_id, num_envs=2, episode_s=0.1, control_dt_s=0.005)
    assert venv.spec.max_episode_steps == 20 and venv.unwrapped.dt == 0.005
    assert venv.metadata["render_fps"] == 200
    # make_vec from a spec that holds a horizon passes it on: accepted where it agrees
    again = gym.make_vec(venv.spec, num_envs=2)
    assert again.spec.max_episode_steps == 20
    with pytest.raises(ValueError, match="max_episode_steps = 7.*20 steps; set the horizon "
                                         "with episode_s"):
        ActiveSuspensionVectorEnv(num_envs=2, max_episode_steps=7, episode_s=0.1,
                                  control_dt_s=0.005)


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


# ---------------------------------------------------------------------- video
@pytest.fixture
def fake_moviepy(monkeypatch):
    """A stand-in for moviepy (an optional dependency of RecordVideo): the clips
    RecordVideo would write, as (frames, fps)."""
    clips = []

    class ImageSequenceClip:
        def __init__(self, frames, fps):
            clips.append((list(frames), fps))

        def write_videofile(self, path, logger=None):
            pass

    names = ["moviepy", "moviepy.video", "moviepy.video.io",
             "moviepy.video.io.ImageSequenceClip"]
    for name in names:
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    sys.modules["moviepy.video.io.ImageSequenceClip"].ImageSequenceClip = ImageSequenceClip
    return clips


@pytest.mark.parametrize("control_dt_s", [0.002, 0.005])
def test_a_recorded_episode_lasts_its_simulated_time(fake_moviepy, tmp_path, control_dt_s):
    """Gymnasium's RecordVideo, one frame a step at the env's render_fps: the film lasts the
    episode (0.2 s; the reset's frame adds one step), with a new picture 25 times a
    simulated second (one a step was 500 drawings a simulated second at 2 ms)."""
    duration = 0.2
    env = gym.wrappers.RecordVideo(
        gym.make(ENV_ID, render_mode="rgb_array", episode_s=duration,
                 control_dt_s=control_dt_s),
        str(tmp_path / "videos"), episode_trigger=lambda ep: ep == 0)
    env.reset(seed=0)
    a = np.zeros(2, np.float32)
    done = False
    while not done:
        *_, term, trunc, _ = env.step(a)
        done = term or trunc
    env.close()
    (frames, fps), = fake_moviepy
    n_steps = round(duration / control_dt_s)
    assert fps == round(1.0 / control_dt_s) and len(frames) == n_steps + 1
    assert len(frames) / fps == pytest.approx(duration, abs=1.01 * control_dt_s)
    pictures = {id(f) for f in frames}  # a picture repeated until the next is drawn
    assert len(pictures) == round(duration * env.unwrapped.render_draw_hz) + 1
    assert all(f.ndim == 3 and f.shape[2] == 3 for f in frames)
    assert not np.array_equal(frames[0], frames[-1])  # the title's time, the traces


def test_a_recorded_vector_episode_lasts_its_simulated_time(fake_moviepy, tmp_path):
    duration = 0.1
    venv = vw.RecordVideo(gym.make_vec(ENV_ID, num_envs=2, render_mode="rgb_array",
                                       episode_s=duration),
                          str(tmp_path / "videos"), episode_trigger=lambda ep: ep == 0)
    venv.reset(seed=0)
    a = np.zeros((2, 2), np.float32)
    for _ in range(round(duration / DT)):
        venv.step(a)
    venv.close()
    (frames, fps), = fake_moviepy
    assert fps == 500
    assert len(frames) / fps == pytest.approx(duration, abs=1.01 * DT)


def test_the_spatial_env_renders_at_its_control_rate():
    env = gym.make(SPATIAL_ENV_ID, scenario="spatial_rigid", episode_s=0.1,
                   render_mode="rgb_array")
    assert env.unwrapped.metadata["render_fps"] == 500
    env.reset(seed=0)
    first = env.render()
    assert env.render() is first  # no simulated time has passed: the same picture
    for _ in range(20):  # 0.04 s: 1 / render_draw_hz
        env.step(env.action_space.sample())
    assert env.render() is not first
    env.close()
