"""The coupled-model interface: the vertical model behind it computes what it computed
before the interface existed, the layers above use only its declared names, the control
rate has one source, and mismatches are refused clearly."""

from pathlib import Path

import numpy as np
import pytest

import vtgym
from vtgym.config import ConfigError, load_scenario
from vtgym.physics import CoupledModel, make_model, model_class, model_names
from vtgym.physics.vertical import kernels as K

DATA = Path(__file__).parent / "data" / "vertical_regression.npz"
# the cases recorded from main before the interface (commit 4dd2816): 1.0 s, every 10th
# physics step, profile seed 7, a deterministic actuator input (front, rear) per 2 ms
CASES = {"default": ("default", {}), "dipped_joint": ("dipped_joint", {}),
         "transition_zone": ("transition_zone", {}),
         "slab_crh250": ("default", {"track": "slab", "vehicle": "crh_type", "speed_kmh": 250})}


def _record(scenario, overrides, duration=1.0, decimation=10):
    cfg = load_scenario(scenario, overrides=dict(overrides, duration_s=duration))
    m = make_model(cfg)
    m.set_excitation(cfg, seed=7)
    m.reset()
    rows = []
    for c in range(int(round(duration / cfg.numerics.dt_s)) // 20):
        m.actuator_force[0] = [2000.0 * np.sin(0.01 * c), -1500.0 * np.cos(0.013 * c)]
        rows.append(m.step(20, decimation)[0])
    return m, np.concatenate(rows)


@pytest.mark.parametrize("case", list(CASES))
def test_every_channel_equals_the_pre_interface_model(case):
    """Every recorded channel of four scenarios within 1e-9 of its range, against the
    vertical model as it was before it moved behind the interface."""
    ref = np.load(DATA)
    m, rows = _record(*CASES[case])
    old_keys = [k for k in ref.files if k.startswith(case + "/")]  # old flat order
    assert len(old_keys) == m.channels.size == rows.shape[1]
    for k, name in enumerate(m.channels.flat_names()):
        old = ref[old_keys[k]]
        scale = max(np.max(np.abs(old)), 1e-300)
        assert np.max(np.abs(rows[:, k] - old)) <= 1e-9 * scale, (case, name)


def test_the_model_declares_its_layout_by_name():
    m = make_model(load_scenario("default", duration_s=0.1))
    assert isinstance(m, CoupledModel) and m.name == "vertical"
    assert model_names() == ["vertical", "spatial"] and model_class("vertical") is type(m)
    # kernel offsets are the layout's, every channel has a unit and a meaning
    assert K.CH_WHEEL_RAIL_FORCE == m.channels.offset("wheel_rail_force")
    assert m.channels.size == K.N_CHANNELS
    assert all(ch.unit and ch.doc for ch in m.channels)
    assert m.actuator_names == ["front", "rear"]
    for s in m.sensors + m.estimated_velocities:
        m.channels.index(s.channel, *s.element)  # every sensor names a real channel
    velocity_names = [s.name for s in m.estimated_velocities]
    assert all(a.velocity_estimate in velocity_names for a in m.actuators)
    assert len(m.dof_names) == m.n_dof
    assert m.describe()["model"] == "vertical"
    with pytest.raises(KeyError, match="no channel 'nope'"):
        m.channels.offset("nope")


def test_simulate_keeps_the_npz_keys_and_shapes(tmp_path):
    r = vtgym.simulate(duration=0.05)
    keys = {"t", "x_lead", "carbody_acc", "carbody_acc_front", "carbody_acc_rear",
            "carbody_pitch_acc", "bogie_acc", "wheelset_acc", "wheel_rail_force", "rail_disp",
            "rail_acc", "secondary_stroke", "secondary_stroke_rate", "actuator_force",
            "pad_force_lead", "support_disp_lead"}
    assert set(r.arrays) == keys
    n = len(r.t)
    assert r.wheel_rail_force.shape == (n, 4) and r.bogie_acc.shape == (n, 2)
    assert r.carbody_acc.shape == (n,)
    assert r.metadata["channels"]["wheel_rail_force"]["unit"] == "N"


def test_unknown_model_is_refused_by_name():
    with pytest.raises(ConfigError, match="model = .spatial_x.; allowed: vertical, spatial"):
        load_scenario("default", model="spatial_x")


def test_model_state_snapshot_round_trips():
    cfg = load_scenario("default", duration_s=0.2)
    m = make_model(cfg)
    m.set_excitation(cfg, seed=3)
    m.reset()
    m.step(50)
    snap = m.get_state(0)
    a = m.step(200, 1)[0].copy()
    m.set_state(0, snap)
    b = m.step(200, 1)[0]
    assert np.array_equal(a, b)


class _OtherModelController:
    name = "lateral_only"
    models = ("spatial",)

    def __call__(self, m):
        return np.zeros(2)


def test_a_controller_for_another_model_is_refused():
    with pytest.raises(ConfigError, match="supports the model.s. spatial, not model = "
                                          "'vertical'"):
        vtgym.simulate(duration=0.05, controller=_OtherModelController())


def test_a_non_finite_action_names_the_env_and_the_index():
    from vtgym.envs import VerticalActiveSuspensionVectorEnv

    venv = VerticalActiveSuspensionVectorEnv(num_envs=2, episode_s=0.1)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="env 1, action index 0 .front actuator"):
        venv.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="env 0, action index 1"):
        venv.step(np.array([[0.0, np.inf], [0.0, 0.0]]))


