"""Per-run domain randomisation on the spatial model: vehicle parameters (``set_vehicle``)
and wheel-rail contact variants (``set_contact_variants`` / ``set_contact``), each run of a
batch against a single-run model built with the same values in its scenario."""

import numpy as np
import pytest

from vtgym.config import GRAVITY_M_PER_S2, ConfigError, load_scenario
from vtgym.contact import make_wheelset, wheelset_conicity
from vtgym.physics import make_model
from vtgym.physics.spatial.model import SpatialModel
from vtgym.physics.spatial.vehicle import CARBODY, Z, dof

DURATION = 0.2
N_STEPS = 2000  # 0.2 s at dt = 1e-4 s
HEAVY = 38000.0  # kg, the preset's car body is 34 t


def _scenario(name="spatial_rigid", **overrides):
    return load_scenario(name, duration_s=DURATION + 0.1, overrides=overrides or None)


def _run(model, sc, seed=4):
    for b in range(model.n_envs):
        model.set_excitation(sc, seed=seed, env=b)
    model.reset()
    return model.step(N_STEPS, 1)


def _assert_same_run(got, want, rtol=1e-9):
    """Channel by channel, to ``rtol`` of the channel's largest magnitude."""
    scale = np.abs(want).max(axis=0)
    err = np.abs(got - want).max(axis=0)
    worst = np.max(err / np.maximum(scale, 1e-300))
    assert np.all(err <= rtol * scale), f"worst relative error {worst:.3g}"


def test_randomisable_names_cover_the_vertical_models_and_the_spatial_suspension():
    from vtgym.physics.vertical.model import VerticalModel

    names = set(SpatialModel.RANDOMISABLE)
    assert set(VerticalModel.RANDOMISABLE) <= names  # the env's vehicle_ranges fit both
    for n in ("carbody_roll_inertia_kgm2", "carbody_yaw_inertia_kgm2",
              "secondary_lateral_stiffness_N_per_m", "secondary_lateral_damping_Ns_per_m",
              "primary_lateral_stiffness_N_per_m", "primary_longitudinal_stiffness_N_per_m",
              "yaw_damper_damping_Ns_per_m"):
        assert n in names


def test_heavier_car_body_in_run_1_equals_a_model_built_with_it():
    sc = _scenario()
    batch = make_model(sc, n_envs=2)
    batch.set_vehicle(1, carbody_mass_kg=HEAVY)
    rec = _run(batch, sc)
    single_sc = _scenario(**{"vehicle.carbody_mass_kg": HEAVY})
    single = make_model(single_sc, n_envs=1)
    want = _run(single, single_sc)
    _assert_same_run(rec[1], want[0])
    # run 0 keeps the preset's car body: a default single-run model
    default = make_model(sc, n_envs=1)
    _assert_same_run(rec[0], _run(default, sc)[0])
    assert not np.allclose(rec[0], rec[1])
    # masses: ``mass`` is run 0's, ``mass_of`` each run's
    i = dof(CARBODY, Z)
    assert batch.mass[i] == 34000.0 and batch.mass_of(1)[i] == HEAVY
    assert batch.vehicle_config(1).carbody_mass_kg == HEAVY
    assert batch.vehicle_config(0) is sc.vehicle


def test_several_parameters_on_the_elastic_track_equal_a_model_built_with_them():
    values = {"carbody_yaw_inertia_kgm2": 2.3e6, "bogie_mass_kg": 2800.0,
              "primary_lateral_stiffness_N_per_m": 6.0e6,
              "secondary_lateral_damping_Ns_per_m": 4.0e4,
              "yaw_damper_damping_Ns_per_m": 1.0e6, "secondary_stiffness_N_per_m": 3.6e5}
    sections = SpatialModel.RANDOMISABLE
    sc = _scenario("spatial")
    batch = make_model(sc, n_envs=2, check_stability=False)
    batch.set_vehicle(1, **values)
    rec = _run(batch, sc)
    single_sc = _scenario("spatial", **{f"{sections[k]}.{k}": v for k, v in values.items()})
    single = make_model(single_sc, n_envs=1, check_stability=False)
    _assert_same_run(rec[1], _run(single, single_sc)[0])


def test_nominal_wheel_loads_follow_the_car_body_mass():
    sc = _scenario()
    m = make_model(sc, n_envs=2)
    v = sc.vehicle
    m.set_excitation(sc, seed=1)
    m.reset()
    before = m.nominal_wheel_loads(0)
    weight = v.carbody_mass_kg + 2 * v.bogie_mass_kg + 4 * v.wheelset_mass_kg
    heavy = HEAVY + 2 * v.bogie_mass_kg + 4 * v.wheelset_mass_kg
    m.set_vehicle(1, carbody_mass_kg=HEAVY)
    # at once (before the reset): the vehicle's weight over its eight wheels
    assert np.all(m.nominal_wheel_loads(1) == heavy * GRAVITY_M_PER_S2 / 8)
    assert np.array_equal(m.nominal_wheel_loads(0), before)
    m.reset()
    # after the reset: the static equilibrium's loads; they carry the weight
    P0, P1 = m.nominal_wheel_loads(0), m.nominal_wheel_loads(1)
    assert P1.shape == (4, 2)
    assert P1.sum() == pytest.approx(heavy * GRAVITY_M_PER_S2, rel=1e-9)
    assert P0.sum() == pytest.approx(weight * GRAVITY_M_PER_S2, rel=1e-9)
    np.testing.assert_allclose(P1 / P0, heavy / weight, rtol=1e-6)
    np.testing.assert_allclose(m.static_wheel_forces(env=1), P1, rtol=1e-9)
    single_sc = _scenario(**{"vehicle.carbody_mass_kg": HEAVY})
    single = make_model(single_sc)
    single.set_excitation(single_sc, seed=1)
    single.reset()
    np.testing.assert_allclose(P1, single.nominal_wheel_loads(0), rtol=1e-12)
    # back to the preset: the loads return
    m.set_vehicle(1)
    m.reset()
    np.testing.assert_allclose(m.nominal_wheel_loads(1), P0, rtol=1e-12)


