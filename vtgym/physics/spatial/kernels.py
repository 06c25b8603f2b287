"""Compiled physics of the spatial model: the 35-DOF vehicle on two rails, wheel-rail contact
from tables with creep, curves; Zhai's explicit stepping (the shared ``zhai_update``).

Frame (see ``vehicle.py``): x forward, y towards the RIGHT rail, z DOWN; each body's
coordinates are measured in a frame that follows the track centre line at the body's own
position (heading Psi(x), lateral position Y(x), cant angle theta(x), positive lowering the
right rail). So on a curve the suspension sees the geometric offsets of those frames
(``frame_pose``), each body the centripetal acceleration V^2 kappa and the gravity
component g sin(theta) in its frame, and the frame's angular accelerations.

Contact (``vtgym.contact``): one wheel table over (lateral offset, roll) relative to the
rail serves both wheels (the left in its mirrored side frame); per wheel and contact
point: the vertical gap at the pose, Hertz normal force from the normal penetration and the
principal curvatures, creepages from the wheel's and the rail's velocities, creep forces
from the chosen law; their resultant acts on the wheelset (and, reversed, on the rail).

Recorded channels are in the user's convention: vertical positive UP, lateral positive
towards the right rail, contact forces positive in compression; :data:`CHANNELS`.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ...contact.creep import creep_forces_nb, creepages_nb, kalker_tuple_nb
from ...contact.geometry import (
    F_ANGLE,
    F_GAP,
    F_RADIUS,
    F_RAIL_CURV,
    F_WHEEL_CURV,
    F_WHEEL_SLOPE,
    F_X,
    F_Y,
    F_Z,
    N_FIELDS,
    NO_CONTACT,
    wheel_contact_from_table,
)
from ...contact.hertz import hertz_penetration_nb
from ..base import Channel, ChannelLayout
from ..bundle import register_batch_kernels
from ..byref import by_reference, dereference
from ..folding import (
    GRP_DISPLACEMENT,
    GRP_FORCE,
    GRP_RATE,
    add_class_forces,
    class_sums,
    gather_lanes,
    grp_offset,
    new_fold_scratch,
    scatter_lanes,
)
from ..integrator import zhai_step
from ..lanes import lane_axpy_many, lane_sums_many
from ..vertical.kernels import (
    _contact_force,
    _foundation_defect,
    _wheel_position,
    banded_forces,
    csr_row_dot,
)
from .track import basis_values
from .vehicle import CARBODY, N_BODY_DOF, N_VEHICLE_DOF, PITCH, ROLL, WHEELSET1, YAW, Y, Z

N_BODIES = 7
N_WHEELSETS = 4
N_ACTUATORS = 6
LEFT, RIGHT = 0, 1
RAIL_LEFT_Z, RAIL_RIGHT_Z, RAIL_LEFT_Y, RAIL_RIGHT_Y = range(4)  # excitation rows

CHANNELS = ChannelLayout([
    Channel("t", (), "s", "time"),
    Channel("x_lead", (), "m", "leading wheelset's distance from its start"),
    Channel("carbody_acc", (), "m/s^2", "car-body centre vertical acceleration (up +)"),
    Channel("carbody_acc_front", (), "m/s^2", "car body above the front bogie, vertical (up +)"),
    Channel("carbody_acc_rear", (), "m/s^2", "car body above the rear bogie, vertical (up +)"),
    Channel("carbody_lateral_acc", (3,), "m/s^2",
            "car-body lateral acceleration in the track plane relative to the track's own "
            "(curves: its centripetal acceleration and gravity's track-plane component, a_u, "
            "left out; the cant's roll about the rail-level centre line in), at the centre "
            "of gravity's height: centre, above the front and the rear bogie (towards the "
            "right rail +); the ride metrics and the observations use it; what an "
            "accelerometer reads: carbody_lateral_accelerometer"),
    Channel("carbody_lateral_accelerometer", (3,), "m/s^2",
            "what a lateral accelerometer on the car body reads (same points): the specific "
            "force along the body's lateral axis, a_u of the curve and the gravity tilt "
            "-g phi of the body's roll relative to the track included (towards the right "
            "rail +)"),
    Channel("carbody_roll_acc", (), "rad/s^2",
            "car-body absolute roll acceleration (right side down +; a cant ramp's roll "
            "included)"),
    Channel("carbody_pitch_acc", (), "rad/s^2", "car-body pitch acceleration (nose up +)"),
    Channel("carbody_yaw_acc", (), "rad/s^2", "car-body yaw acceleration (nose right +)"),
    Channel("bogie_acc", (2,), "m/s^2", "bogie vertical accelerations (up +)"),
    Channel("bogie_lateral_acc", (2,), "m/s^2", "bogie lateral accelerations relative to the "
            "track's, as carbody_lateral_acc (right +)"),
    Channel("bogie_lateral_accelerometer", (2,), "m/s^2",
            "what a lateral accelerometer on each bogie frame reads, as "
            "carbody_lateral_accelerometer (right +)"),
    Channel("bogie_yaw_acc", (2,), "rad/s^2", "bogie yaw accelerations (nose right +)"),
    Channel("wheelset_acc", (4,), "m/s^2", "wheelset vertical accelerations (up +)"),
    Channel("wheelset_lateral_disp", (4,), "m", "wheelset lateral displacement (right +)"),
    Channel("wheelset_yaw", (4,), "rad", "wheelset yaw angle (leading end right +)"),
    Channel("wheel_rail_force", (4, 2), "N",
            "vertical wheel-rail force (wheelset, side 0 left 1 right), compression +"),
    Channel("lateral_wheel_rail_force", (4, 2), "N",
            "lateral force of the wheel on the rail (towards the right rail +)"),
    Channel("derailment_coefficient", (4, 2), "-",
            "Q/P: the wheel's outward (flange-side) lateral force over its vertical force"),
    Channel("wheel_unloading", (4, 2), "-", "(P0 - P) / P0 of each wheel"),
    Channel("axle_lateral_force", (4,), "N",
            "wheelset lateral force H = Q_left + Q_right (on the rails, right +)"),
    Channel("rail_disp", (4, 2), "m", "rail vertical displacement under each wheel (up +)"),
    Channel("secondary_stroke", (2,), "m",
            "secondary vertical stroke, car body minus bogie (mean of the sides), from static"),
    Channel("secondary_stroke_rate", (2,), "m/s", "its rate"),
    Channel("secondary_lateral_stroke", (2,), "m", "secondary lateral stroke, car body minus "
            "bogie (right +)"),
    Channel("secondary_lateral_stroke_rate", (2,), "m/s", "its rate"),
    Channel("actuator_force", (6,), "N",
            "actuators: lateral front, rear (car body pushed right +); vertical left front, "
            "right front, left rear, right rear (car body pushed up +)"),
    Channel("carbody_vel", (2,), "m/s", "absolute car-body vertical velocity above each bogie "
            "(up +)", saved=False),
    Channel("bogie_vel", (2,), "m/s", "absolute bogie vertical velocities (up +)", saved=False),
    Channel("carbody_lateral_vel", (2,), "m/s", "car-body lateral velocity above each bogie "
            "relative to the track's, as carbody_lateral_acc (right +)", saved=False),
])
N_CHANNELS = CHANNELS.size
CH_T = CHANNELS.offset("t")
CH_X_LEAD = CHANNELS.offset("x_lead")
CH_CB = CHANNELS.offset("carbody_acc")
CH_CB_FRONT = CHANNELS.offset("carbody_acc_front")
CH_CB_REAR = CHANNELS.offset("carbody_acc_rear")
CH_CB_LAT = CHANNELS.offset("carbody_lateral_acc")
CH_CB_LAT_METER = CHANNELS.offset("carbody_lateral_accelerometer")
CH_CB_ROLL = CHANNELS.offset("carbody_roll_acc")
CH_CB_PITCH = CHANNELS.offset("carbody_pitch_acc")
CH_CB_YAW = CHANNELS.offset("carbody_yaw_acc")
CH_BOGIE = CHANNELS.offset("bogie_acc")
CH_BOGIE_LAT = CHANNELS.offset("bogie_lateral_acc")
CH_BOGIE_LAT_METER = CHANNELS.offset("bogie_lateral_accelerometer")
CH_BOGIE_YAW = CHANNELS.offset("bogie_yaw_acc")
CH_WS = CHANNELS.offset("wheelset_acc")
CH_WS_Y = CHANNELS.offset("wheelset_lateral_disp")
CH_WS_YAW = CHANNELS.offset("wheelset_yaw")
CH_P = CHANNELS.offset("wheel_rail_force")
CH_Q = CHANNELS.offset("lateral_wheel_rail_force")
CH_QP = CHANNELS.offset("derailment_coefficient")
CH_UNLOAD = CHANNELS.offset("wheel_unloading")
CH_H = CHANNELS.offset("axle_lateral_force")
CH_ZR = CHANNELS.offset("rail_disp")
CH_STROKE = CHANNELS.offset("secondary_stroke")
CH_STROKE_RATE = CHANNELS.offset("secondary_stroke_rate")
CH_LAT_STROKE = CHANNELS.offset("secondary_lateral_stroke")
CH_LAT_STROKE_RATE = CHANNELS.offset("secondary_lateral_stroke_rate")
CH_U = CHANNELS.offset("actuator_force")
CH_CBV = CHANNELS.offset("carbody_vel")
CH_BV = CHANNELS.offset("bogie_vel")
CH_CB_LAT_V = CHANNELS.offset("carbody_lateral_vel")

FASTMATH = {"reassoc", "contract", "nsz", "arcp"}

VehicleArrays = namedtuple("VehicleArrays", [
    "K", "C",  # (35, 35) linear suspension (per run: domain randomisation scales them)
    "mass",  # (35,) generalised masses
    "body_mass",  # (7,)
    "body_x",  # (7,) longitudinal positions from the vehicle centre, m (front +)
    "body_height",  # (7,) heights of the centres of gravity above the rail top, m (up +)
    "actuator_rows", "actuator_sign",  # (6, 35), (6,)
    "yaw_damper_rows",  # (4, 35)
    "bump_rows",  # (2, 35)
    "stroke_rows",  # (6, 35): lateral front, rear; vertical left/right front, rear
    "params",  # (N_PARAMS,) scalars, see P_*
])
P_YAW_KS, P_GRAVITY, P_YAW_C, P_YAW_FSAT, P_BUMP_GAP, P_BUMP_K, P_SPIN_INERTIA, \
    P_CENTRE_OFFSET = range(8)
N_PARAMS = 8
# The batch kernels' vehicles: the per-run fields (K, C, mass, body_mass, params) stacked
# over the model's runs, (n_envs, ...); the geometry rows shared; ``run[j]``: the model run
# (the slot) whose vehicle kernel run j uses. ``run_vehicle`` gives kernel run j's
# VehicleArrays (views, so the force routine is compiled once for both callers).
BatchVehicle = namedtuple("BatchVehicle", VehicleArrays._fields + ("run",))

ContactArrays = namedtuple("ContactArrays", [
    "y0", "dy", "phi0", "dphi", "values",  # the wheel table (vtgym.contact.WheelContactTable)
    "r0", "y_ref",  # nominal rolling radius; side-frame lateral position of a centred wheel
    "rail_ref_y", "rail_ref_z",  # side-frame reference point of the rail (top of centre line)
    "hertz_table", "kalker_table",
    "plane_modulus", "shear_modulus", "poisson", "friction",
    "law", "n_strips", "n_cells",
])
# The batch kernels' contact: per contact variant its table ``values`` (n_variants, ...) and
# its scalars ``geometry`` (n_variants, 8) = (y0, dy, phi0, dphi, r0, y_ref, rail_ref_y,
# rail_ref_z); the material, creep law and its tables shared; ``run[j]``: the variant
# kernel run j rolls on (``run_contact``).
CONTACT_GEOMETRY = ("y0", "dy", "phi0", "dphi", "r0", "y_ref", "rail_ref_y", "rail_ref_z")
BatchContact = namedtuple("BatchContact", ("geometry", "values") + ContactArrays._fields[9:]
                          + ("run",))
TrackArrays = namedtuple("TrackArrays", [
    # the two-rail track (vtgym.physics.spatial.track.SpatialTrackSystem), on the ring
    "basis", "n_harmonics", "length", "s_offset",  # basis kind, modes, ring length, phase
    "wheel_offsets",  # (4,) m behind the leading wheelset
    "mode_omega2", "family_norm",  # (3, n_modes), (3,)
    "pad_basis",  # (n_pads, n_modes)
    "spring_rail", "spring_pad", "spring_coef", "spring_k", "spring_c",
    "spring_sub_ptr", "spring_sub_idx", "spring_sub_coef",
    "sub_inv_mass",  # (n_sub,)
    "elem_ptr", "elem_idx", "elem_coef", "elem_k", "elem_c",
    "head_height",  # rail top above the shear centre, m (lever of lateral wheel forces)
    "residual", "period",  # vertical residual flexibility over one structural period
    "support_spacing", "span",  # m; leading to trailing wheelset
    "elem_owner", "elem_kind",  # support under each element (-1: none); kind (track.py)
    # the elements' assembled stiffness and damping as diagonals (track.element_diagonals;
    # no offsets: the element loop)
    "dia_offset", "dia_k", "dia_c",
    "dia_span",  # (n_diagonals, 2): the rows holding each diagonal's nonzeros
    # the pad <-> mode products folded by the supports' symmetry (track.PadModeFolding)
    "fold_rows", "fold_sign", "fold_idx4", "fold_block4",
    # the folded pads' fasteners where every pad has the same springs (each spring slot j
    # on the same rail, with the same coefficients and support-side entry count; see
    # SpatialModel's _fastener_slots): (J, 2) [rail, entries], (J, 3 + Q) [rail-side
    # coefficients, support-side coefficients], (J, Q, 4, G) the support-side DOFs of slot
    # j's entry q at image m of group g, (2, J, 4, G) those springs' stiffness and
    # damping; J = 0: the pad loop
    "fold_spring_slots", "fold_spring_coef", "fold_spring_dof", "fold_spring_kc",
])
RunExcitation = namedtuple("RunExcitation", [
    "support_first",  # absolute support number of support_table's first row
    "support_table",  # (n, 5): pad k, pad c, foundation k, foundation c factors, gap (m)
    "rails",  # (4, n_grid): left/right vertical (down +), left/right lateral (right +), m
    "curve",  # (6, n_grid): curvature 1/m, d curvature/dx, cant angle, d2 cant/dx2,
    #           heading Psi rad, lateral position Y m of the centre line (see frame_pose);
    #           the kernels take the frames' rates and accelerations from differences of
    #           the cant angle and curvature rows (frame_cant_rate, _body_loads), so rows 1
    #           and 3 are not read
    "x0", "dx",
])
BatchExcitation = namedtuple("BatchExcitation", RunExcitation._fields)
BatchState = namedtuple("BatchState", [
    "X", "V", "A", "Aprev", "t", "x_lead", "speed", "first", "actuator_force",
    "stroke_ref", "last", "P0",
    "damper_force",  # (n_envs, 4) yaw-damper forces (Maxwell elements: their own state)
    # (n_envs, 4, 2, 2, 4): each wheel's two contact slots' relaxed creep forces (Fx, Fy,
    # Mz) and the contact's lateral position in its side frame (NaN: no contact), the
    # contacts' tangential flexibility (_relax_creep)
    "creep_state",
])
CURVE_KAPPA, CURVE_DKAPPA, CURVE_CANT, CURVE_DDCANT, CURVE_HEADING, CURVE_Y = range(6)
# one run's arguments of the force routine but its position and speed, handed to it (and to
# the parts and the recorder that read them) by reference: vtgym.physics.byref
RunArguments = namedtuple("RunArguments", [
    "X", "V", "A", "u", "veh", "con", "trk", "exc", "P0", "out_wheel", "rail_state",
    "wheel_basis", "scratch", "frames", "damper_force", "ws",
    # the contacts' relaxed creep forces (BatchState.creep_state's run) and the time since
    # they were stored: the step's dt in the integrator, 0 elsewhere (the steady creep
    # forces, the state left as it is: statics, Jacobians, diagnostics)
    "creep_state", "relax_dt",
])


@njit(cache=True, inline="always")
def _interp(table, row, x, x0, dx):
    u = (x - x0) / dx
    n = table.shape[1]
    if u <= 0.0:
        return table[row, 0]
    if u >= n - 1:
        return table[row, n - 1]
    i = int(u)
    f = u - i
    return table[row, i] * (1.0 - f) + table[row, i + 1] * f


@njit(cache=True, inline="always")
def frame_cant_rate(c, x, frame_step_m, x0, dx):
    """d theta / dx (rad/m) of the cant angle at x, as the centred difference over
    +-``frame_step_m`` of the tabulated angle: the same differences of the same row give the
    frames' roll rates here and their roll accelerations in :func:`_body_loads`, so the
    rate's jumps at the curve's kinks are exactly the integral of those accelerations."""
    if frame_step_m <= 0.0:
        return 0.0
    return (_interp(c, CURVE_CANT, x + frame_step_m, x0, dx)
            - _interp(c, CURVE_CANT, x - frame_step_m, x0, dx)) / (2.0 * frame_step_m)


@njit(cache=True, inline="always")
def frame_angular_accelerations(c, x, theta, frame_step_m, speed, x0, dx):
    """(roll, yaw) angular accelerations (rad/s^2) of the track frame at x (cant theta
    there): V^2 theta'' and V^2 kappa' as differences over +-``frame_step_m`` of the cant
    and curvature rows (see :func:`_body_loads`); zero without a step."""
    h = frame_step_m
    if h <= 0.0:
        return 0.0, 0.0
    v2 = speed * speed
    roll = v2 * (_interp(c, CURVE_CANT, x + h, x0, dx) - 2.0 * theta
                 + _interp(c, CURVE_CANT, x - h, x0, dx)) / (h * h)
    yaw = v2 * (_interp(c, CURVE_KAPPA, x + h, x0, dx)
                - _interp(c, CURVE_KAPPA, x - h, x0, dx)) / (2.0 * h)
    return roll, yaw


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def frame_pose(x_centre, veh, exc, pose, pose_rate, speed, frame_step_m):
    """Each body's track-following frame relative to the car body's (at the vehicle centre):
    pose[b] = (lateral, cant, heading) offsets of frame b at the body's nominal centre of
    gravity, seen in the car body's frame, so that a point fixed in frame b lies at
    y_c-frame = pose[b, 0] + pose[b, 2] a - pose[b, 1] h + ... (small angles; a, h its
    offsets from the body's centre of gravity, h down). Each frame is the track's at the
    body's position, rolled by the cant about the track's centre line at RAIL level: so
    the lateral offset is the centre line's (Y(x_b) - Y(x_c) - Psi_c a_b) plus the relative
    cant times the body's height above the rail, (theta_b - theta_c) H_b.
    ``pose_rate`` = d pose / dt = V d pose / dx, the cant rate included (first order, like
    the yaw rate); ``frame_step_m``: the length over which the cant rate is differenced
    (the step's run V dt in the integrator, see :func:`frame_cant_rate`)."""
    c = exc.curve
    x0, dx = exc.x0, exc.dx
    y_c = _interp(c, CURVE_Y, x_centre, x0, dx)
    psi_c = _interp(c, CURVE_HEADING, x_centre, x0, dx)
    th_c = _interp(c, CURVE_CANT, x_centre, x0, dx)
    k_c = _interp(c, CURVE_KAPPA, x_centre, x0, dx)
    rate_c = frame_cant_rate(c, x_centre, frame_step_m, x0, dx)
    for b in range(N_BODIES):
        a = veh.body_x[b]
        xb = x_centre + a
        height = veh.body_height[b]
        yb = _interp(c, CURVE_Y, xb, x0, dx)
        psib = _interp(c, CURVE_HEADING, xb, x0, dx)
        dth = _interp(c, CURVE_CANT, xb, x0, dx) - th_c
        dth_rate = speed * (frame_cant_rate(c, xb, frame_step_m, x0, dx) - rate_c)
        pose[b, 0] = yb - y_c - psi_c * a + dth * height
        pose[b, 1] = dth
        pose[b, 2] = psib - psi_c
        kb = _interp(c, CURVE_KAPPA, xb, x0, dx)
        # d/dt at speed V: dY/dx = Psi, dPsi/dx = kappa
        pose_rate[b, 0] = speed * ((psib - psi_c) - k_c * a) + dth_rate * height
        pose_rate[b, 1] = dth_rate
        pose_rate[b, 2] = speed * (kb - k_c)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _suspension(X, V, A, veh, pose, pose_rate, qf, vf):
    """Linear suspension on the DOF plus the frames' offsets: A -= K (q + q_f) + C (v + v_f)
    (``qf``, ``vf``: (35,) scratch)."""
    n = N_VEHICLE_DOF
    for i in range(n):
        qf[i] = 0.0
        vf[i] = 0.0
    for b in range(N_BODIES):
        qf[N_BODY_DOF * b + Y] = pose[b, 0]
        qf[N_BODY_DOF * b + ROLL] = pose[b, 1]
        qf[N_BODY_DOF * b + YAW] = pose[b, 2]
        vf[N_BODY_DOF * b + Y] = pose_rate[b, 0]
        vf[N_BODY_DOF * b + ROLL] = pose_rate[b, 1]
        vf[N_BODY_DOF * b + YAW] = pose_rate[b, 2]
    K, C = veh.K, veh.C
    for i in range(n):
        f = 0.0
        for j in range(n):
            f += K[i, j] * (X[j] + qf[j]) + C[i, j] * (V[j] + vf[j])
        A[i] -= f


@njit(cache=True, inline="always")
def _yaw_damper_law(v, c, f_sat):
    """Force of the damper itself at its velocity v: c v, saturating smoothly at f_sat."""
    f = c * v
    if f_sat > 0.0:
        f = f / math.sqrt(1.0 + (f / f_sat) ** 2)
    return f


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def update_yaw_dampers(V, veh, damper_force, dt, vf):
    """Maxwell yaw dampers (series stiffness k_s, damper law F(v_d)): advance their forces
    by one step, f' = k_s (v_e - v_d(f)), v_d the damper velocity at force f (the law's
    inverse), v_e the element's elongation rate between the bodies, their frames' rates
    ``vf`` included (the bogie's yaw relative to the car body's in a transition curve: see
    :func:`_suspension`). Explicit: the relaxation time c / k_s (0.03-0.3 s for the presets)
    is far above the step."""
    p = veh.params
    ks, c, f_sat = p[P_YAW_KS], p[P_YAW_C], p[P_YAW_FSAT]
    if ks <= 0.0 or c <= 0.0:
        return
    n = N_VEHICLE_DOF
    for e in range(veh.yaw_damper_rows.shape[0]):
        row = veh.yaw_damper_rows[e]
        v = 0.0
        for j in range(n):
            v += row[j] * (V[j] + vf[j])
        f = damper_force[e]
        w = f
        if f_sat > 0.0:
            r = min(abs(f) / f_sat, 0.999)
            w = f / math.sqrt(1.0 - r * r)
        damper_force[e] = f + dt * ks * (v - w / c)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _nonlinear_elements(X, V, A, veh, u, damper_force, qf, vf):
    """Yaw dampers (saturating force-velocity; with a series stiffness their forces are a
    state, ``damper_force``), lateral bump stops, actuators. The dampers and stops act on
    the relative displacement of the bodies in the curve: DOF plus their frames' offsets
    ``qf``, ``vf`` (as :func:`_suspension` fills them), as the linear springs do; on the DOF
    alone a bump stop would read the chord offset l^2 / 2R as stroke."""
    p = veh.params
    c_yaw, f_sat = p[P_YAW_C], p[P_YAW_FSAT]
    n = N_VEHICLE_DOF
    if c_yaw > 0.0:
        maxwell = p[P_YAW_KS] > 0.0
        for e in range(veh.yaw_damper_rows.shape[0]):
            row = veh.yaw_damper_rows[e]
            if maxwell:
                f = damper_force[e]
            else:
                v = 0.0
                for j in range(n):
                    v += row[j] * (V[j] + vf[j])
                f = _yaw_damper_law(v, c_yaw, f_sat)
            for j in range(n):
                A[j] -= row[j] * f
    gap, kb = p[P_BUMP_GAP], p[P_BUMP_K]
    if kb > 0.0:
        for e in range(veh.bump_rows.shape[0]):
            row = veh.bump_rows[e]
            d = 0.0
            for j in range(n):
                d += row[j] * (X[j] + qf[j])
            f = 0.0
            if d > gap:
                f = kb * (d - gap)
            elif d < -gap:
                f = kb * (d + gap)
            if f != 0.0:
                for j in range(n):
                    A[j] -= row[j] * f
    for a in range(veh.actuator_rows.shape[0]):
        ua = u[a] * veh.actuator_sign[a]
        if ua != 0.0:
            row = veh.actuator_rows[a]
            for j in range(n):
                A[j] += row[j] * ua


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _body_loads(A, veh, exc, x_centre, speed, frame_step_m):
    """Gravity in each body's frame, the frame's centripetal acceleration and angular
    accelerations (curves), as generalised forces.

    Frame b rolls with the cant about the track's centre line at rail level, the body's
    centre of gravity H_b above it: its roll acceleration alpha = V^2 theta'' moves that
    point laterally by alpha H_b, a force -m H_b alpha on the lateral DOF besides the torque
    -I alpha (first order; the Coriolis and centripetal terms of the frame's rotation are
    products of small rates). The accelerations are differences of the cant and curvature
    rows over +-``frame_step_m``: theta'' = (theta(x+h) - 2 theta(x) + theta(x-h)) / h^2,
    kappa' = (kappa(x+h) - kappa(x-h)) / 2h. With h = V dt (the integrator's step run) their
    sums over the steps telescope: the impulse of the cant's kinks (a Dirac theta'') is
    V times the jump in the cant rate wherever the steps fall, and it acts on the tangent
    side of a kink as well (no gate on the local curvature)."""
    g = veh.params[P_GRAVITY]
    c = exc.curve
    x0, dx = exc.x0, exc.dx
    v2 = speed * speed
    for b in range(N_BODIES):
        xb = x_centre + veh.body_x[b]
        kappa = _interp(c, CURVE_KAPPA, xb, x0, dx)
        th = _interp(c, CURVE_CANT, xb, x0, dx)
        m = veh.body_mass[b]
        base = N_BODY_DOF * b
        ct, st = math.cos(th), math.sin(th)
        A[base + Y] += m * (g * st - v2 * kappa * ct)
        A[base + Z] += m * (g * ct + v2 * kappa * st)
        if frame_step_m > 0.0:
            roll_acc, yaw_acc = frame_angular_accelerations(c, xb, th, frame_step_m, speed,
                                                            x0, dx)
            A[base + Y] -= m * veh.body_height[b] * roll_acc
            A[base + ROLL] -= veh.mass[base + ROLL] * roll_acc
            A[base + YAW] -= veh.mass[base + YAW] * yaw_acc


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _wheelset_gyroscopic(V, A, x_lead, speed, veh, con, exc, frame_step_m):
    """Gyroscopic moments of the spinning wheelsets (spin -omega about the axle), from
    their ABSOLUTE yaw and roll rates: the DOF rates plus the track frame's, V kappa and the
    cant rate V theta' (a cant ramp rolls the axle as a curve yaws it)."""
    spin_inertia = veh.params[P_SPIN_INERTIA]
    c = exc.curve
    for i in range(N_WHEELSETS):
        w = WHEELSET1 + i
        base = N_BODY_DOF * w
        xw = x_lead - (veh.body_x[WHEELSET1] - veh.body_x[w])
        yaw_rate_abs = V[base + YAW] + speed * _interp(c, CURVE_KAPPA, xw, exc.x0, exc.dx)
        roll_rate_abs = V[base + ROLL] + speed * frame_cant_rate(c, xw, frame_step_m,
                                                                  exc.x0, exc.dx)
        omega = speed / con.r0 - V[base + PITCH]  # spin about -axle: forward rolling +
        A[base + ROLL] -= spin_inertia * omega * yaw_rate_abs
        A[base + YAW] += spin_inertia * omega * roll_rate_abs


@njit(cache=True, inline="always")
def _residual(s, period, table):
    n = table.shape[0]
    u = (s / period) % 1.0 * (n - 1)
    i = min(int(u), n - 2)
    f = u - i
    return table[i] * (1.0 - f) + table[i + 1] * f


# a contact found at the last step within this of its lateral position is the same contact
# patch, whose relaxed creep forces carry on (a jump of the point is a new patch)
SAME_PATCH_M = 1e-3


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _relax_creep(cf, prev, relax_dt, speed, a, b, nu, table, mu, normal_force):
    """The creep forces ``cf`` (Fx, Fy, Mz: the law's steady values at this step's
    creepages) relaxed from ``prev`` (their values a step ``relax_dt`` ago) by the
    contact's tangential flexibility, in place.

    The contact patch is a spring in series with the creep: its tangential stiffness (an
    elastic circle of radius c = sqrt(ab), Mindlin: k = 8 G c / (2 - nu)) against the creep
    coefficient G c^2 C_ii sets a relaxation length L_i = C_ii c (2 - nu) / 8 (about the
    semi-axis: 0.8-0.9 c for a circle), and the forces follow their steady values with the time
    constant L_i / V, tau dF/dt + F = F_ss (Knothe and Gross-Thebing's first-order creep
    relaxation). Integrated exactly for F_ss held over the step: F = F_ss + (F_prev - F_ss)
    exp(-dt / tau), which is F_ss itself for dt >> tau. Where the normal load falls within
    a step the relaxed tangential force is held to Coulomb's mu N (or the steady force, if
    the law's is above it)."""
    c11, c22 = kalker_tuple_nb(a / b, nu, table)[0:2]
    steady = math.sqrt(cf[0] * cf[0] + cf[1] * cf[1])
    c = math.sqrt(a * b)
    lx = c11 * c * (2.0 - nu) / 8.0
    ly = c22 * c * (2.0 - nu) / 8.0
    ex = math.exp(-relax_dt * speed / lx)
    ey = math.exp(-relax_dt * speed / ly)
    cf[0] += (prev[0] - cf[0]) * ex
    cf[1] += (prev[1] - cf[1]) * ey
    cf[2] += (prev[2] - cf[2]) * ey  # the spin moment with the lateral length
    ft = math.sqrt(cf[0] * cf[0] + cf[1] * cf[1])
    limit = max(mu * normal_force, steady)  # (the linear law's steady force is unbounded)
    if ft > limit:
        f = limit / ft
        cf[0] *= f
        cf[1] *= f


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _wheel_contacts(X, V, A, x_lead, speed, veh, con, trk, exc, rail_state, P0, out_wheel,
                    scratch, creep_state, relax_dt):
    """Contact forces of the eight wheels on the wheelsets (and their reactions on the
    rails, returned in ``rail_state[..., 6:9]``); per wheel the vertical and lateral force
    on the rail and its largest vertical approach (penetration, m; negative: the gap) into
    ``out_wheel[i, s, 0:3]``.

    ``rail_state[i, s]`` = (dy, dz, roll, vy, vz, roll rate) of wheel (i, s)'s rail under
    it, irregularity included (track frame; z down), filled by the caller.

    ``creep_state[i, s, k]``: contact slot k's relaxed creep forces and lateral position a
    step ``relax_dt`` ago (:func:`_relax_creep`), overwritten with this step's where
    ``relax_dt`` > 0; at ``relax_dt`` = 0 the forces are the laws' steady values and the
    state is left as it is.
    """
    cp = scratch[0]  # (2, N_FIELDS) contact slots
    hz = scratch[1, 0]  # (5,) Hertz output (a, b, N, C_H, p0)
    cr = scratch[1, 1]  # creepages
    cf = scratch[1, 2]  # creep forces
    r0, y_ref = con.r0, con.y_ref
    kappa0 = 0.0
    for i in range(N_WHEELSETS):
        w = WHEELSET1 + i
        base = N_BODY_DOF * w
        yw, zw, phi, psi = X[base + Y], X[base + Z], X[base + ROLL], X[base + YAW]
        vy, vz, phid, spind, psid = (V[base + Y], V[base + Z], V[base + ROLL],
                                     V[base + PITCH], V[base + YAW])
        xw = x_lead - (veh.body_x[WHEELSET1] - veh.body_x[w])
        kappa = _interp(exc.curve, CURVE_KAPPA, xw, exc.x0, exc.dx) + kappa0
        yaw_rate_abs = psid + speed * kappa
        omega = speed / r0 - spind  # spin about -axle: forward rolling positive
        cphi, sphi = math.cos(phi), math.sin(phi)
        for s in range(2):
            sg = -1.0 if s == LEFT else 1.0
            rs = rail_state[i, s]
            # the last step's two contacts, kept before this step's overwrite them
            relaxed = creep_state[i, s]
            prev = scratch[1, 3]
            prev_y0, prev_y1 = relaxed[0, 3], relaxed[1, 3]
            for f in range(3):
                prev[f] = relaxed[0, f]
                prev[3 + f] = relaxed[1, f]
            if relax_dt > 0.0:
                relaxed[0, 3] = np.nan
                relaxed[1, 3] = np.nan
            # the wheel's taping-line centre (track frame, z down)
            yc = yw + sg * y_ref * cphi
            zc = zw - r0 + sg * y_ref * sphi
            # into the side frame (the left side mirrored in y), then the rail's frame
            ys, phis, psis = sg * yc, sg * phi, sg * psi
            rdy, rroll = sg * rs[0], sg * rs[2]
            ca_, sa_ = math.cos(rroll), math.sin(rroll)
            dyr = ys - con.rail_ref_y - rdy
            dzr = zc - con.rail_ref_z - rs[1]
            yr = con.rail_ref_y + ca_ * dyr + sa_ * dzr
            zr = con.rail_ref_z - sa_ * dyr + ca_ * dzr
            t_y = (yr - y_ref - con.y0) / con.dy
            if not (0.0 <= t_y <= con.values.shape[0] - 1):
                # off the contact table (beyond +-15 mm: flange climbing, derailment): the
                # run cannot go on; NaN makes simulate() and the envs stop it (divergence)
                A[base + Y] = np.nan
                out_wheel[i, s, 0] = np.nan
                out_wheel[i, s, 1] = np.nan
                out_wheel[i, s, 2] = np.nan
                continue
            wheel_contact_from_table(con.y0, con.dy, con.phi0, con.dphi, con.values, r0, y_ref,
                                     yr, zr, phis - rroll, psis, cp)
            p_sum = 0.0
            q_sum = 0.0
            approach = -NO_CONTACT  # the wheel's largest vertical approach (penetration +)
            for k in range(2):
                gap = cp[k, F_GAP]
                if gap < NO_CONTACT and -gap > approach:
                    approach = -gap
                if gap >= 0.0 or gap >= NO_CONTACT:
                    continue
                gamma = cp[k, F_ANGLE]
                pen = -gap * math.cos(gamma)
                # Hertz curvatures: rolling direction (wheel) and lateral (wheel + rail)
                slope = cp[k, F_WHEEL_SLOPE]
                kwx = 1.0 / (cp[k, F_RADIUS] * math.sqrt(1.0 + slope * slope))
                curv_a = 0.5 * kwx
                curv_b = 0.5 * (cp[k, F_WHEEL_CURV] + cp[k, F_RAIL_CURV])
                N = hertz_penetration_nb(curv_a, curv_b, pen, con.plane_modulus,
                                         con.hertz_table, hz)
                if N <= 0.0:
                    continue
                if trk.residual.shape[0] > 0:
                    # the truncated rail modes' static flexibility in series with Hertz
                    # (vertical, projected on the normal), as the vertical model does
                    sw = _wheel_position(x_lead, trk.wheel_offsets[i], trk.s_offset,
                                         trk.length, trk.basis)
                    r_n = _residual(sw, trk.period, trk.residual) * math.cos(gamma) ** 2
                    if r_n > 0.0:
                        N1 = _contact_force(pen, hz[3], r_n)
                        scale = (N1 / N) ** (1.0 / 3.0)
                        hz[0] *= scale
                        hz[1] *= scale
                        N = N1
                # the contact point on the rail (rail frame: the table gives it relative to
                # a wheel centre at -r0, and the lookup added the pose's height zr)
                ry = cp[k, F_Y] - con.rail_ref_y
                rz = (cp[k, F_Z] - zr - r0) - con.rail_ref_z
                ys_c = con.rail_ref_y + rdy + ca_ * ry - sa_ * rz  # side frame
                zs_c = con.rail_ref_z + rs[1] + sa_ * ry + ca_ * rz
                # the table's lead is from the wheel's own centre, which a yawed axle puts
                # -(+-y_ref) sin(psi) ahead of the wheelset centre
                px = cp[k, F_X] - sg * y_ref * math.sin(psi)
                py = sg * ys_c - yw  # track frame, from the wheelset centre
                # below the axle by the rolling radius, in the rolled wheelset's plane
                pz = cp[k, F_RADIUS] * cphi + py * sphi
                alpha = -sg * gamma + rs[2]  # contact plane angle atan(dz/dy), track frame
                # the contact point relative to its rail's reference point (track frame)
                rail_ry = sg * (ys_c - con.rail_ref_y - rdy)
                rail_rz = zs_c - con.rail_ref_z - rs[1]
                # creepages from the wheel's velocity relative to the rail's material point
                # (its modes' rates, rs[3:6]): without the rail's, the creep forces were
                # circulatory on the rail and drove its light torsion and lateral modes
                # unstable in flange contact (680 Hz, +1.8 1/s at 250 km/h on R 2000 m).
                # Creep then damps the rail's point mass at a flange at ~1e4 1/s, beyond
                # Zhai's step; the contact's tangential flexibility (_relax_creep) bounds it
                creepages_nb(speed, vy, vz, phid, psi, yaw_rate_abs, omega, phi, px, py, pz,
                             alpha, rs[3], rs[4], rs[5], rail_ry, rail_rz, cr)
                if con.law >= 0:
                    creep_forces_nb(con.law, cr[0], cr[1], cr[2], N, hz[0], hz[1],
                                    con.friction, con.shear_modulus, con.poisson,
                                    con.kalker_table, con.n_strips, con.n_cells, cf)
                    if relax_dt > 0.0:
                        # the same patch as a step ago (either slot: slots renumber when
                        # a second contact appears) carries its relaxed forces on
                        d0, d1 = abs(prev_y0 - ys_c), abs(prev_y1 - ys_c)
                        if d0 < SAME_PATCH_M and not d1 < d0:
                            _relax_creep(cf, prev[0:3], relax_dt, speed, hz[0], hz[1],
                                         con.poisson, con.kalker_table, con.friction, N)
                        elif d1 < SAME_PATCH_M:
                            _relax_creep(cf, prev[3:6], relax_dt, speed, hz[0], hz[1],
                                         con.poisson, con.kalker_table, con.friction, N)
                        for f in range(3):
                            relaxed[k, f] = cf[f]
                        relaxed[k, 3] = ys_c
                else:  # frictionless contact (creep_law: none)
                    cf[0] = 0.0
                    cf[1] = 0.0
                    cf[2] = 0.0
                ca, sa = math.cos(alpha), math.sin(alpha)
                # on the wheel: Fx e1 + Fy e2 - N n, e2 = (0, ca, sa), n = (0, -sa, ca)
                fx = cf[0]
                fy = cf[1] * ca + N * sa
                fz = cf[1] * sa - N * ca
                mn = cf[2]
                A[base + Y] += fy
                A[base + Z] += fz
                A[base + ROLL] += py * fz - pz * fy  # (p x F)_x
                A[base + PITCH] += pz * fx - px * fz  # (p x F)_y: the spin DOF
                A[base + YAW] += px * fy - py * fx + mn * ca  # (p x F)_z + Mz n_z
                A[base + PITCH] -= mn * sa  # Mz n_y: about the axle (spin DOF)
                p_sum += -fz
                q_sum += -fy
                # reaction on the rail (track frame): -F at the contact point
                rs[6] -= fy
                rs[7] -= fz
                rs[8] += rail_ry * (-fz) - rail_rz * (-fy)  # about the rail top, x
            out_wheel[i, s, 0] = p_sum
            out_wheel[i, s, 1] = q_sum
            out_wheel[i, s, 2] = approach
        # (the wheelset's gyroscopic moments: _wheelset_gyroscopic, after the contacts)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _modal_at(X, V, base, nm, basis):
    """(sum_k basis_k X[base + k], the same for V)."""
    acc = 0.0
    accv = 0.0
    x = X[base:base + nm]  # slices: provably non-negative indices (the loops vectorise)
    v = V[base:base + nm]
    for k in range(nm):
        acc += basis[k] * x[k]
        accv += basis[k] * v[k]
    return acc, accv


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _rails_under_wheels(X, V, x_lead, veh, trk, exc, rail_state, wheel_basis):
    """Each wheel's rail under it (track frame, z down): rail_state[i, s] = (lateral and
    vertical displacement of the rail top, roll, their rates, -, -, -, elastic vertical
    deflection); the irregularities plus, on an elastic track, the rail's modal motion
    (the top moves laterally by y + H theta: H above the shear centre). The basis at each
    wheelset's position is left in ``wheel_basis``."""
    nm = trk.mode_omega2.shape[1]
    r0 = N_VEHICLE_DOF
    for i in range(N_WHEELSETS):
        xw = x_lead - trk.wheel_offsets[i]
        if nm > 0:
            sw = _wheel_position(x_lead, trk.wheel_offsets[i], trk.s_offset, trk.length,
                                 trk.basis)
            basis_values(sw, trk.basis, trk.n_harmonics, trk.length, wheel_basis[i])
        for s in range(2):
            rs = rail_state[i, s]
            zq, zv = _modal_at(X, V, r0 + (s * 3) * nm, nm, wheel_basis[i])
            yq, yv = _modal_at(X, V, r0 + (s * 3 + 1) * nm, nm, wheel_basis[i])
            tq, tv = _modal_at(X, V, r0 + (s * 3 + 2) * nm, nm, wheel_basis[i])
            zq, zv = zq * trk.family_norm[0], zv * trk.family_norm[0]
            yq, yv = yq * trk.family_norm[1], yv * trk.family_norm[1]
            tq, tv = tq * trk.family_norm[2], tv * trk.family_norm[2]
            h = trk.head_height
            rs[0] = yq + h * tq + _interp(exc.rails, RAIL_LEFT_Y + s, xw, exc.x0, exc.dx)
            rs[1] = zq + _interp(exc.rails, RAIL_LEFT_Z + s, xw, exc.x0, exc.dx)
            rs[2] = tq
            rs[3] = yv + h * tv
            rs[4] = zv
            rs[5] = tv
            for k in range(6, 9):
                rs[k] = 0.0
            rs[9] = zq


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _rail_reactions(run):
    """The wheels' forces on the rails (rail_state[..., 6:9]: lateral, vertical force and
    moment about the rail top) as generalised forces on the rail modes (``run``: the
    run's :data:`RunArguments` by reference)."""
    args = dereference(run)
    A, trk, rail_state, wheel_basis = args.A, args.trk, args.rail_state, args.wheel_basis
    nm = trk.mode_omega2.shape[1]
    if nm == 0:
        return
    r0 = N_VEHICLE_DOF
    for i in range(N_WHEELSETS):
        for s in range(2):
            rs = rail_state[i, s]
            gen = (rs[7], rs[6], rs[8] + trk.head_height * rs[6])  # vertical, lateral, torsion
            for f in range(3):
                g = gen[f] * trk.family_norm[f]
                base = r0 + (s * 3 + f) * nm
                a = A[base:base + nm]
                for k in range(nm):
                    a[k] += g * wheel_basis[i, k]


@njit(cache=True, inline="always")
def _support_row(p, x_lead, trk, exc):
    """The support-table row of modelled support p (-1: intact): on the ring, the absolute
    support it stands for in the lap nearest the vehicle (as the vertical model)."""
    n_sup = exc.support_table.shape[0]
    if n_sup == 0:
        return -1
    x_p = (p + 0.5) * trk.support_spacing - trk.s_offset
    x_centre = x_lead - 0.5 * trk.span
    x_p += trk.length * math.floor((x_centre - x_p) / trk.length + 0.5)
    row = int(math.floor(x_p / trk.support_spacing)) - exc.support_first
    return row if 0 <= row < n_sup else -1


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _grouped_fasteners(X, V, A, s0, x_lead, trk, exc, ws):
    """The folded pads' fastener springs where every pad has the same springs
    (``fold_spring_*``), the groups as the contiguous, vectorised dimension: every group's
    class sums of each family first, then, image by image and spring slot by slot, the
    springs' deformation, force and generalised forces for all groups in one loop each
    (where each pad's springs took scalar code of their own), then each group's forces
    onto the rail lanes. The arithmetic of the pad loop in :func:`_track_forces`."""
    block4, sign, rows = trk.fold_block4, trk.fold_sign, trk.fold_rows
    n_groups, n_rows = block4.shape[0], block4.shape[1]
    lane = n_rows * 4
    norm = trk.family_norm
    slots, pattern = trk.fold_spring_slots, trk.fold_spring_coef
    spring_dof, spring_kc = trk.fold_spring_dof, trk.fold_spring_kc
    sup = exc.support_table
    zc, vc, fc = ws.grp[GRP_DISPLACEMENT], ws.grp[GRP_RATE], ws.grp[GRP_FORCE]  # (6, 4, G)
    z, zd, gen = ws.img_g[0], ws.img_g[1], ws.img_g[2]  # (6, G)
    d, dv, force, k_fac, c_fac = ws.rows[0], ws.rows[1], ws.rows[2], ws.rows[3], ws.rows[4]
    for fam in range(6):
        lane_sums_many(block4, 0, lane, ws.q4, fam * lane, n_rows, n_groups, ws.grp,
                       grp_offset(ws, GRP_DISPLACEMENT, fam), n_groups)
        lane_sums_many(block4, 0, lane, ws.v4, fam * lane, n_rows, n_groups, ws.grp,
                       grp_offset(ws, GRP_RATE, fam), n_groups)
        for c in range(4):
            f_c = fc[fam, c]
            for g in range(n_groups):
                f_c[g] = 0.0
    for m in range(4):
        # image m's rails' modal motion (unnormalised), per family, for every group
        s_0, s_1, s_2, s_3 = sign[m, 0], sign[m, 1], sign[m, 2], sign[m, 3]
        for fam in range(6):
            z_f, zd_f, gen_f = z[fam], zd[fam], gen[fam]
            z0, z1, z2, z3 = zc[fam, 0], zc[fam, 1], zc[fam, 2], zc[fam, 3]
            v0, v1, v2, v3 = vc[fam, 0], vc[fam, 1], vc[fam, 2], vc[fam, 3]
            for g in range(n_groups):
                z_f[g] = s_0 * z0[g] + s_1 * z1[g] + s_2 * z2[g] + s_3 * z3[g]
                zd_f[g] = s_0 * v0[g] + s_1 * v1[g] + s_2 * v2[g] + s_3 * v3[g]
                gen_f[g] = 0.0
        # its pads' support factors (the run's support defects)
        for g in range(n_groups):
            row = _support_row(rows[g, m], x_lead, trk, exc) if sup.shape[0] > 0 else -1
            k_fac[g] = sup[row, 0] if row >= 0 else 1.0
            c_fac[g] = sup[row, 1] if row >= 0 else 1.0
        for j in range(slots.shape[0]):
            r3 = 3 * slots[j, 0]
            n_entries = slots[j, 1]
            c0, c1, c2 = pattern[j, 0], pattern[j, 1], pattern[j, 2]
            n0, n1, n2 = c0 * norm[0], c1 * norm[1], c2 * norm[2]
            za, zb, zc_ = z[r3], z[r3 + 1], z[r3 + 2]
            va, vb, vc_ = zd[r3], zd[r3 + 1], zd[r3 + 2]
            for g in range(n_groups):  # the rail side of spring j at every group's image
                d[g] = n0 * za[g] + n1 * zb[g] + n2 * zc_[g]
                dv[g] = n0 * va[g] + n1 * vb[g] + n2 * vc_[g]
            for q in range(n_entries):  # minus its support side
                sq = pattern[j, 3 + q]
                dof = spring_dof[j, q, m]
                for g in range(n_groups):
                    i = s0 + dof[g]
                    d[g] -= sq * X[i]
                    dv[g] -= sq * V[i]
            k_j, c_j = spring_kc[0, j, m], spring_kc[1, j, m]
            ga, gb, gc = gen[r3], gen[r3 + 1], gen[r3 + 2]
            for g in range(n_groups):
                f = k_fac[g] * k_j[g] * d[g] + c_fac[g] * c_j[g] * dv[g]
                force[g] = f
                ga[g] -= f * c0
                gb[g] -= f * c1
                gc[g] -= f * c2
            for q in range(n_entries):
                sq = pattern[j, 3 + q]
                dof = spring_dof[j, q, m]
                for g in range(n_groups):
                    A[s0 + dof[g]] += force[g] * sq
        for fam in range(6):  # the image's forces, signed by class
            gen_f = gen[fam]
            for c in range(4):
                s_c = sign[m, c]
                f_c = fc[fam, c]
                for g in range(n_groups):
                    f_c[g] += s_c * gen_f[g]
    for fam in range(6):  # the groups' force sums onto the family's lanes
        lane_axpy_many(ws.g4, fam * lane, ws.grp, grp_offset(ws, GRP_FORCE, fam), n_groups,
                       block4, 0, lane, n_rows, n_groups)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def _track_forces(run, x_lead):
    """Rail bending and torsion, fastener springs (rail <-> supports), substructure; the
    run's support defects scale the fasteners (pad factors, vertical and lateral alike) and
    the ballast, subgrade and lateral ballast elements (foundation factors; a hanging
    sleeper's gap on the ballast under it). ``run``: the run's :data:`RunArguments` by
    reference."""
    args = dereference(run)
    X, V, A, trk, exc, ws = args.X, args.V, args.A, args.trk, args.exc, args.ws
    nm = trk.mode_omega2.shape[1]
    if nm == 0:
        return
    r0 = N_VEHICLE_DOF
    s0 = r0 + 6 * nm
    w2 = trk.mode_omega2
    for r in range(2):
        for f in range(3):
            base = r0 + (r * 3 + f) * nm
            a = A[base:base + nm]
            x = X[base:base + nm]
            for k in range(nm):
                a[k] -= w2[f, k] * x[k]
    pb = trk.pad_basis
    n_pads = pb.shape[0]
    norm = trk.family_norm
    coef = trk.spring_coef
    ptr, idx, sc = trk.spring_sub_ptr, trk.spring_sub_idx, trk.spring_sub_coef
    n_per_pad = trk.spring_k.shape[0] // n_pads
    sup = exc.support_table
    rows, sign, block4 = trk.fold_rows, trk.fold_sign, trk.fold_block4
    z, zd, gen = ws.img[0], ws.img[1], ws.img[2]
    zc, vc, fc = ws.cls[0], ws.cls[1], ws.cls[2]
    q4, v4, g4 = ws.q4, ws.v4, ws.g4
    # folded: groups of four mirror-image pads (vtgym.physics.folding); dense: one pad each
    folded = rows.shape[0] > 0
    n_img = 4 if folded else 1
    if folded:
        for fam in range(6):  # family r * 3 + f
            gather_lanes(X, V, r0 + fam * nm, trk.fold_idx4, ws, fam)
    grouped = folded and trk.fold_spring_slots.shape[0] > 0
    if grouped:
        _grouped_fasteners(X, V, A, s0, x_lead, trk, exc, ws)
    # otherwise each group of images (folded) or each pad (dense) in turn
    n_turns = 0 if grouped else rows.shape[0] if folded else n_pads
    for g in range(n_turns):
        if folded:
            for fam in range(6):
                a0, a1, a2, a3, b0, b1, b2, b3 = class_sums(block4, g, q4, v4, fam)
                zc[fam, 0], zc[fam, 1], zc[fam, 2], zc[fam, 3] = a0, a1, a2, a3
                vc[fam, 0], vc[fam, 1], vc[fam, 2], vc[fam, 3] = b0, b1, b2, b3
                fc[fam, 0] = fc[fam, 1] = fc[fam, 2] = fc[fam, 3] = 0.0
        for m in range(n_img):
            p = rows[g, m] if folded else g
            # the rails' modal motion at pad p (unnormalised), per family
            for fam in range(6):
                if folded:
                    z[fam] = (sign[m, 0] * zc[fam, 0] + sign[m, 1] * zc[fam, 1]
                              + sign[m, 2] * zc[fam, 2] + sign[m, 3] * zc[fam, 3])
                    zd[fam] = (sign[m, 0] * vc[fam, 0] + sign[m, 1] * vc[fam, 1]
                               + sign[m, 2] * vc[fam, 2] + sign[m, 3] * vc[fam, 3])
                else:
                    base = r0 + fam * nm
                    acc = 0.0
                    accv = 0.0
                    for k in range(nm):
                        acc += pb[p, k] * X[base + k]
                        accv += pb[p, k] * V[base + k]
                    z[fam] = acc
                    zd[fam] = accv
                gen[fam] = 0.0
            # its fastener springs (the run's support defects scale them)
            row = _support_row(p, x_lead, trk, exc)
            k_fac = sup[row, 0] if row >= 0 else 1.0
            c_fac = sup[row, 1] if row >= 0 else 1.0
            for j in range(n_per_pad):
                e = p * n_per_pad + j
                r = trk.spring_rail[e]
                d = 0.0
                dv = 0.0
                for f in range(3):
                    d += coef[e, f] * norm[f] * z[r * 3 + f]
                    dv += coef[e, f] * norm[f] * zd[r * 3 + f]
                for q in range(ptr[e], ptr[e + 1]):
                    d -= sc[q] * X[s0 + idx[q]]
                    dv -= sc[q] * V[s0 + idx[q]]
                force = k_fac * trk.spring_k[e] * d + c_fac * trk.spring_c[e] * dv
                for f in range(3):
                    gen[r * 3 + f] -= force * coef[e, f]
                for q in range(ptr[e], ptr[e + 1]):
                    A[s0 + idx[q]] += force * sc[q]
            # their forces back onto the rail modes
            for fam in range(6):
                if folded:
                    for c in range(4):
                        fc[fam, c] += sign[m, c] * gen[fam]
                else:
                    g_f = gen[fam] * norm[fam % 3]
                    base = r0 + fam * nm
                    for k in range(nm):
                        A[base + k] += g_f * pb[p, k]
        if folded:
            for fam in range(6):
                add_class_forces(block4, g, g4, fam, fc[fam, 0], fc[fam, 1], fc[fam, 2],
                                 fc[fam, 3])
    if folded:
        for fam in range(6):
            scatter_lanes(A, r0 + fam * nm, trk.fold_idx4, g4, fam, norm[fam % 3])
    ep, ei, ec = trk.elem_ptr, trk.elem_idx, trk.elem_coef
    dia_off = trk.dia_offset
    if dia_off.shape[0] > 0:
        # their nominal forces as a banded product (slices: provably non-negative indices,
        # so the loops vectorise); then, under defective supports, each affected element's
        # defective force in place of its nominal one
        banded_forces(X, V, A, s0, dia_off, trk.dia_span, trk.dia_k, trk.dia_c)
        if sup.shape[0] > 0:
            for e in range(trk.elem_k.shape[0]):
                owner = trk.elem_owner[e]
                if owner < 0 or trk.elem_kind[e] == 0:
                    continue
                row = _support_row(owner, x_lead, trk, exc)
                if row < 0:
                    continue
                d, dv = csr_row_dot(ep, ei, ec, e, X, V, s0)
                k_e, c_e, dd, ddv = _foundation_defect(trk.elem_k[e], trk.elem_c[e], d, dv,
                                                       trk.elem_kind[e], sup, row)
                delta = (k_e * dd + c_e * ddv) - (trk.elem_k[e] * d + trk.elem_c[e] * dv)
                for m in range(ep[e], ep[e + 1]):
                    A[s0 + ei[m]] -= ec[m] * delta
        return
    for e in range(trk.elem_k.shape[0]):
        d, dv = csr_row_dot(ep, ei, ec, e, X, V, s0)
        k_e = trk.elem_k[e]
        c_e = trk.elem_c[e]
        owner = trk.elem_owner[e]
        if sup.shape[0] > 0 and owner >= 0 and trk.elem_kind[e] != 0:
            row = _support_row(owner, x_lead, trk, exc)
            if row >= 0:
                k_e, c_e, d, dv = _foundation_defect(k_e, c_e, d, dv, trk.elem_kind[e], sup,
                                                     row)
        force = k_e * d + c_e * dv
        for m in range(ep[e], ep[e + 1]):
            A[s0 + ei[m]] -= ec[m] * force


# The force routine and its parts run without reference counting (numba's _nrt=False, as
# the vertical model's): they allocate nothing, and each call would otherwise incref and
# decref every array of the named argument tuples (measured: 23.6 -> 21.3 us per step on
# the ballasted spatial scenario).
@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def accelerations(X, V, A, x_lead, speed, u, veh, con, trk, exc, P0, out_wheel, rail_state,
                  wheel_basis, scratch, frames, damper_force, ws, creep_state):
    """Accelerations A of one run at (X, V); per-wheel (P, Q) into ``out_wheel``.
    ``frames``: (4, N_BODIES, ...) scratch, see :func:`new_frames`; ``ws``: the run's
    :data:`vtgym.physics.folding.FoldScratch` (6 families). Outside the integrator the
    curve frames' rates and accelerations are differenced over one grid step (the table's
    own resolution; the integrator uses its step's run, see :func:`_body_loads`). The
    creep forces are the laws' steady values (``creep_state`` read, not written)."""
    run_accelerations(by_reference(RunArguments(X, V, A, u, veh, con, trk, exc, P0, out_wheel,
                                                rail_state, wheel_basis, scratch, frames,
                                                damper_force, ws, creep_state, 0.0)),
                      x_lead, speed, exc.dx)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def run_accelerations(run, x_lead, speed, frame_step_m):
    """:func:`accelerations` on the run's other arguments by reference (``run``: its
    :data:`RunArguments`, :func:`vtgym.physics.byref.by_reference`): the loops' form, one
    pointer passed where the arguments are ~630 words. ``frame_step_m``: the length the
    curve frames' rates and accelerations are differenced over (:func:`_body_loads`). The
    frames' offsets (35-vectors q_f, v_f) are left in ``frames[2, 0]``, ``frames[3, 0]``
    for the yaw dampers' update and the recorder."""
    args = dereference(run)
    X, V, A, u, veh, con, trk, exc = (args.X, args.V, args.A, args.u, args.veh, args.con,
                                      args.trk, args.exc)
    P0, out_wheel, rail_state, wheel_basis = (args.P0, args.out_wheel, args.rail_state,
                                              args.wheel_basis)
    scratch, frames, damper_force = args.scratch, args.frames, args.damper_force
    for i in range(X.shape[0]):
        A[i] = 0.0
    x_centre = x_lead - veh.body_x[WHEELSET1]
    pose, pose_rate = frames[0], frames[1]
    frame_pose(x_centre, veh, exc, pose, pose_rate, speed, frame_step_m)
    qf, vf = frames[2, 0], frames[3, 0]
    _suspension(X, V, A, veh, pose, pose_rate, qf, vf)
    _nonlinear_elements(X, V, A, veh, u, damper_force, qf, vf)
    _body_loads(A, veh, exc, x_centre, speed, frame_step_m)
    _rails_under_wheels(X, V, x_lead, veh, trk, exc, rail_state, wheel_basis)
    _wheel_contacts(X, V, A, x_lead, speed, veh, con, trk, exc, rail_state, P0, out_wheel,
                    scratch, args.creep_state, args.relax_dt)
    _wheelset_gyroscopic(V, A, x_lead, speed, veh, con, exc, frame_step_m)
    _rail_reactions(run)
    _track_forces(run, x_lead)
    for i in range(N_VEHICLE_DOF):
        A[i] /= veh.mass[i]
    s0 = N_VEHICLE_DOF + 6 * trk.mode_omega2.shape[1]  # rail modes: unit modal mass
    a = A[s0:s0 + trk.sub_inv_mass.shape[0]]
    for i in range(trk.sub_inv_mass.shape[0]):
        a[i] *= trk.sub_inv_mass[i]


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def record_channels(run, t, x_lead, stroke_ref, rows, row, speed, frame_step_m):
    """The run's channels into ``rows[row]`` (the row taken here, where no reference is
    counted: see the vertical kernels' advance_run); ``run``: its :data:`RunArguments` by
    reference (the state and wheel forces after :func:`run_accelerations`, at ``speed``
    with the frames differenced over ``frame_step_m``).

    The DOF are relative to each body's track frame, which rolls about the rail-level
    centre line: at a cant ramp's kink its roll acceleration is a Dirac, and the DOF
    accelerations carry its reflection (-H alpha laterally, -alpha in roll). The channels
    add the frame's part back where a body's motion is read: lateral accelerations and
    velocities relative to the track's quasi-static motion (its centripetal and gravity
    component, a_u, left out), absolute roll acceleration, and what accelerometers read
    (a_u and the gravity tilt included)."""
    args = dereference(run)
    X, V, A, u, veh, P0 = args.X, args.V, args.A, args.u, args.veh, args.P0
    out_wheel, rail_state = args.out_wheel, args.rail_state
    # the frames' offsets of the force routine's last call: the strokes are relative
    # displacements of the bodies in the curve, as the suspension sees them
    qf, vf = args.frames[2, 0], args.frames[3, 0]
    out = rows[row]
    out[CH_T] = t
    out[CH_X_LEAD] = x_lead
    bx = veh.body_x
    hgt = veh.body_height
    g = veh.params[P_GRAVITY]
    exc = args.exc
    c, x0, dx = exc.curve, exc.x0, exc.dx
    v2 = speed * speed
    cb = N_BODY_DOF * CARBODY
    x_centre = x_lead - bx[WHEELSET1]
    # the car body's track frame: roll and yaw accelerations, cant rate, a_u and the
    # track-plane normal acceleration (the effective gravity the body's roll tilts)
    th = _interp(c, CURVE_CANT, x_centre, x0, dx)
    kappa = _interp(c, CURVE_KAPPA, x_centre, x0, dx)
    roll_acc, yaw_acc = frame_angular_accelerations(c, x_centre, th, frame_step_m, speed,
                                                    x0, dx)
    roll_rate = speed * frame_cant_rate(c, x_centre, frame_step_m, x0, dx)
    ct, st = math.cos(th), math.sin(th)
    a_u = v2 * kappa * ct - g * st
    g_n = g * ct + v2 * kappa * st
    out[CH_CB] = -A[cb + Z]
    out[CH_CB_FRONT] = -(A[cb + Z] - bx[1] * A[cb + PITCH])
    out[CH_CB_REAR] = -(A[cb + Z] - bx[2] * A[cb + PITCH])
    tilt = a_u - g_n * X[cb + ROLL]
    for k in range(3):
        a = bx[k]  # the centre (0), above the front and the rear bogie
        rel = A[cb + Y] + a * A[cb + YAW] + hgt[CARBODY] * roll_acc
        out[CH_CB_LAT + k] = rel
        out[CH_CB_LAT_METER + k] = rel + a * yaw_acc + tilt
    out[CH_CB_ROLL] = A[cb + ROLL] + roll_acc
    out[CH_CB_PITCH] = A[cb + PITCH]
    out[CH_CB_YAW] = A[cb + YAW]
    for j in range(2):
        b = N_BODY_DOF * (1 + j)
        xb = x_centre + bx[1 + j]
        th_b = _interp(c, CURVE_CANT, xb, x0, dx)
        kappa_b = _interp(c, CURVE_KAPPA, xb, x0, dx)
        roll_acc_b = frame_angular_accelerations(c, xb, th_b, frame_step_m, speed, x0, dx)[0]
        ct_b, st_b = math.cos(th_b), math.sin(th_b)
        out[CH_BOGIE + j] = -A[b + Z]
        rel = A[b + Y] + hgt[1 + j] * roll_acc_b
        out[CH_BOGIE_LAT + j] = rel
        out[CH_BOGIE_LAT_METER + j] = (rel + v2 * kappa_b * ct_b - g * st_b
                                       - (g * ct_b + v2 * kappa_b * st_b) * X[b + ROLL])
        out[CH_BOGIE_YAW + j] = A[b + YAW]
        out[CH_CBV + j] = -(V[cb + Z] - bx[1 + j] * V[cb + PITCH])
        out[CH_BV + j] = -V[b + Z]
        out[CH_CB_LAT_V + j] = V[cb + Y] + bx[1 + j] * V[cb + YAW] + hgt[CARBODY] * roll_rate
    for i in range(N_WHEELSETS):
        w = N_BODY_DOF * (WHEELSET1 + i)
        out[CH_WS + i] = -A[w + Z]
        out[CH_WS_Y + i] = X[w + Y]
        out[CH_WS_YAW + i] = X[w + YAW]
        h = 0.0
        for s in range(2):
            k = 2 * i + s
            p = out_wheel[i, s, 0]
            q = out_wheel[i, s, 1]
            out[CH_P + k] = p
            out[CH_Q + k] = q
            sg = -1.0 if s == LEFT else 1.0
            out[CH_QP + k] = sg * q / p if p > 1.0 else 0.0
            out[CH_UNLOAD + k] = (P0[i, s] - p) / P0[i, s]
            out[CH_ZR + k] = -rail_state[i, s, 9]  # elastic deflection, up +
            h += q
        out[CH_H + i] = h
    # strokes: vertical (mean of the sides; rows 2.. are z down, so extension = -row.q);
    # each the bodies' relative displacement, their frames' offsets included (on the DOF
    # alone a curve's chord offset l^2 / 2R would read as lateral stroke)
    for j in range(2):
        lat = 0.0
        latv = 0.0
        for n in range(N_VEHICLE_DOF):
            lat += veh.stroke_rows[j, n] * (X[n] + qf[n])
            latv += veh.stroke_rows[j, n] * (V[n] + vf[n])
        out[CH_LAT_STROKE + j] = lat - stroke_ref[j]
        out[CH_LAT_STROKE_RATE + j] = latv
        zs = 0.0
        zv = 0.0
        for side in range(2):
            r = 2 + 2 * j + side
            for n in range(N_VEHICLE_DOF):
                zs += veh.stroke_rows[r, n] * (X[n] + qf[n])
                zv += veh.stroke_rows[r, n] * (V[n] + vf[n])
        out[CH_STROKE + j] = -0.5 * zs - stroke_ref[2 + j]
        out[CH_STROKE_RATE + j] = -0.5 * zv
    for a in range(N_ACTUATORS):
        out[CH_U + a] = u[a]


def new_creep_state(n_runs: int) -> np.ndarray:
    """``BatchState.creep_state`` of ``n_runs`` runs with no contact's forces stored: the
    first step takes the laws' steady values."""
    state = np.zeros((n_runs, N_WHEELSETS, 2, 2, 4))
    state[..., 3] = np.nan
    return state


@njit(cache=True)
def new_frames():
    """Scratch of the force routine: frame poses and rates, two 35-vectors."""
    return np.zeros((4, N_BODIES, N_VEHICLE_DOF))


@njit(cache=True, inline="always")
def run_vehicle(veh, j):
    """Kernel run j's VehicleArrays from a BatchVehicle (views of its slot)."""
    s = veh.run[j]
    return VehicleArrays(veh.K[s], veh.C[s], veh.mass[s], veh.body_mass[s], veh.body_x,
                         veh.body_height, veh.actuator_rows, veh.actuator_sign, veh.yaw_damper_rows,
                         veh.bump_rows, veh.stroke_rows, veh.params[s])


@njit(cache=True, inline="always")
def run_contact(con, j):
    """Kernel run j's ContactArrays from a BatchContact (its variant's table)."""
    k = con.run[j]
    g = con.geometry[k]
    return ContactArrays(g[0], g[1], g[2], g[3], con.values[k], g[4], g[5], g[6], g[7],
                         con.hertz_table, con.kalker_table, con.plane_modulus,
                         con.shear_modulus, con.poisson, con.friction, con.law, con.n_strips,
                         con.n_cells)


@njit(cache=True, fastmath=FASTMATH)
def advance_run(b, n_steps, decimation, track_every, dt, state, veh, con, trk, exc, rec):
    """Advance kernel run b on its own vehicle and contact (``run_vehicle``,
    ``run_contact``). Every channel is recorded on every row whatever ``track_every`` (the
    rail under the wheels is the contact's own state here: nothing to save)."""
    out_wheel = np.zeros((N_WHEELSETS, 2, 3))
    rail_state = np.zeros((N_WHEELSETS, 2, 10))
    wheel_basis = np.zeros((N_WHEELSETS, trk.mode_omega2.shape[1]))
    scratch = np.zeros((2, 4, N_FIELDS))
    frames = new_frames()
    ws = new_fold_scratch(6, trk.fold_idx4.shape[0], trk.fold_block4.shape[0])
    Xb, Vb, Ab, Apb = state.X[b], state.V[b], state.A[b], state.Aprev[b]
    ub = state.actuator_force[b]
    dfb = state.damper_force[b]
    run_exc = RunExcitation(exc.support_first, exc.support_table[b], exc.rails[b],
                            exc.curve[b], exc.x0, exc.dx)
    P0 = state.P0[b]
    # views taken once, not on every step (see the vertical kernels' advance_run)
    stroke_ref = state.stroke_ref[b]
    run_rec = rec[b]
    # the run's clock, position and first-step flag in locals, stored once at the end (see
    # the vertical kernels' advance_run: aliasing and shared cache lines)
    t, x_lead, first, speed = state.t[b], state.x_lead[b], state.first[b], state.speed[b]
    # the curve frames' rates and accelerations differenced over one step's run: their
    # impulses then do not depend on where the steps fall (_body_loads)
    frame_step_m = speed * dt
    run = by_reference(RunArguments(Xb, Vb, Ab, ub, veh, con, trk, run_exc, P0, out_wheel,
                                    rail_state, wheel_basis, scratch, frames, dfb, ws,
                                    state.creep_state[b], dt))
    for n in range(n_steps):
        zhai_step(Xb, Vb, Ab, Apb, dt, first)
        first = False
        t += dt
        x_lead += speed * dt
        run_accelerations(run, x_lead, speed, frame_step_m)
        update_yaw_dampers(Vb, veh, dfb, dt, frames[3, 0])
        if decimation > 0 and (n + 1) % decimation == 0:
            record_channels(run, t, x_lead, stroke_ref, run_rec, (n + 1) // decimation - 1,
                            speed, frame_step_m)
    state.t[b], state.x_lead[b], state.first[b] = t, x_lead, first
    if n_steps == 0:  # the state as it stands: no time for the creep forces to relax
        run = by_reference(RunArguments(Xb, Vb, Ab, ub, veh, con, trk, run_exc, P0,
                                        out_wheel, rail_state, wheel_basis, scratch, frames,
                                        dfb, ws, state.creep_state[b], 0.0))
        run_accelerations(run, x_lead, speed, frame_step_m)
    record_channels(run, t, x_lead, stroke_ref, state.last, b, speed, frame_step_m)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def run_batch(n_steps, decimation, track_every, dt, state, veh, con, trk, exc, rec):
    """Advance every run by ``n_steps`` Zhai steps, runs spread over threads; ``veh`` a
    BatchVehicle, ``con`` a BatchContact (each run its own vehicle and contact variant)."""
    for b in prange(state.X.shape[0]):
        advance_run(b, n_steps, decimation, track_every, dt, state, run_vehicle(veh, b),
                    run_contact(con, b), trk, exc, rec)


@njit(cache=True)
def fd_jacobian(X, V, x_lead, speed, u, veh, con, trk, exc, P0, out_wheel, rail_state,
                wheel_basis, scratch, frames, damper_force, ws, creep_state, mass, h, wrt_x, J):
    """J[:, j] = (F(. + h e_j) - F(. - h e_j)) / 2h with F = M * accelerations, perturbing X
    (``wrt_x``) or V: the central differences of ``CoupledModel.jacobian`` in one compiled
    loop (the same arithmetic, column by column; no Python call per column)."""
    n = X.shape[0]
    Xp = X + 0.0
    Vp = V + 0.0
    Ap = np.zeros(n)
    Am = np.zeros(n)
    for j in range(n):
        if wrt_x:
            Xp[j] = X[j] + h
        else:
            Vp[j] = V[j] + h
        Ap[:] = 0.0
        accelerations(Xp, Vp, Ap, x_lead, speed, u, veh, con, trk, exc, P0, out_wheel,
                      rail_state, wheel_basis, scratch, frames, damper_force, ws, creep_state)
        if wrt_x:
            Xp[j] = X[j] - h
        else:
            Vp[j] = V[j] - h
        Am[:] = 0.0
        accelerations(Xp, Vp, Am, x_lead, speed, u, veh, con, trk, exc, P0, out_wheel,
                      rail_state, wheel_basis, scratch, frames, damper_force, ws, creep_state)
        if wrt_x:
            Xp[j] = X[j] + 0.0
        else:
            Vp[j] = V[j] + 0.0
        for i in range(n):
            J[i, j] = (Ap[i] * mass[i] - Am[i] * mass[i]) / (2 * h)

@njit(cache=True, fastmath=FASTMATH)
def run_batch_serial(n_steps, decimation, track_every, dt, state, veh, con, trk, exc, rec):
    """``run_batch`` on one thread."""
    for b in range(state.X.shape[0]):
        advance_run(b, n_steps, decimation, track_every, dt, state, run_vehicle(veh, b),
                    run_contact(con, b), trk, exc, rec)

# the batch kernels for compiled callers of vtgym.physics.bundle.run_model
register_batch_kernels(BatchState, run_batch_serial, run_batch)
