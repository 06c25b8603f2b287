"""Static equilibrium of the coupled model against hand formulas."""

import numpy as np
import pytest
from conftest import boef_deflection

import vtgym
from vtgym.config import GRAVITY_M_PER_S2
from vtgym.physics import hertz_coefficient, hertz_compression, make_model


def test_hertz_coefficient_check_values():
    # spec: R = 0.4575 m, conical: G = 5.135e-8; 55.9 kN -> 75 um, 1.12 GN/m
    G = hertz_coefficient(0.4575, "conical")
    assert G == pytest.approx(5.135e-8, rel=1e-3)
    assert hertz_compression(55.9e3, G) == pytest.approx(75e-6, rel=0.01)
    assert 1.5 * 55.9e3 ** (1 / 3) / G == pytest.approx(1.12e9, rel=0.01)
    assert hertz_coefficient(0.4575, "worn") == pytest.approx(3.86e-8 * 0.4575**-0.115)


@pytest.mark.parametrize(
    "vehicle,track",
    [
        ("hs_passenger", "ballasted"),
        ("crh_type", "slab"),
        ("china_star_power_car", "rigid"),
        ("freight_loaded", "ballasted_jsv2004"),
    ],
)
def test_static_wheel_forces_carry_half_the_vehicle(vehicle, track):
    sc = vtgym.load_scenario("default", vehicle=vehicle, track=track)
    m = vtgym.VerticalModel(sc, check_stability=False)
    P = m.static_wheel_forces()
    v = sc.vehicle
    half_weight = (
        (v.carbody_mass_kg + 2 * v.bogie_mass_kg + 4 * v.wheelset_mass_kg) / 2 * GRAVITY_M_PER_S2
    )
    assert P.sum() == pytest.approx(half_weight, rel=1e-9)
    # symmetric vehicle: every wheel carries the same load
    assert np.ptp(P) / P.mean() < 1e-6


def test_static_hertz_compression_in_the_solved_equilibrium(default_scenario):
    m = vtgym.VerticalModel(default_scenario, check_stability=False)
    X = m.static_equilibrium(0.0)
    P = np.zeros(4)
    m.forces(X, np.zeros(m.n_dof), 0.0, out_P=P)
    G = m.hertz_G
    for i in range(4):
        s = m.s_offset - m.wheel_offsets[i]
        zr = m.track.mode_shapes(s) @ X[m.rail_slice]
        r = m.residual_flexibility_at(s)
        # wheel displacement minus modal rail deflection = Hertz + residual rail compliance
        assert X[6 + i] - zr == pytest.approx(G * P[i] ** (2 / 3) + r * P[i], rel=1e-9)
        assert G * P[i] ** (2 / 3) == pytest.approx(75e-6, rel=0.01)


@pytest.mark.parametrize("shear", [False, True])
def test_static_rail_deflection_against_beam_on_elastic_foundation(default_scenario, shear):
    """Rail deflection under the wheels vs Hetenyi's continuous Winkler beam.

    Series stiffness of pad, ballast and subgrade: 27.6 MN/m per seat -> k = 46 MN/m^2,
    beta = 1.148 1/m, w0 = P beta / 2k = 0.70 mm for one 55.9 kN wheel (spec). The model
    differs because (a) supports are discrete (beta * ls = 0.69), which makes the rail a bit
    more flexible between sleepers, and (b) the shear springs between ballast blocks spread
    the load over neighbouring sleepers, making the foundation stiffer than Winkler's.
    Measured: without shear the discrete model is within 0.5 % of Hetenyi (0.676 mm under
    each wheel, the neighbouring wheel 2.4 m away lifting it by 3.4 %); with the preset's
    shear coupling (kw = 78 MN/m) it is 3.6 % stiffer (0.649 mm). Asserted: within 3 %
    without shear, and 2-6 % stiffer with it.
    """
    over = {} if shear else {"track.ballast_shear_stiffness_N_per_m": 0.0}
    sc = default_scenario.replace(**over)
    tr = sc.track
    m = vtgym.VerticalModel(sc, check_stability=False)
    X = m.static_equilibrium(0.0)
    P = np.zeros(4)
    m.forces(X, np.zeros(m.n_dof), 0.0, out_P=P)
    rail_under_wheels = m.rail_deflection_under_wheels(X, 0.0, P)  # down positive
    k_seat = 1 / (
        1 / tr.pad_stiffness_N_per_m
        + 1 / tr.ballast_stiffness_N_per_m
        + 1 / tr.subgrade_stiffness_N_per_m
    )
    assert k_seat == pytest.approx(27.6e6, rel=0.005)
    k = k_seat / tr.sleeper_spacing_m
    EI = tr.rail_youngs_modulus_Pa * tr.rail_second_moment_m4
    assert (k / (4 * EI)) ** 0.25 == pytest.approx(1.148, rel=0.002)
    x_wheels = -np.array(sc.vehicle.wheel_offsets_m)
    w_boef = boef_deflection(P, x_wheels, x_wheels, k, EI)
    assert w_boef[0] == pytest.approx(0.70e-3 * 0.966, rel=0.02)  # 0.70 mm minus the neighbour
    ratio = rail_under_wheels / w_boef
    if shear:
        assert np.all((ratio > 0.94) & (ratio < 0.98)), ratio
    else:
        assert np.all(np.abs(ratio - 1) < 0.03), ratio


