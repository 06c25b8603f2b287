"""A run whose state goes non-finite in an env: terminated with the same diagnosis
``vtgym.simulate`` raises with (issue 33), and the batch's other runs untouched by the
replay that found it."""

import numpy as np

from vtgym.envs import ActiveSuspensionEnv, ActiveSuspensionVectorEnv

SPATIAL = {"model": "spatial", "scenario": "spatial_rigid", "episode_s": 0.5}


def _kick(core, b):
    """The leading wheelset thrown sideways at 3 m/s (a state set mid-run, as a planner
    sets one): it leaves its contact table."""
    state = core.get_state(b)
    state["model.V"][core.model.dof_names.index("wheelset1_y")] = 3.0
    core.set_state(b, state)


def test_a_diverged_run_is_diagnosed_in_its_info_and_its_neighbour_is_left_alone():
    venv = ActiveSuspensionVectorEnv(num_envs=2, autoreset_mode="same_step", **SPATIAL)
    ref = ActiveSuspensionEnv(**SPATIAL)
    venv.reset(seed=[3, 4])
    ref.reset(seed=4)
    a = np.zeros((2,) + ref.action_space.shape, np.float32)
    for _ in range(20):  # past a window of the watch's copies
        venv.step(a)
        ref.step(a[1])
    _kick(venv.core, 0)
    info = None
    for _ in range(30):
        obs, _, term, _, info = venv.step(a)
        obs_ref, _, term_ref, _, _ = ref.step(a[1])
        # the neighbour's physics is bit-identical to a run alone, through the replay
        assert np.array_equal(obs[1], obs_ref) and not term[1] and not term_ref
        if term[0]:
            break
    assert term[0], "the kicked run should have diverged"
    final = info["final_info"]
    assert final["_divergence"].tolist() == [True, False]
    assert final["divergence_cause"][0] == "contact"
    msg = final["divergence"][0]
    assert "wheelset1_y" in msg and "left the contact table" in msg
    assert final["divergence"][1] == ""
    for _ in range(3):  # and it goes on the same after
        obs, _, term, _, _ = venv.step(a)
        obs_ref, _, _, _, _ = ref.step(a[1])
        assert np.array_equal(obs[1], obs_ref)


def test_the_single_env_names_what_diverged():
    env = ActiveSuspensionEnv(**SPATIAL)
    env.reset(seed=1)
    a = np.zeros(env.action_space.shape, np.float32)
    for _ in range(5):
        env.step(a)
    _kick(env.core, 0)
    for _ in range(30):
        _, _, term, _, info = env.step(a)
        if term:
            break
    assert term
    assert info["divergence_cause"] == "contact"
    assert info["divergence"].startswith("state became non-finite at t = ")
    env.reset(seed=2)
    _, _, term, _, info = env.step(a)
    assert not term and "divergence" not in info
