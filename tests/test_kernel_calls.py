"""The compiled calls that repeat: vtgym.runtime.KernelCall goes straight to the machine
code its first call resolved, and the arguments come bundled (vtgym.physics.bundle). A
setter that replaced a kernel argument by one of another type would cost a compilation,
and a bundle left holding an array its owner rebound would compute on the wrong memory:
these tests change everything a run can change and check the types, that the bundles hold
the owners' current arrays, and that the one compiled env step equals the separate calls
it replaced."""

import numpy as np
import pytest

import vtgym
from vtgym.envs import EnvConfig, SuspensionCore
from vtgym.runtime import KernelCall


def _kernel_signature(m):
    """The types the model's batch kernel would be dispatched with now."""
    from vtgym.physics.spatial import kernels as SK
    from vtgym.physics.vertical import kernels as VK

    K = VK if m.name == "vertical" else SK
    kernel = m._pick_kernel(K, m.n_envs)
    rec = np.zeros((m.n_envs, 1, m.channels.size))
    if m.name == "vertical":
        args = (1, 1, m.dt, m._batch_state(), m.veh, m._geometry, m._track_arrays,
                m._batch_excitation(None), rec)
    else:
        args = (1, 1, m.dt, m._batch_state(), m._batch_vehicle, m._batch_contact,
                m._track_arrays, m._batch_excitation(None), rec)
    return KernelCall(kernel).signature(*args)


@pytest.mark.parametrize("scenario", ["default", "spatial"])
def test_kernel_argument_types_survive_every_setter(scenario):
    sc = vtgym.load_scenario(scenario)
    m = vtgym.make_model(sc, n_envs=2)
    m.set_excitation(sc, seed=1)
    m.reset()
    m.step(2, 1)
    before = _kernel_signature(m)
    # another excitation, with local defects, support defects and (vertical) wheel flats
    over = {"excitation.support_defects": [
        {"type": "hanging_sleeper", "position_m": 30.0, "count": 3, "gap_mm": 1.0}]}
    if scenario == "default":
        over["excitation.defects"] = [{"type": "wheel_flat", "wheel": 1, "length_m": 0.04,
                                       "first_impact_m": 5.0}]
    sc2 = sc.replace(**over)
    m.set_excitation(sc2, seed=2)
    m.set_excitation(sc2, seed=3, env=1)
    m.set_vehicle(0, carbody_mass_kg=40000.0)
    m.reset()
    m.step(2, 1)
    assert _kernel_signature(m) == before


def _leaves(x):
    """A nested tuple's leaves as comparable facts: an array by its memory, shape and
    type (a bundle holds views of the same memory), anything else by value."""
    if isinstance(x, tuple):
        return [leaf for item in x for leaf in _leaves(item)]
    if isinstance(x, np.ndarray):
        return [("array", x.__array_interface__["data"][0], x.shape, x.dtype.str)]
    return [("value", type(x).__name__ if isinstance(x, bool) else "number", x)]


def _core_after_everything(n_envs=2, **kw):
    """A core that went through what a run can do: resets, steps, a state restored."""
    core = SuspensionCore(EnvConfig(episode_s=0.4, **kw), n_envs=n_envs)
    rngs = [np.random.default_rng(i) for i in range(n_envs)]
    core.reset_envs(range(n_envs), rngs)
    for _ in range(3):
        core.step(np.zeros((n_envs, core.n_actuators)))
    snapshot = core.get_state(0)
    core.reset_envs([n_envs - 1])
    core.step(np.zeros((n_envs, core.n_actuators)))
    core.set_state(0, snapshot)
    return core


@pytest.mark.parametrize("scenario", ["default", "spatial"])
def test_bundled_model_arguments_are_the_models_arrays_after_every_setter(scenario):
    """The model's bundle (vtgym.physics.bundle) holds the arrays the model uses now: after
    excitation, vehicle, reset, state and profile changes, and after an array is rebound."""
    sc = vtgym.load_scenario(scenario)
    m = vtgym.make_model(sc, n_envs=2, **({"profile_lead_m": 20.0} if scenario == "default"
                                          else {}))
    m.set_excitation(sc, seed=1)
    m.reset()
    m.step(2, 1)
    checks = [lambda: m.set_excitation(sc, seed=2, env=1),
              lambda: m.set_vehicle(0, carbody_mass_kg=40000.0),
              lambda: m.reset(),
              lambda: m.set_state(1, m.get_state(0)),
              lambda: m.extend_profiles(60.0),
              lambda: setattr(m, "X", m.X.copy())]
    for change in checks:
        change()
        m.step(2, 1)
        assert _leaves(m.args_bundle().args) == _leaves(m._kernel_args())


