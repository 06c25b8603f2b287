"""The vehicle alone (rigid track): natural frequencies and energy conservation."""

import numpy as np
import pytest

import vtgym
from vtgym.physics import hertz_stiffness
from vtgym.physics.vertical import kernels as K


def _two_dof_frequencies(m1, m2, k11, k12, k22):
    """Natural frequencies (Hz) of a 2-DOF system M = diag(m1, m2), K = [[k11, k12], [k12, k22]]."""
    a = m1 * m2
    b = -(k11 * m2 + k22 * m1)
    c = k11 * k22 - k12**2
    disc = np.sqrt(b * b - 4 * a * c)
    return np.sqrt(np.array([(-b - disc) / (2 * a), (-b + disc) / (2 * a)])) / (2 * np.pi)


def _rigid_scenario(**over):
    base = {
        "track": "rigid",
        "excitation.spectrum": None,
        "excitation.defects": [],
        "speed_kmh": 1e-6,  # standing (the config needs a speed > 0)
        "vehicle.secondary_damping_Ns_per_m": 0.0,
        "vehicle.primary_damping_Ns_per_m": 0.0,
    }
    base.update(over)
    return vtgym.load_scenario("default", **base)


def _free_vibration(sc, dof_offsets: dict, duration=8.0):
    m = vtgym.VerticalModel(sc)
    m.reset()
    for i, d in dof_offsets.items():
        m.X[0, i] += d
    m.A[0] = m.accelerations(m.X[0], m.V[0], 0.0)
    m.first[0] = True
    rec = m.step(int(duration / m.dt), 1)[0]
    return m, rec


def _frequency_from_zero_crossings(t, y):
    y = y - y.mean()
    s = np.signbit(y)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    # linear interpolation of each crossing
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return (len(tc) - 1) / (2 * (tc[-1] - tc[0]))


def test_carbody_bounce_and_pitch_frequencies_match_the_analytic_values():
    """Bounce: car body (Mc/2) on 2 Ksz on the bogies (Mt) on 4 Kpz (wheels fixed by the
    stiff Hertz springs); pitch: Jc/2 with 2 Ksz lc^2 coupled to the bogies' antisymmetric
    bounce. Closed-form 2-DOF frequencies vs zero crossings of the simulated free vibration."""
    sc = _rigid_scenario()
    v = sc.vehicle
    mc, jc, mt = v.carbody_mass_kg / 2, v.carbody_pitch_inertia_kgm2 / 2, v.bogie_mass_kg / 2
    ks, lc = v.secondary_stiffness_N_per_m, v.half_bogie_spacing_m
    # primary in series with the (linearised) Hertz spring under each wheel
    kh = hertz_stiffness(v.static_wheel_load_N, vtgym.VerticalModel(sc).hertz_G)
    kp = 1 / (1 / v.primary_stiffness_N_per_m + 1 / kh)
    f_bounce = _two_dof_frequencies(mc, 2 * mt, 2 * ks, -2 * ks, 2 * ks + 4 * kp)[0]
    f_pitch = _two_dof_frequencies(jc, 2 * mt, 2 * ks * lc**2, 2 * ks * lc, 2 * ks + 4 * kp)[0]
    # sanity: the textbook car bounces near 0.7 Hz, pitches near 0.9 Hz
    assert 0.5 < f_bounce < 1.0 and 0.6 < f_pitch < 1.2
    # velocities (not accelerations, which weight the 5 Hz bogie modes by omega^2) carry
    # the car-body modes' zero crossings cleanly
    vf, vr = K.CHANNELS.index("carbody_vel", 0), K.CHANNELS.index("carbody_vel", 1)
    m, rec = _free_vibration(sc, {0: 5e-3})
    f = _frequency_from_zero_crossings(rec[:, 0], rec[:, vf] + rec[:, vr])
    assert f == pytest.approx(f_bounce, rel=3e-3)
    _, rec = _free_vibration(sc, {1: 5e-4})
    f = _frequency_from_zero_crossings(rec[:, 0], rec[:, vf] - rec[:, vr])
    assert f == pytest.approx(f_pitch, rel=3e-3)
    # and the linearised model's eigenvalues (no time integration) equal the closed form
    omega = np.sort(m.natural_modes()[0]) / (2 * np.pi)
    assert omega[0] == pytest.approx(f_bounce, rel=1e-6)
    assert omega[1] == pytest.approx(f_pitch, rel=1e-6)