def test_perfect_track_forces_are_constant_from_the_start():
    """Starting from the solved static (and moving quasi-static) state: no start transient."""
    rigid = vtgym.simulate(
        "default",
        duration=0.3,
        overrides={"track": "rigid", "excitation.spectrum": None, "excitation.defects": []},
    )
    P = rigid.wheel_rail_force
    assert np.max(np.abs(P - rigid.static_wheel_force)) < 1e-6 * P.mean()
    assert np.max(np.abs(rigid.carbody_acc)) < 1e-9
    # elastic track: only the sleeper-passing ripple; the first 50 ms look like the last ones
    el = vtgym.simulate(
        "default", duration=0.6, overrides={"excitation.spectrum": None, "excitation.defects": []}
    )
    P = el.wheel_rail_force[:, 0]
    first = np.ptp(P[el.t < 0.05])
    last = np.ptp(P[el.t > 0.55])
    assert first < 1.1 * last
    assert last < 0.03 * P.mean()
    assert np.max(np.abs(el.carbody_acc)) < 2e-3  # vs ~0.1 m/s^2 on a real track


def test_chord_step_with_the_contact_correction_is_the_newton_step():
    """The static solve's chord step, the stored Jacobian corrected for the Hertz springs'
    stiffness at the current state (rank-4 Woodbury), equals the Newton step with the
    exact Jacobian there (to the finite-difference Jacobian's accuracy); so a later solve
    on another profile converges in a few iterations, not ~15 at a 4x linear rate."""
    import scipy.linalg

    import vtgym
    from vtgym.envs import VerticalActiveSuspensionEnv

    m = vtgym.VerticalModel(vtgym.load_scenario("default"))
    X0 = m.static_equilibrium(0.0)  # stores the chord Jacobian and its contact stiffness
    rng = np.random.default_rng(0)
    X = X0.copy()
    wheels = slice(6, 10)
    X[wheels] += 2e-5 * rng.standard_normal(4)  # other compressions: other Hertz stiffness
    F = m.forces(X, np.zeros(m.n_dof), 0.0)
    free = m.static_dofs
    step = m._chord_step(m._static_lu, -F[free], X, 0.0, 0, free)
    J = m.jacobian(X, np.zeros(m.n_dof), 0.0)
    newton = scipy.linalg.solve(J[np.ix_(free, free)], -F[free])
    plain = scipy.linalg.lu_solve(m._static_lu, -F[free])
    err = np.abs(step - newton).max() / np.abs(newton).max()
    assert err < 1e-4
    assert np.abs(plain - newton).max() / np.abs(newton).max() > 10 * err  # it matters

    env = VerticalActiveSuspensionEnv()
    env.reset(seed=0)
    model = env.unwrapped.core.model
    calls = []
    forces = model.forces
    model.forces = lambda *a, **k: calls.append(1) or forces(*a, **k)
    env.reset(seed=1)  # three static solves (start, and +-h for the start velocity)
    assert len(calls) <= 24


@pytest.mark.parametrize("wrt", ["x", "v"])
def test_the_spatial_models_compiled_jacobian_is_the_central_differences_bit_for_bit(wrt):
    """SpatialModel.jacobian runs the base class's central differences in one compiled loop:
    the same matrix to the last bit, at a state with velocities (rails, contact, creep)."""
    from vtgym.physics.base import CoupledModel

    cfg = vtgym.load_scenario("spatial")
    m = make_model(cfg, n_envs=1, check_stability=False)
    m.set_excitation(cfg, 3)
    X = m.static_equilibrium(0.0)
    V = np.random.default_rng(0).normal(0.0, 1e-3, m.n_dof)
    assert np.array_equal(m.jacobian(X, V, 0.0, 0, wrt),
                          CoupledModel.jacobian(m, X, V, 0.0, 0, wrt))


@pytest.mark.parametrize("over", [{}, {"excitation.support_defects": [
    {"type": "hanging_sleeper", "position_m": 2.0, "count": 3, "gap_mm": 0.5}]},
    {"track": "slab"}])
def test_vertical_compiled_jacobian_is_the_python_loops_bit_for_bit(over):
    """VerticalModel.jacobian (one compiled loop, kernels.fd_jacobian) gives the base
    class's central differences (a Python call per column) exactly, dF/dX and dF/dV, at a
    pre-rolled state with intact or defective supports and on slab track."""
    from vtgym.physics.base import CoupledModel

    sc = vtgym.load_scenario("default").replace(**over)
    m = vtgym.make_model(sc)
    m.set_excitation(sc, seed=1)
    m.reset()
    m.step(50, 0)
    X, V, x = m.X[0].copy(), m.V[0].copy(), float(m.x_lead[0])
    for wrt in ("x", "v"):
        assert np.array_equal(m.jacobian(X, V, x, 0, wrt),
                              CoupledModel.jacobian(m, X, V, x, 0, wrt))


def test_a_static_solve_reads_each_position_once_and_forgets_it_after(monkeypatch):
    """The quantities under the wheels at the solve's position (rail mode shapes,
    irregularity) are computed once per solve, not on every chord iteration, and the memo
    ends with the solve: a new excitation, or a call outside a solve, sees fresh values."""
    cfg = vtgym.load_scenario("default")
    m = make_model(cfg, distance_m=100.0)
    m.set_excitation(cfg, 3)
    calls = []
    shapes = m.track.mode_shapes
    monkeypatch.setattr(m.track, "mode_shapes", lambda s: calls.append(1) or shapes(s))
    x = 20.0  # on the irregularity, past the ramp-in
    X1 = m.static_equilibrium(x)
    assert len(calls) == 1 and "_static_memo" not in m.__dict__
    m.contact_compressions(X1, x)
    m.contact_compressions(X1, x)
    assert len(calls) == 3  # outside a solve: computed each time
    m.set_excitation(cfg, 4)  # another profile under the wheels: another equilibrium
    X2 = m.static_equilibrium(x)
    assert np.abs(X2 - X1).max() > 1e-7
    d = m.contact_compressions(X2, x)
    assert np.all(d > 0) and np.all(np.abs(d - d.mean()) < 0.5 * d.mean())
