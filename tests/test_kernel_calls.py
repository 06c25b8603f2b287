"""vtgym.runtime.KernelCall: the models' batch kernels and the env's compiled calls go
straight to the machine code of the overload their first call resolved. That is only right
while the arguments keep their types, so every setter that replaces a kernel argument must
keep its type; these tests change everything a run can change and check the types."""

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


def test_env_step_calls_keep_their_types():
    """The env's three compiled calls after resets, with Fortran-ordered and float32
    actions (the step makes them C-contiguous float64 first)."""
    core = SuspensionCore(EnvConfig(episode_s=0.2), n_envs=2)
    core.reset_envs([0, 1], [np.random.default_rng(0), np.random.default_rng(1)])
    core.step(np.zeros((2, 2)))
    keys = {name: getattr(core, name)._entry.get(None) for name in
            ("_apply_actions", "_after_physics", "_episode_info")}
    assert all(e is not None for e in keys.values())
    a = np.asfortranarray(np.random.default_rng(2).uniform(-1, 1, (2, 2)))
    out_f = core.step(a)
    core.reset_envs([1])
    out_32 = core.step(a.astype(np.float32))
    for out in (out_f, out_32):
        assert np.all(np.isfinite(out[0])) and np.all(np.isfinite(out[1]))
    for name, entry in keys.items():  # still the same machine code
        assert getattr(core, name)._entry[None] is entry