def _vehicle_energy(m, X, V, P):
    """Kinetic + elastic + gravity energy of the vehicle, written from the element list."""
    p = m.vehicle_params
    mc, jc, mt, jt, mw = (p[K.V_MC], p[K.V_JC], p[K.V_MT], p[K.V_JT], p[K.V_MW])
    ks, kp, lc, lt, g = p[K.V_KS], p[K.V_KP], p[K.V_LC], p[K.V_LT], p[K.V_G]
    kin = 0.5 * (
        mc * V[0] ** 2
        + jc * V[1] ** 2
        + mt * (V[2] ** 2 + V[4] ** 2)
        + jt * (V[3] ** 2 + V[5] ** 2)
        + mw * np.sum(V[6:10] ** 2)
    )
    e = 0.0
    for j, l in ((0, lc), (1, -lc)):
        e += 0.5 * ks * (X[2 + 2 * j] - (X[0] - l * X[1])) ** 2
    for i in range(4):
        j, l = i // 2, (lt if i % 2 == 0 else -lt)
        e += 0.5 * kp * (X[6 + i] - (X[2 + 2 * j] - l * X[3 + 2 * j])) ** 2
    # Hertz: integral of P d(delta) = (2/5) G P^(5/3); gravity: -M g Z (Z down)
    e += np.sum(0.4 * m.hertz_G * P ** (5 / 3))
    e -= g * (mc * X[0] + mt * (X[2] + X[4]) + mw * np.sum(X[6:10]))
    return kin + e


def test_energy_is_conserved_with_damping_off():
    sc = _rigid_scenario()
    m, _ = _free_vibration(sc, {}, duration=0.0)
    P_static = m.last[0, K.CHANNELS.slice("wheel_rail_force")]
    E_static = _vehicle_energy(m, m.X[0].copy(), m.V[0].copy(), P_static)
    drifts = []
    for dt in (1e-4, 5e-5):
        sc_dt = sc.replace(**{"numerics.dt_s": dt})
        m = vtgym.VerticalModel(sc_dt)
        m.reset()
        m.X[0, 0] += 5e-3  # car body 5 mm down, a wheelset kicked
        m.V[0, 6] += 0.02
        m.first[0] = True
        m.A[0] = m.accelerations(m.X[0], m.V[0], 0.0)
        P = np.zeros(4)
        m.forces(m.X[0], m.V[0], 0.0, out_P=P)
        E0 = _vehicle_energy(m, m.X[0], m.V[0], P)
        energies = []
        for _ in range(40):
            m.step(int(0.05 / dt), 0)
            P = m.last[0, K.CHANNELS.slice("wheel_rail_force")]
            energies.append(_vehicle_energy(m, m.X[0], m.V[0], P))
        excursion = E0 - E_static  # the energy put in by the perturbation
        drifts.append(np.max(np.abs(np.array(energies) - E0)) / excursion)
    assert drifts[0] < 1e-3, drifts
    assert drifts[1] < drifts[0] / 2.5  # the error shrinks like dt^2


def test_energy_is_conserved_on_the_elastic_track_with_damping_off():
    """Vehicle + ballasted track at rest (v = 0), every damper off, perturbed: kinetic +
    elastic + gravity energy stays constant. The track's elastic energy is 1/2 u^T K u with
    K assembled from the element list (track.track_matrices), the contact's is
    (2/5) G P^(5/3) + 1/2 r P^2 (Hertz in series with the residual rail flexibility)."""
    from vtgym.physics.track import track_matrices

    zero_c = {
        f"track.{k}": 0.0
        for k in (
            "pad_damping_Ns_per_m",
            "ballast_damping_Ns_per_m",
            "ballast_shear_damping_Ns_per_m",
            "subgrade_damping_Ns_per_m",
        )
    }
    sc = vtgym.load_scenario(
        "default",
        **{
            "excitation.spectrum": None,
            "excitation.defects": [],
            "speed_kmh": 1e-6,  # standing (the config needs a speed > 0)
            "vehicle.secondary_damping_Ns_per_m": 0.0,
            "vehicle.primary_damping_Ns_per_m": 0.0,
            **zero_c,
        },
    )
    m = vtgym.VerticalModel(sc)
    mass_t, K_t, _ = track_matrices(m.track)
    track = slice(K.N_VEHICLE_DOF, m.n_dof)
    s_w = m.s_offset - m.wheel_offsets
    r_w = m.residual_flexibility_at(s_w)

    def energy(X, V, P):
        e = _vehicle_energy(m, X, V, P)
        u, du = X[track], V[track]
        return e + 0.5 * du @ (mass_t * du) + 0.5 * u @ K_t @ u + 0.5 * np.sum(r_w * P**2)

    m.reset()
    m.X[0, 0] += 5e-3
    m.V[0, 6] += 0.05
    m.first[0] = True
    m.A[0] = m.accelerations(m.X[0], m.V[0], 0.0)
    P = np.zeros(4)
    m.forces(m.X[0], m.V[0], 0.0, out_P=P)
    E0 = energy(m.X[0], m.V[0], P)
    X_static = m.static_equilibrium(0.0)
    P_s = m.static_wheel_forces()
    excursion = E0 - energy(X_static, np.zeros(m.n_dof), P_s)
    es = []
    for _ in range(20):
        m.step(500, 0)
        es.append(energy(m.X[0], m.V[0], m.last[0, K.CHANNELS.slice("wheel_rail_force")]))
    drift = np.max(np.abs(np.array(es) - E0)) / excursion
    assert drift < 5e-3, drift