def test_lqg_in_the_env_at_a_non_default_rate_matches_simulate():
    """The env's control_dt_s is the rate its scenario's controllers are designed for:
    LQG through ControllerPolicy at 200 Hz is the same closed loop as LQG in simulate at
    200 Hz (it was designed for 500 Hz and shook the car body 6.7x more than passive)."""
    from vtgym.agents import ControllerPolicy, LaggedActuator, LQGController
    from vtgym.envs import VerticalActiveSuspensionEnv

    env = VerticalActiveSuspensionEnv(speed_kmh=300.0, control_dt_s=0.005, episode_s=1.0)
    sc = env.unwrapped.core.scenario
    assert sc.control.control_rate_hz == pytest.approx(200.0)
    pol = ControllerPolicy(LQGController.from_scenario(sc))
    env.reset(seed=0, options={"profile_seed": 11})
    pol.reset()
    forces, acc, done = [], [], False
    while not done:
        _, _, term, trunc, info = env.step(pol(env))
        forces.append(np.asarray(info["actuator_force"]).reshape(2))
        acc.append(info["carbody_acc"][0])
        done = term or trunc
    r = vtgym.simulate(sc, controller=LaggedActuator(LQGController.from_scenario(sc), 1e4,
                                                     200.0), seed=11, record_hz="physics")
    sim = r.actuator_force[49::50][:len(forces)]
    assert np.max(np.abs(np.array(forces) - sim)) < 1e-6
    assert np.abs(np.array(forces)).max() > 500.0  # the controller acts
    passive = vtgym.simulate(sc, seed=11, record_hz="physics")
    assert np.sqrt(np.mean(r.carbody_acc**2)) < np.sqrt(np.mean(passive.carbody_acc**2))
    # a controller designed for another rate is refused, naming both
    wrong = ControllerPolicy(LQGController.from_scenario(sc, control_rate_hz=500.0))
    with pytest.raises(ValueError, match="designed for 500 Hz but the env steps at 200 Hz"):
        wrong(env)


def test_the_one_env_class_runs_the_spatial_model_too():
    """model= switches the env's physics: the spatial model's six actuators become the
    action space, its sensors the observations; the gymnasium checker passes."""
    import warnings

    from gymnasium.utils.env_checker import check_env

    from vtgym.envs import ActiveSuspensionEnv

    env = ActiveSuspensionEnv(model="spatial", scenario="spatial_rigid", episode_s=0.2)
    assert env.action_space.shape == (6,)
    assert "carbody_lateral_acc_front" in env.observation_names
    assert "last_action_lateral_front" in env.observation_names
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert np.isfinite(reward) and info["wheel_rail_force"].shape == (4, 2)


def test_the_construction_stability_check_is_remembered_per_structure():
    """A model built again from the same structure reuses its construction-time stability
    check (the same numbers a fresh check gives); another structure or time step checks
    anew, and an unstable step is still refused every time."""
    from vtgym.physics.base import _STABILITY_CACHE

    sc = vtgym.load_scenario("default")
    _STABILITY_CACHE.clear()
    first = vtgym.VerticalModel(sc)
    assert len(_STABILITY_CACHE) == 1
    # another excitation: the same structure
    again = vtgym.VerticalModel(sc.replace(**{"excitation.spectrum": "german_low"}))
    assert len(_STABILITY_CACHE) == 1 and again.stability == first.stability
    assert first.stability == first.check_time_step(first.dt)
    faster = vtgym.VerticalModel(sc.replace(**{"numerics.dt_s": 5e-5}))
    assert len(_STABILITY_CACHE) == 2
    assert faster.stability["dt_limit_s"] == first.stability["dt_limit_s"]
    assert faster.stability["omega_dt"] == pytest.approx(0.5 * first.stability["omega_dt"])
    for _ in range(2):
        with pytest.raises(vtgym.ConfigError, match="unstable"):
            vtgym.VerticalModel(sc.replace(**{"numerics.dt_s": 4e-4,
                                              "control.control_rate_hz": 250.0}))


