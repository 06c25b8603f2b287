"""The spatial model's curve frames (issue 33): each body's coordinates follow the track at
its own position, a frame rolled by the cant about the track's centre line at rail level.

* The bump stops, the yaw dampers and the recorded strokes act on the bodies' relative
  displacement in the curve, the frames' offsets included: ~0 at the balance speed (on the
  DOF alone the chord offset l^2 / 2R read as stroke), linear in the cant excess until the
  stop's clearance; the quasi-static balance (sum of the lateral wheel-rail forces = M a_u)
  unchanged.
* The frames are exact to first order: lateral offset and force with each body's height,
  the cant's kinks as impulses that do not depend on where the steps fall, the cant rate in
  the frames' rates, the gyroscopic moments from absolute rates; through a cant ramp the
  secondary stroke matches an independent inertial model (absolute coordinates, no moving
  frames) integrated with scipy's solve_ivp.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import vtgym
from vtgym import load_scenario
from vtgym.physics import make_model
from vtgym.physics.spatial import kernels as K
from vtgym.physics.spatial.vehicle import (
    N_BODY_DOF,
    PITCH,
    ROLL,
    WHEELSET1,
    YAW,
    Y,
)

G = 9.81
HALF_SPACING = 0.75  # the curve's rail half-spacing b (standard gauge)


def _curve(radius_m, cant_mm, transition_m, speed_kmh, start_m=20.0, circular_m=600.0,
           track="rigid"):
    """The curve preset on the spatial model: no irregularity, one curve to the right."""
    return load_scenario("curve", track=track, model="spatial", speed_kmh=speed_kmh,
                         **{"excitation.spectrum": None, "excitation.defects": [],
                            "curve.radius_m": radius_m, "curve.cant_mm": cant_mm,
                            "curve.start_m": start_m, "curve.transition_in_m": transition_m,
                            "curve.circular_m": circular_m,
                            "curve.transition_out_m": transition_m})


def _speed_for(a_u, radius_m, cant_mm):
    """Speed (m/s) at which a_u = v^2 / R cos(phi) - g sin(phi) in the circle."""
    phi = math.asin(cant_mm * 1e-3 / (2 * HALF_SPACING))
    return math.sqrt(radius_m * (a_u + G * math.sin(phi)) / math.cos(phi))


def _model_on(cfg):
    m = make_model(cfg, check_stability=False)
    m.set_excitation(cfg, seed=0)
    return m


# --------------------------------------------------------------------------- strokes
@pytest.mark.slow
def test_strokes_are_relative_displacements_in_the_curve_and_the_balance_holds():
    """R 1500 m, 150 mm cant, rigid track. In the circle the secondary lateral stroke is
    the car body's track-plane load over the lateral springs, m_c (-a_u) / (4 k_y): ~0 at
    the balance speed (it read 26.9 mm there, the chord offset l^2 / 2R, when taken on the
    DOF alone), linear in the cant excess, and held at the bump stop's real clearance
    (40 mm plus the stop's own deflection) beyond it; the lateral wheel-rail forces add up
    to -M a_u on the rails; the lateral accelerometers read a_u and the bodies' lean."""
    R, h = 1500.0, 150.0
    base = _curve(R, h, 60.0, 100.0)
    v_cfg = base.vehicle
    sp = v_cfg.spatial
    mass = v_cfg.carbody_mass_kg + 2 * v_cfg.bogie_mass_kg + 4 * v_cfg.wheelset_mass_kg
    k_lat = 4 * sp.secondary_lateral_stiffness_N_per_m  # two springs at each bogie
    gap, k_stop = sp.lateral_bump_stop_clearance_m, sp.lateral_bump_stop_stiffness_N_per_m
    strokes = {}
    for a_u in (0.0, -0.25, -0.5, -0.9):
        v = _speed_for(a_u, R, h)
        cfg = base.replace(speed_kmh=v * 3.6)
        circle_from = 20.0 + 60.0 + 2 * 10.2 + 40.0  # the whole vehicle in, sway settled
        r = vtgym.simulate(cfg, duration=(circle_from + 100.0) / v, seed=0)
        circle = r.x_lead > circle_from
        assert circle.sum() > 100
        s = r.secondary_lateral_stroke[circle].mean(axis=0)
        strokes[a_u] = s
        load = v_cfg.carbody_mass_kg * (-a_u)  # on the car body, towards +y (inner rail)
        if load <= k_lat * gap:
            expected = load / k_lat
        else:  # the stops (one per bogie) take the rest beyond their clearance
            expected = gap + (load - k_lat * gap) / (k_lat + 2 * k_stop)
        # measured: 0: -0.49 / -0.08 mm; -0.25: 13.85 / 14.16 (14.17); -0.5: 28.25 / 28.50
        # (28.33); (the front bogie's flange contact at -9.6 mm leaves a little sway)
        assert s == pytest.approx([expected, expected], abs=1e-3 + 0.03 * abs(expected))
        H = r.axle_lateral_force.sum(axis=1)[circle].mean()  # on the rails
        assert H == pytest.approx(-mass * a_u, abs=150.0 + 0.01 * abs(mass * a_u))
        # the accelerometers read a_u, more by the bodies' lean (-g phi): measured 1.21 a_u
        # on the car body, 1.12 a_u on the bogies (-0.5: -0.605, -0.564 m/s^2); the
        # channels relative to the track ~0 (within the residual sway)
        for meter, most in ((r.carbody_lateral_accelerometer, 1.5),
                            (r.bogie_lateral_accelerometer, 1.25)):
            got = meter[circle].mean(axis=0) / (a_u if a_u else 1.0)
            assert np.all(got > (1.0 if a_u else -0.02) - 0.02)
            assert np.all(got < (most if a_u else 0.02) + 0.02)
        assert np.all(np.abs(r.carbody_lateral_acc[circle].mean(axis=0)) < 0.03)
        assert np.all(np.abs(r.bogie_lateral_acc[circle].mean(axis=0)) < 0.03)
    # linear in the cant excess below the clearance: twice the excess, twice the stroke
    assert strokes[-0.5] == pytest.approx(2 * strokes[-0.25], rel=0.04)
    # beyond it the stop holds the car body within a millimetre of its clearance
    assert np.all(strokes[-0.9] < gap + 1e-3)
    assert np.all(strokes[-0.9] > gap - 1e-3)


def test_yaw_dampers_see_the_bogies_yaw_relative_to_the_car_body_in_a_transition():
    """In a transition curve the track frames at the bogies turn relative to the car body's
    at V lc kappa' (the bogie yaws relative to the car body as the curvature grows), so
    each Maxwell yaw damper (hs_passenger's) is stroked at +-d V lc kappa' and its force
    settles near the damper law's value there; on the DOF rates alone it stayed ~0."""
    R, h, L, speed_kmh = 1500.0, 150.0, 60.0, 120.0
    cfg = _curve(R, h, L, speed_kmh)
    m = _model_on(cfg)
    m.reset()
    v = speed_kmh / 3.6
    sp = cfg.vehicle.spatial
    lc = cfg.vehicle.half_bogie_spacing_m
    rate = sp.yaw_damper_half_spacing_m * v * lc / (R * L)
    f_law = float(K._yaw_damper_law(rate, sp.yaw_damper_damping_Ns_per_m,
                                    sp.yaw_damper_saturation_force_N))
    # both bogies well inside the transition (20 .. 80 m): the leading wheelset at 60 m
    m.step(int(round((60.0 - m.x_lead[0]) / (v * m.dt))), 0)
    f = m.damper_force[0]  # bogie 1 left, right, bogie 2 left, right
    # measured: -5.57, 5.57, 5.46, -5.46 kN against 5.58 kN
    assert np.abs(f) == pytest.approx(np.full(4, f_law), rel=0.1)
    assert f[0] == pytest.approx(-f[1], rel=0.01) and f[2] == pytest.approx(-f[3], rel=0.01)
    assert f[0] * f[2] < 0  # front and rear bogies turn opposite ways against the car body


# --------------------------------------------------------------------------- frame kernels
def _ramp_model(speed_kmh=300.0, cant_mm=150.0, L=100.0, start_m=20.0):
    v = speed_kmh / 3.6
    phi = math.asin(cant_mm * 1e-3 / (2 * HALF_SPACING))
    R = v * v / (G * math.tan(phi))
    cfg = _curve(R, cant_mm, L, speed_kmh, start_m=start_m, circular_m=400.0)
    return cfg, _model_on(cfg), v, R


def _cant_rate(cfg, x):
    """d theta / dx (rad/m) on the transition in (closed form), 0 elsewhere."""
    c = cfg.curve
    k = c.cant_mm * 1e-3 / (2 * HALF_SPACING)
    s = x - c.start_m
    if not 0.0 <= s < c.transition_in_m:
        return 0.0
    w = s / c.transition_in_m
    return k / c.transition_in_m / math.sqrt(1.0 - (k * w) ** 2)


@pytest.mark.parametrize("kink", ["tangent to transition", "transition to circle"])
def test_the_cant_kinks_impulse_does_not_depend_on_where_the_steps_fall(kink):
    """theta'' is a Dirac at each kink of the cant ramp. Summed over the integrator's steps
    (h = V dt), the frame's roll acceleration gives each body the impulse V (jump in
    theta') whatever the steps' phase against the kink and the grid, on the tangent side of
    the first kink too; its lateral part is the body's height times it (m H / I of the
    roll part); the yaw acceleration's sum is V (jump in kappa) likewise."""
    cfg, m, v, R = _ramp_model()
    veh, exc = m._run_vehicle(0), m._run_excitation(0)
    dt = m.dt
    h = v * dt
    c = cfg.curve
    x_kink = c.start_m if kink.startswith("tangent") else c.start_m + c.transition_in_m
    rate_jump = (_cant_rate(cfg, x_kink + 1e-6) - _cant_rate(cfg, x_kink - 1e-6))
    kappa_rate = 1.0 / (R * c.transition_in_m)  # on the window's ramp side (40 steps)
    b = 1  # the front bogie
    base = N_BODY_DOF * b
    impulses = []
    for phase in (0.0, 0.13, 0.5, 0.77, 0.999):
        roll = lateral = yaw = 0.0
        for n in range(-40, 40):
            xb = x_kink + (n + phase) * h
            x_centre = xb - veh.body_x[b]
            A = np.zeros(m.n_dof)
            A0 = np.zeros(m.n_dof)
            K._body_loads(A, veh, exc, x_centre, v, h)
            K._body_loads(A0, veh, exc, x_centre, v, 0.0)  # without the frame's rotation
            d = (A - A0)[base:base + N_BODY_DOF]
            roll += -d[ROLL] / veh.mass[base + ROLL] * dt
            lateral += -d[Y] / (veh.body_mass[b] * veh.body_height[b]) * dt
            yaw += -d[YAW] / veh.mass[base + YAW] * dt
        impulses.append((roll, lateral, yaw))
    for roll, lateral, yaw in impulses:
        # (the cant's own curvature, asin of a linear ramp, adds ~3e-5 over the window)
        assert roll == pytest.approx(v * rate_jump, rel=1e-4)
        assert roll == pytest.approx(impulses[0][0], rel=1e-5)  # whatever the phase
        assert lateral == pytest.approx(roll, rel=1e-9)
        # the yaw acceleration is a step, not a Dirac: its sum over the window is
        # V kappa' times the window's run on the ramp side (40 steps, within half a step)
        assert yaw == pytest.approx(v * kappa_rate * 40 * h, rel=0.015)


@pytest.mark.slow
def test_a_ramp_run_does_not_depend_on_where_the_steps_fall():
    """The same 150 mm / 100 m ramp at 300 km/h, its start moved by 0.37 and 0.71 of a
    step's run: the front secondary stroke and the leading wheel's load, read at the same
    track position, agree (measured: 0.002 / 0.004 mm of a 25.3 mm swing, 0.26 / 0.42 kN;
    the frames sampled by the steps had given 0.004 / 0.38 mm of 6.1 mm and 2.7 / 4.5 kN)."""
    speed_kmh, cant_mm, L = 300.0, 150.0, 100.0
    v = speed_kmh / 3.6
    R = v * v / (G * math.tan(math.asin(cant_mm * 1e-3 / (2 * HALF_SPACING))))
    runs = []
    for phase in (0.0, 0.37, 0.71):
        start = 20.0 + phase * v * 1e-4
        cfg = _curve(R, cant_mm, L, speed_kmh, start_m=start, circular_m=500.0)
        assert cfg.numerics.dt_s == 1e-4
        r = vtgym.simulate(cfg, duration=1.6, seed=0, record_hz="physics")
        runs.append((r.x_lead - (start - 20.0), r.secondary_lateral_stroke[:, 0],
                     r.wheel_rail_force[:, 0, 0]))
    x0, stroke0, load0 = runs[0]
    swing = stroke0.max() - stroke0.min()
    assert swing > 0.02
    for x, stroke, load in runs[1:]:
        assert np.abs(np.interp(x0, x, stroke) - stroke0).max() < 1e-3 * swing
        assert np.abs(np.interp(x0, x, load) - load0).max() < 1e3


def test_frames_roll_about_the_centre_line_at_rail_level_with_the_cant_rate():
    """With the car body on the tangent and its front bogie and leading wheelsets in the
    cant ramp, each of those frames is rolled by theta(x_b) relative to the car body's,
    about the rail-level centre line: lateral offset theta H_b beyond the centre line's own
    (H_b the height above the rail: 0.60 m bogie, 0.46 m wheelset); the frames' rates
    carry the cant rate V theta'(x_b) (it was left out), laterally H_b times it."""
    cfg, m, v, R = _ramp_model()
    veh, exc = m._run_vehicle(0), m._run_excitation(0)
    x_centre = cfg.curve.start_m - 2.0  # the car body's centre 2 m before the ramp
    pose = np.zeros((K.N_BODIES, 3))
    pose_rate = np.zeros((K.N_BODIES, 3))
    K.frame_pose(x_centre, veh, exc, pose, pose_rate, v, v * m.dt)
    pose0 = np.zeros_like(pose)
    rate0 = np.zeros_like(pose_rate)
    K.frame_pose(x_centre, veh, exc, pose0, rate0, v, 0.0)  # no cant rate
    assert veh.body_height[1] == pytest.approx(0.5975)  # 0.4575 + 0.14
    for b in (1, 3, 4):  # front bogie, wheelsets 1 and 2: in the ramp
        xb = x_centre + veh.body_x[b]
        assert xb > cfg.curve.start_m
        th = math.asin(cfg.curve.cant_mm * 1e-3 / (2 * HALF_SPACING)
                       * (xb - cfg.curve.start_m) / cfg.curve.transition_in_m)
        assert pose[b, 1] == pytest.approx(th, rel=1e-6)
        # the centre line's offset alone: the cubic's Y(x_b) (x_c on the tangent)
        s = xb - cfg.curve.start_m
        y_line = s ** 3 / (6 * R * cfg.curve.transition_in_m)
        assert pose[b, 0] - th * veh.body_height[b] == pytest.approx(y_line, rel=2e-3)
        assert pose_rate[b, 1] == pytest.approx(v * _cant_rate(cfg, xb), rel=1e-5)
        assert pose_rate[b, 0] - rate0[b, 0] == pytest.approx(
            veh.body_height[b] * pose_rate[b, 1], rel=1e-9)
    for b in (0, 2, 5, 6):  # the car body and the rear: on the tangent
        assert pose[b, 1] == 0.0 and pose_rate[b, 1] == 0.0


def test_gyroscopic_moments_use_the_absolute_roll_and_yaw_rates():
    """A wheelset spinning at omega = V / r0 on a cant ramp rolls with the track at
    V theta': the gyroscopic yaw moment I_spin omega V theta' acts with the DOF at rest, as
    the roll moment -I_spin omega V kappa does in a curve."""
    cfg, m, v, R = _ramp_model()
    veh, con, exc = m._run_vehicle(0), m._contacts[m.contact_variant[0]], m._run_excitation(0)
    i = 0
    x_w = cfg.curve.start_m + 30.0
    x_lead = x_w  # the leading wheelset
    A = np.zeros(m.n_dof)
    K._wheelset_gyroscopic(np.zeros(m.n_dof), A, x_lead, v, veh, con, exc, v * m.dt)
    base = N_BODY_DOF * (WHEELSET1 + i)
    spin = veh.params[K.P_SPIN_INERTIA]
    omega = v / con.r0
    kappa = (x_w - cfg.curve.start_m) / (R * cfg.curve.transition_in_m)
    assert A[base + YAW] == pytest.approx(spin * omega * v * _cant_rate(cfg, x_w), rel=1e-5)
    assert A[base + ROLL] == pytest.approx(-spin * omega * v * kappa, rel=1e-6)
    assert A[base + PITCH] == 0.0


# --------------------------------------------------------------------------- inertial model
def _ramp_geometry(x, s0, L, R, cant_m):
    """A right curve's transition and circle in closed form: (Y, Psi, kappa, theta, theta')
    at running distance x; Y the centre line's lateral position in the fixed frame of the
    tangent before it (small angles)."""
    s = np.asarray(x, float) - s0
    u = np.clip(s, 0.0, L)
    after = np.maximum(s - L, 0.0)
    w = u / L
    kappa = w / R
    psi = u * u / (2 * R * L) + after / R
    Y = u ** 3 / (6 * R * L) + (L / (2 * R)) * after + after ** 2 / (2 * R)
    k = cant_m / (2 * HALF_SPACING)
    theta = np.arcsin(k * w)
    dtheta = np.where((s >= 0) & (s < L), k / L / np.sqrt(1 - (k * w) ** 2), 0.0)
    return Y, psi, kappa, theta, dtheta


def _inertial_strokes(cfg, t_rec, ws_y, ws_yaw, speed, s0, L, R, cant_m):
    """The secondary lateral strokes (front, rear) of an independent model: car body and
    two bogies in lateral, roll and yaw in ABSOLUTE coordinates (the fixed frame of the
    tangent before the curve, small angles), on the vehicle config's suspension (linear
    springs and dampers, anti-roll bars, Maxwell yaw dampers with their saturating law,
    lateral bump stops), the wheelsets prescribed: each on the track's centre line, rolled
    by the cant about it at rail level (its centre r0 above), yawed with the heading, plus
    its offsets relative to the track as the spatial run recorded them (lateral, yaw; the
    wheel-rail contact is not what is tested here). No moving frames: the centripetal,
    the kinks' impulses and the frames' offsets come out of the absolute motion. The load
    of each body is the linear model's: its weight's component in the track plane at its
    position, m g sin(theta(x_b)) (vertical and pitch motions decouple)."""
    v = cfg.vehicle
    sp = v.spatial
    lc, lt, r0 = v.half_bogie_spacing_m, v.half_wheelbase_m, v.wheel_radius_m
    height = {0: r0 + sp.bogie_cg_above_axle_m + sp.secondary_above_bogie_cg_m
              + sp.carbody_cg_above_secondary_m,
              1: r0 + sp.bogie_cg_above_axle_m, 2: r0 + sp.bogie_cg_above_axle_m}
    x_body = {0: 0.0, 1: lc, 2: -lc}
    x_ws = [lc + lt, lc - lt, -lc + lt, -lc - lt]
    z_sec = r0 + sp.bogie_cg_above_axle_m + sp.secondary_above_bogie_cg_m
    mass = np.array([v.carbody_mass_kg, sp.carbody_roll_inertia_kgm2,
                     sp.carbody_yaw_inertia_kgm2] + [v.bogie_mass_kg, sp.bogie_roll_inertia_kgm2,
                                                     sp.bogie_yaw_inertia_kgm2] * 2)
    n_q, n_w = 9, 12  # (y, phi, psi) of car body, bogies; of the four wheelsets

    def point(body, x_e, s_e, z_e, axis):
        """Rows over (q, w) of the absolute displacement along ``axis`` of the point at
        (x_e from the vehicle centre, s_e lateral, z_e above the rail) of ``body``."""
        rq, rw = np.zeros(n_q), np.zeros(n_w)
        if isinstance(body, str):
            i = int(body[1:])
            r, base, xc, hc = rw, 3 * i, x_ws[i], r0
        else:
            r, base, xc, hc = rq, 3 * body, x_body[body], height[body]
        if axis == 1:  # lateral: y + psi a - phi h, h = -(z_e - H) the offset down
            r[base] += 1.0
            r[base + 2] += x_e - xc
            r[base + 1] += z_e - hc
        elif axis == 2:  # vertical: phi s
            r[base + 1] += s_e
        else:  # longitudinal: -psi s
            r[base + 2] -= s_e
        return rq, rw

    elements = []  # (lower, upper, x, side, height, axis, k, c)
    for i in range(4):
        for s in (-1.0, 1.0):
            for axis, k, c in ((0, sp.primary_longitudinal_stiffness_N_per_m,
                                sp.primary_longitudinal_damping_Ns_per_m),
                               (1, sp.primary_lateral_stiffness_N_per_m,
                                sp.primary_lateral_damping_Ns_per_m),
                               (2, v.primary_stiffness_N_per_m, v.primary_damping_Ns_per_m)):
                elements.append((f"w{i}", 1 + i // 2, x_ws[i], s * sp.primary_half_spacing_m,
                                 r0, axis, k, c))
    for j in (1, 2):
        for s in (-1.0, 1.0):
            for axis, k, c in ((0, sp.secondary_longitudinal_stiffness_N_per_m, 0.0),
                               (1, sp.secondary_lateral_stiffness_N_per_m,
                                sp.secondary_lateral_damping_Ns_per_m),
                               (2, v.secondary_stiffness_N_per_m, v.secondary_damping_Ns_per_m)):
                elements.append((j, 0, x_body[j], s * sp.secondary_half_spacing_m, z_sec,
                                 axis, k, c))
    Gq = np.zeros((len(elements), n_q))
    Gw = np.zeros((len(elements), n_w))
    for n, (lower, upper, x_e, s_e, z_e, axis, _, _) in enumerate(elements):
        uq, uw = point(upper, x_e, s_e, z_e, axis)
        lq, lw = point(lower, x_e, s_e, z_e, axis)
        Gq[n], Gw[n] = uq - lq, uw - lw
    k_el = np.array([e[6] for e in elements])
    c_el = np.array([e[7] for e in elements])
    d_yaw = sp.yaw_damper_half_spacing_m
    yaw_rows = np.array([point(0, x_body[j], s * d_yaw, z_sec, 0)[0]
                         - point(j, x_body[j], s * d_yaw, z_sec, 0)[0]
                         for j in (1, 2) for s in (-1.0, 1.0)])
    stroke_rows = np.array([point(0, x_body[j], 0.0, z_sec, 1)[0]
                            - point(j, x_body[j], 0.0, z_sec, 1)[0] for j in (1, 2)])
    k_ar = sp.anti_roll_stiffness_Nm_per_rad
    k_s, c_yaw = sp.yaw_damper_series_stiffness_N_per_m, sp.yaw_damper_damping_Ns_per_m
    f_sat = sp.yaw_damper_saturation_force_N
    gap, k_stop = sp.lateral_bump_stop_clearance_m, sp.lateral_bump_stop_stiffness_N_per_m
    ws_y_rate = np.gradient(ws_y, t_rec, axis=0)
    ws_yaw_rate = np.gradient(ws_yaw, t_rec, axis=0)

    def wheelsets(t):
        w, wd = np.zeros(n_w), np.zeros(n_w)
        for i in range(4):
            x = speed * t - (x_ws[0] - x_ws[i])
            Y, psi, kappa, th, dth = _ramp_geometry(x, s0, L, R, cant_m)
            y_rel = np.interp(t, t_rec, ws_y[:, i])
            psi_rel = np.interp(t, t_rec, ws_yaw[:, i])
            w[3 * i:3 * i + 3] = (Y + th * r0 + y_rel, th, psi + psi_rel)
            wd[3 * i:3 * i + 3] = (speed * (psi + dth * r0) + np.interp(t, t_rec,
                                                                        ws_y_rate[:, i]),
                                   speed * dth,
                                   speed * kappa + np.interp(t, t_rec, ws_yaw_rate[:, i]))
        return w, wd

    def rhs(t, state):
        q, qd, f_yaw = state[:n_q], state[n_q:2 * n_q], state[2 * n_q:]
        w, wd = wheelsets(t)
        Q = -Gq.T @ (k_el * (Gq @ q + Gw @ w) + c_el * (Gq @ qd + Gw @ wd))
        for j in (1, 2):  # anti-roll bars
            moment = k_ar * (q[1] - q[3 * j + 1])
            Q[1] -= moment
            Q[3 * j + 1] += moment
        r = np.minimum(np.abs(f_yaw) / f_sat, 0.999)  # Maxwell yaw dampers
        damper_rate = f_yaw / np.sqrt(1.0 - r * r) / c_yaw
        Q -= yaw_rows.T @ f_yaw
        d = stroke_rows @ q  # bump stops
        f_stop = np.where(d > gap, k_stop * (d - gap),
                          np.where(d < -gap, k_stop * (d + gap), 0.0))
        Q -= stroke_rows.T @ f_stop
        x_c = speed * t - x_ws[0]
        for b in (0, 1, 2):
            th = _ramp_geometry(x_c + x_body[b], s0, L, R, cant_m)[3]
            Q[3 * b] += mass[3 * b] * G * math.sin(float(th))
        return np.concatenate([qd, Q / mass, k_s * (yaw_rows @ qd - damper_rate)])

    sol = solve_ivp(rhs, (t_rec[0], t_rec[-1]), np.zeros(2 * n_q + 4), method="RK45",
                    t_eval=t_rec, max_step=2e-3, rtol=1e-7, atol=1e-10)
    assert sol.success
    q = sol.y[:n_q].T
    # a lateral accelerometer at the car body's centre of gravity: the specific force along
    # the body's lateral axis, y'' - g sin(phi) (absolute acceleration and roll)
    y_acc = np.array([rhs(t, sol.y[:, k])[n_q] for k, t in enumerate(t_rec)])
    return q @ stroke_rows.T, y_acc - G * np.sin(q[:, 1])


@pytest.mark.slow
def test_a_cant_ramp_matches_an_independent_inertial_model():
    """150 mm over a 100 m transition at 300 km/h on the balance radius (7043 m), rigid
    track: the secondary lateral strokes of the spatial model (moving frames) against the
    independent inertial model's, through the ramp and its two kinks and 60 m on, and the
    car body's lateral accelerometer against the inertial model's specific force. The
    stroke swings ~40 mm, driven by the track's roll about the rail-level centre line; the
    frames rolled about each body's own centre of gravity had given 12.69 mm where this
    inertial model gives 41.8 (the issue's measurement: 12.9 against 37.6)."""
    speed_kmh, cant_mm, L, s0 = 300.0, 150.0, 100.0, 20.0
    v = speed_kmh / 3.6
    phi = math.asin(cant_mm * 1e-3 / (2 * HALF_SPACING))
    R = v * v / (G * math.tan(phi))
    cfg = _curve(R, cant_mm, L, speed_kmh, start_m=s0, circular_m=2000.0)
    r = vtgym.simulate(cfg, duration=(s0 + L + 2 * 10.2 + 60.0) / v, seed=0, record_hz=2000)
    assert r.x_lead[0] == pytest.approx(v * r.t[0], abs=1e-9)
    frames = r.secondary_lateral_stroke
    inertial, accelerometer = _inertial_strokes(cfg, r.t, r.wheelset_lateral_disp,
                                                r.wheelset_yaw, v, s0, L, R, cant_mm * 1e-3)
    for j in range(2):
        a, b = frames[:, j], inertial[:, j]
        swing = b.max() - b.min()
        # measured: front 41.59 vs 41.26 mm, rear 38.53 vs 38.31; |difference| <= 0.38 mm
        assert swing > 0.03
        assert a.max() - a.min() == pytest.approx(swing, rel=0.05)
        assert np.abs(a - b).max() < 0.05 * swing
    # what the car body's accelerometer reads, against the inertial model's; the kinks'
    # Dirac in the frame coordinates does not reach the channels (it had: 85 m/s^2 in the
    # lateral and 34 rad/s^2 in the roll acceleration on the curve preset)
    meter = r.carbody_lateral_accelerometer[:, 0]
    rms = np.sqrt(np.mean(accelerometer ** 2))
    # measured: RMS 0.452 m/s^2 (peak 0.87, the car body's sway after the ramp), the
    # difference's RMS 0.007 and peak 0.038 m/s^2
    assert rms > 0.2
    assert np.sqrt(np.mean((meter - accelerometer) ** 2)) < 0.05 * rms
    assert np.abs(meter - accelerometer).max() < 0.1 * np.abs(accelerometer).max()
    # the channels relative to the track are smooth too (peaks 1.02 m/s^2, 0.24 rad/s^2:
    # that sway)
    assert np.abs(r.carbody_lateral_acc).max() < 2.0
    assert np.abs(r.carbody_roll_acc).max() < 1.0
