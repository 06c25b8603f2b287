"""The env's choice between its serial and parallel control step (vtgym.runtime.ParallelChoice)."""

import numpy as np
import pytest

from vtgym import runtime
from vtgym.runtime import ParallelChoice


def _drive(choice, cost, n):
    """n calls with cost(parallel) seconds each; (time spent, time in trials of the slower)."""
    spent = trials = 0.0
    for _ in range(n):
        parallel = choice.choose()
        s = cost(parallel)
        spent += s
        if s > min(cost(True), cost(False)):
            trials += s
        choice.record(parallel, s)
    return spent, trials


@pytest.mark.parametrize("serial_s, parallel_s", [(100e-6, 60e-6), (100e-6, 5e-3),
                                                  (100e-6, 101e-6)])
def test_it_runs_the_faster_form_and_its_trials_of_the_other_cost_at_most_a_few_percent(
        serial_s, parallel_s):
    choice = ParallelChoice()
    cost = {False: serial_s, True: parallel_s}.get
    spent, trials = _drive(choice, cost, 20000)
    best = min(serial_s, parallel_s)
    # the first four calls measure both; the rest is the faster plus its trials
    assert trials <= 2 * ParallelChoice.PROBE_SHARE * spent + 4 * max(serial_s, parallel_s)
    assert spent <= 20000 * best * (1 + 2.5 * ParallelChoice.PROBE_SHARE) + 4 * max(
        serial_s, parallel_s)


def test_it_follows_a_change_of_load_within_about_a_second():
    choice = ParallelChoice()
    quiet = {False: 100e-6, True: 60e-6}.get
    busy = {False: 100e-6, True: 3e-3}.get
    _drive(choice, quiet, 2000)
    assert choice.choose() is True
    # a competitor starts: the parallel step now waits for a descheduled thread
    t = 0.0
    while choice.choose():
        choice.record(True, busy(True))
        t += busy(True)
    assert t < 0.1  # the exponential mean moves within tens of calls
    # it leaves: the serial step runs until a trial of the parallel one finds it fast again
    t = 0.0
    for _ in range(100000):
        parallel = choice.choose()
        choice.record(parallel, quiet(parallel))
        t += quiet(parallel)
        if parallel:
            break
    assert parallel and t < 1.0 / ParallelChoice.PROBE_SHARE * busy(True) * 1.01
    assert choice.choose() is True  # one fast trial is enough to go back


def test_the_mode_can_be_forced_and_a_bad_one_is_refused(monkeypatch):
    choice = ParallelChoice()
    monkeypatch.setattr(runtime, "_parallel_mode", "never")
    assert not any(choice.choose() for _ in range(10))
    monkeypatch.setattr(runtime, "_parallel_mode", "always")
    assert all(choice.choose() for _ in range(10))
    with pytest.raises(ValueError, match="auto, always, never"):
        runtime.set_parallel_mode("sometimes")
    monkeypatch.setattr(runtime, "_parallel_mode", "fast")
    with pytest.raises(ValueError, match="VTGYM_PARALLEL = 'fast'"):
        choice.choose()


def test_either_form_steps_the_batch_to_the_same_bits(monkeypatch):
    """The vector env's serial and parallel control steps are the same arithmetic: a
    choice between them changes the speed, never a result."""
    from vtgym.envs import ActiveSuspensionVectorEnv

    out = {}
    for mode in ("never", "always", "auto"):
        monkeypatch.setattr(runtime, "_parallel_mode", mode)
        env = ActiveSuspensionVectorEnv(num_envs=4, scenario="default", episode_s=0.2,
                                        control_dt_s=0.005)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(0)
        rows = [obs]
        for _ in range(60):  # the episodes end and restart on the way
            obs, rew, *_ = env.step(rng.uniform(-1, 1, (4, 2)).astype(np.float32))
            rows.append(np.concatenate([obs, rew[:, None]], axis=1))
        out[mode] = rows
    for mode in ("always", "auto"):
        for a, b in zip(out["never"], out[mode], strict=True):
            np.testing.assert_array_equal(a, b)