def _recorded_twice(sc, seed, n_steps, decimation, *step_kwargs):
    """The same run stepped by one model per ``step_kwargs``: (models, records)."""
    models, recs = [], []
    for kw in step_kwargs:
        m = vtgym.make_model(sc, n_envs=1)
        m.set_excitation(sc, seed=seed)
        m.reset()
        recs.append(m.step(n_steps, decimation, **kw))
        models.append(m)
    return models, recs


@pytest.mark.parametrize("scenario", ["default", "spatial"])
def test_vehicle_only_recording_leaves_the_physics_and_other_channels_as_they_are(scenario):
    """model.step(..., vehicle_only=True) (what an env whose task reads no track channel
    asks for): the same states and the same channels bit for bit, but the model's
    TRACK_CHANNELS left NaN in the record; the last state's channels always complete."""
    models, (full, light) = _recorded_twice(vtgym.load_scenario(scenario), 2, 40, 2,
                                            {"vehicle_only": False}, {"vehicle_only": True})
    m = models[0]
    track = m.channels.indices(*m.TRACK_CHANNELS)
    vehicle = np.setdiff1d(np.arange(m.channels.size), track)
    assert np.array_equal(full[..., vehicle], light[..., vehicle])
    assert np.isnan(light[..., track]).all() and np.isfinite(full[..., track]).all()
    assert np.array_equal(models[0].X, models[1].X)
    assert np.array_equal(models[0].last, models[1].last)
    if scenario == "default":  # the vertical model's rail and pad channels are left out
        assert {"rail_disp", "pad_force_lead"} <= set(m.TRACK_CHANNELS)


def test_track_channels_every_kth_row_and_the_rest_as_before():
    """model.step(n, 1, track_every=k) (what vtgym.simulate asks for below the physics
    rate): the same states and every channel of every k-th row bit for bit, the vehicle's
    on the other rows, the track's NaN there; a bad k is refused by name."""
    models, (full, sparse) = _recorded_twice(vtgym.load_scenario("default"), 5, 40, 1,
                                             {"track_every": 1}, {"track_every": 4})
    m = models[0]
    track = m.channels.indices(*m.TRACK_CHANNELS)
    vehicle = np.setdiff1d(np.arange(m.channels.size), track)
    assert np.array_equal(full[:, 3::4], sparse[:, 3::4])
    assert np.array_equal(full[..., vehicle], sparse[..., vehicle])
    others = np.setdiff1d(np.arange(40), np.arange(3, 40, 4))
    assert np.isnan(sparse[:, others][..., track]).all()
    assert np.array_equal(models[0].X, models[1].X)
    with pytest.raises(ValueError, match="track_every"):
        m.step(4, 1, track_every=0)


def test_process_cache_builds_once_and_drops_the_least_recently_used():
    from vtgym.runtime import ProcessCache

    built = []
    cache = ProcessCache(2)

    def build(k):
        return lambda: built.append(k) or k

    assert cache.get("a", build("a")) == "a" and cache.get("b", build("b")) == "b"
    assert cache.get("a", build("a")) == "a"  # kept: no build, and now the most recent
    cache.get("c", build("c"))  # drops b, the least recently used
    cache.get("a", build("a"))
    cache.get("b", build("b"))
    assert built == ["a", "b", "c", "b"] and len(cache) == 2


def test_actuators_are_addressed_by_their_declared_groups():
    """Controllers, reports and the env's ``actuators`` option address the action vector by
    each model's declared ``Actuator.group``, not by position."""
    from vtgym.envs.core import select_actuators

    spatial, vertical = model_class("spatial"), model_class("vertical")
    lateral = spatial.actuator_group("lateral")
    assert [spatial.actuators[i].name for i in lateral] == ["lateral_front", "lateral_rear"]
    assert all(spatial.actuators[i].name.startswith("vertical_")
               for i in spatial.actuator_group("vertical"))
    assert sorted([*lateral, *spatial.actuator_group("vertical")]) == list(range(6))
    assert list(vertical.actuator_group("vertical")) == [0, 1]
    assert select_actuators(spatial, ["lateral"]) == list(lateral)
    assert select_actuators(spatial, ["vertical_left_rear", "lateral"]) == [0, 1, 4]
    with pytest.raises(ValueError, match="no actuator group 'lateral'; it has vertical"):
        vertical.actuator_group("lateral")
    with pytest.raises(ConfigError, match="the groups lateral, vertical"):
        select_actuators(spatial, ["yaw"])