def test_bad_vehicle_values_are_refused_by_name():
    m = make_model(_scenario(), n_envs=2)
    with pytest.raises(ConfigError, match=r"'wheel_radius_m'.*allowed: carbody_mass_kg"):
        m.set_vehicle(0, wheel_radius_m=0.45)
    with pytest.raises(ConfigError, match=r"carbody_mass_kg = -1.*> 0"):
        m.set_vehicle(1, carbody_mass_kg=-1.0)
    with pytest.raises(ConfigError, match=r"primary_lateral_stiffness_N_per_m = 0.0.*> 0"):
        m.set_vehicle(1, primary_lateral_stiffness_N_per_m=0.0)
    with pytest.raises(ConfigError, match=r"yaw_damper_damping_Ns_per_m = -5.*>= 0"):
        m.set_vehicle(1, yaw_damper_damping_Ns_per_m=-5.0)
    with pytest.raises(ConfigError, match="runs 0 to 1"):
        m.set_vehicle(2, carbody_mass_kg=HEAVY)
    # a refused value leaves the run as it was
    assert np.all(np.isnan(m.vehicle_values[1]))
    m.set_vehicle(1, yaw_damper_damping_Ns_per_m=0.0)  # no damper: allowed


S1002 = {"wheel_profile": "S1002", "back_to_back_m": 1.360}


def test_contact_variant_with_another_wheel_equals_a_model_built_with_it():
    sc = _scenario()
    batch = make_model(sc, n_envs=2)
    assert batch.n_contact_variants == 1
    assert batch.contact_variants[0]["wheel_profile"] == "LMA"
    batch.set_contact_variants([{}, S1002])
    batch.set_contact(1, 1)
    rec = _run(batch, sc)
    single_sc = _scenario(**{f"vehicle.spatial.{k}": v for k, v in S1002.items()})
    single = make_model(single_sc)
    _assert_same_run(rec[1], _run(single, single_sc)[0])
    default = make_model(sc)
    _assert_same_run(rec[0], _run(default, sc)[0])
    assert batch.wheelset_geometry_of(1).wheel.name == "S1002"
    assert batch.describe()["wheel"] == "LMA"  # run 0's
    # the equivalent conicities at 3 mm, as vtgym.contact gives them for the two pairs
    r0 = sc.vehicle.wheel_radius_m
    want = [wheelset_conicity(make_wheelset(w, "60N", inclination="1/40", back_to_back_m=b,
                                            nominal_radius_m=r0), 0.003)[0]
            for w, b in (("LMA", 1.353), ("S1002", 1.360))]
    got = [batch.contact_variant_conicity(k) for k in range(2)]
    assert got == pytest.approx(want, rel=1e-12)
    assert got[0] == pytest.approx(0.029, abs=0.003)  # test_contact_conicity's LMA value
    assert got[1] > 2 * got[0]


def test_contact_variants_are_checked():
    m = make_model(_scenario(), n_envs=2)
    with pytest.raises(ConfigError, match="unknown contact variant key.*allowed: wheel_profile"):
        m.set_contact_variants([{"wheel": "S1002"}])
    with pytest.raises(ConfigError, match="track_gauge_m = 2.0 is outside"):
        m.set_contact_variants([{"track_gauge_m": 2.0}])
    with pytest.raises(ConfigError, match="variants 0 to 0"):
        m.set_contact(0, 1)
    m.set_contact_variants([{}, {"rail_inclination": "1/20"}])
    assert m.contact_variants[1]["rail_inclination"] == "1/20"
    m.set_contact(1, 1)
    m.set_contact_variants(None)  # back to the scenario's pair: every run on it
    assert m.n_contact_variants == 1 and list(m.contact_variant) == [0, 0]


def test_per_run_state_carries_the_vehicle_and_the_contact_variant():
    sc = _scenario()
    m = make_model(sc, n_envs=2)
    m.set_contact_variants([{}, S1002])
    m.set_vehicle(1, carbody_mass_kg=HEAVY)
    m.set_contact(1, 1)
    m.set_excitation(sc, seed=4)
    m.reset()
    snap = m.get_state(1)
    m.set_state(0, snap)
    rec = m.step(500, 1)
    np.testing.assert_array_equal(rec[0], rec[1])
    assert m.mass[dof(CARBODY, Z)] == HEAVY