def test_a_rebound_array_is_stepped_not_the_old_one():
    """Rebinding the model's state arrays (to equal copies) mid-run leaves the trajectory
    bit for bit as it was: the bundled arguments follow the rebinding (a stale bundle
    would step the old arrays and leave the new ones still)."""
    sc = vtgym.load_scenario("default")
    runs = []
    for rebind in (False, True):
        m = vtgym.make_model(sc, n_envs=1, distance_m=60.0)
        m.set_excitation(sc, seed=4)
        m.reset()
        m.step(200, 0)
        if rebind:
            for name in ("X", "V", "A", "Aprev", "t", "x_lead", "last"):
                setattr(m, name, getattr(m, name).copy())
        runs.append(m.step(300, 1).copy())
    assert np.array_equal(runs[0], runs[1])
    assert np.abs(np.diff(runs[1][0, :, 0])).max() > 0  # the rebound run did move


@pytest.mark.parametrize("kw", [{}, {"obs_noise": 0.05, "obs_delay_steps": 2, "preview_m": 5.0},
                                {"model": "spatial"}])
def test_env_bundle_is_the_envs_arrays_and_built_once_per_change(kw):
    """After resets, steps and a restored state the env's bundle holds its current arrays;
    steady stepping (with the Python parts of the observation too) rebuilds nothing."""
    core = _core_after_everything(**kw)
    task, physics = core.step_bundles()
    assert _leaves(task.args) == _leaves(core._step_args())
    assert _leaves(physics.args) == _leaves(core.model._kernel_args())
    builds = core._step_slot.builds
    for _ in range(20):  # steady stepping rebuilds nothing
        core.step(np.zeros((2, core.n_actuators)))
    assert core._step_slot.builds == builds
    core.reset_envs([0])
    core.step(np.zeros((2, core.n_actuators)))
    assert _leaves(core.step_bundles()[0].args) == _leaves(core._step_args())


@pytest.mark.parametrize("kw", [{}, {"base_skyhook_Ns_per_m": 5e3, "velocity_estimates": True},
                                {"obs_noise": 0.05, "obs_delay_steps": 1}])
def test_compiled_step_is_the_separate_calls(kw):
    """One compiled call (vtgym.envs.step_kernels.env_step) gives what the separate
    compiled calls it replaced give, in that order, bit for bit: actuators, the model's
    kernel, reward and observation, episode flags and info."""
    from vtgym.envs.step_kernels import after_physics, apply_actions, episode_info

    cores = [SuspensionCore(EnvConfig(episode_s=0.3, **kw), n_envs=2) for _ in range(2)]
    for core in cores:
        core.reset_envs([0, 1], [np.random.default_rng(0), np.random.default_rng(1)])
    fused, separate = cores
    actions = np.random.default_rng(5).uniform(-1, 1, (40, 2, fused.n_actuators))
    for a in actions:
        fused._compiled_step(np.ascontiguousarray(a))
        actuator, after, info = separate._step_args()
        apply_actions(np.ascontiguousarray(a), *actuator)
        separate.model.step(separate.n_sub, 1, separate.rec)
        after_physics(*after)
        episode_info(*info)
        for name in ("_out", "_raw", "_obs32", "_info_row", "_terminated", "_truncated",
                     "_info_flags", "_n_done", "u", "last_action"):
            assert np.array_equal(getattr(fused, name), getattr(separate, name)), name
        assert np.array_equal(fused.model.X, separate.model.X)


def test_env_step_keeps_its_compiled_call():
    """The env's compiled step after resets, with Fortran-ordered actions (made C-contiguous
    float64 first) and float32 ones (a policy's, taken as they are): one machine-code entry
    per action type, each resolved once, and a float32 action steps exactly as the same
    values in float64."""
    cores = [SuspensionCore(EnvConfig(episode_s=0.2), n_envs=2) for _ in range(2)]
    for core in cores:
        core.reset_envs([0, 1], [np.random.default_rng(0), np.random.default_rng(1)])
        core.step(np.zeros((2, 2)))
    core = cores[0]

    def entries_of(core):  # the serial and the parallel (2 runs on >= 2 threads) step
        return {**core._env_step._entry, **core._env_step_parallel._entry}

    entries = entries_of(core)
    assert len(entries) == 1
    a = np.asfortranarray(np.random.default_rng(2).uniform(-1, 1, (2, 2)))
    out_f = core.step(a)
    assert entries_of(core) == entries  # the same machine code
    cores[1].step(a)
    a32 = np.random.default_rng(3).uniform(-1, 1, (5, 2, 2)).astype(np.float32)
    for k in range(5):
        out_32 = cores[0].step(a32[k])
        out_64 = cores[1].step(a32[k].astype(np.float64))
        for x, y in zip(out_32[:4], out_64[:4], strict=True):
            assert np.array_equal(x, y)
    for out in (out_f, out_32):
        assert np.all(np.isfinite(out[0])) and np.all(np.isfinite(out[1]))
    after = entries_of(core)
    assert len(after) == 2 and all(after[k] is v for k, v in entries.items())
    cores[0].step(a32[0])
    assert entries_of(core) == after  # resolved once per type
