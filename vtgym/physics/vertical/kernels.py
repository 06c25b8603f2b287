"""Compiled physics of the vertical model: generalised forces and Zhai's explicit stepping.

All arrays are float64; batch state is shaped ``(n_envs, n_dof)`` so one kernel serves a
single run (a batch of one) and a vector of runs (``prange`` over the batch: each run's
substep loop is independent, so threads never synchronise inside it).

Internal convention (Zhai's book): vertical displacements positive DOWN, gravity +M g; a
point at distance +l ahead of a body's centre moves by Z - l beta. Recorded channels are
converted to the user's convention: positive UP, contact forces positive in compression.

DOF layout: vehicle 0..9 = [Zc, beta_c, Zt1, beta_t1, Zt2, beta_t2, Zw1, Zw2, Zw3, Zw4]
(wheel 1 leads), then the rail's modal coordinates, then the substructure DOFs.

Kernel arguments travel as named tuples (:data:`TrackGeometry`, :data:`TrackArrays`,
:data:`RunExcitation`, :data:`BatchState`, :data:`BatchExcitation`); the recorded
channels' offsets come from :data:`CHANNELS`, the model's declared layout.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..base import Channel, ChannelLayout
from ..bundle import register_batch_kernels
from ..byref import by_reference, dereference
from ..folding import (
    GRP_DISPLACEMENT,
    GRP_FORCE,
    add_class_forces,
    class_sums,
    class_sums_pair,
    gather_lanes,
    gather_lanes_combined,
    new_fold_scratch,
    scatter_lanes,
)
from ..integrator import zhai_step
from ..lanes import lane_axpy_many, lane_sums_many

VEHICLE_DOF_NAMES = ("carbody_z", "carbody_pitch", "bogie1_z", "bogie1_pitch", "bogie2_z",
                     "bogie2_pitch", "wheelset1_z", "wheelset2_z", "wheelset3_z",
                     "wheelset4_z")
N_VEHICLE_DOF = len(VEHICLE_DOF_NAMES)
CARBODY_Z, CARBODY_PITCH = 0, 1
BOGIE_Z = 2  # bogie j's bounce is BOGIE_Z + 2 j, its pitch the next DOF
WHEELSET_Z = 6  # wheelset i's bounce is WHEELSET_Z + i
N_WHEELS = 4

# vehicle parameter vector (half vehicle: one side)
VEHICLE_PARAMS = ("carbody_mass", "carbody_pitch_inertia", "bogie_mass", "bogie_pitch_inertia",
                  "wheelset_mass", "primary_stiffness", "primary_damping",
                  "secondary_stiffness", "secondary_damping", "half_bogie_spacing",
                  "half_wheelbase", "hertz_constant", "gravity")
V_MC, V_JC, V_MT, V_JT, V_MW, V_KP, V_CP, V_KS, V_CS, V_LC, V_LT, V_HERTZ, V_G = range(
    len(VEHICLE_PARAMS))
N_VEH_PARAMS = len(VEHICLE_PARAMS)

# recorded channels (user convention: up positive; contact forces positive in compression)
CHANNELS = ChannelLayout([
    Channel("t", (), "s", "time"),
    Channel("x_lead", (), "m", "leading wheel's distance from its start"),
    Channel("carbody_acc", (), "m/s^2", "car-body centre vertical acceleration (up +)"),
    Channel("carbody_acc_front", (), "m/s^2", "car body above the front bogie (up +)"),
    Channel("carbody_acc_rear", (), "m/s^2", "car body above the rear bogie (up +)"),
    Channel("bogie_acc", (2,), "m/s^2", "bogie accelerations (n, 2) (up +)"),
    Channel("wheelset_acc", (4,), "m/s^2", "wheelset accelerations (n, 4), wheel 1 leads"),
    Channel("wheel_rail_force", (4,), "N", "wheel-rail contact forces (n, 4), compression +"),
    Channel("rail_disp", (4,), "m", "rail displacement under each wheel (n, 4) (up +)"),
    Channel("rail_acc", (4,), "m/s^2",
            "rail acceleration under each wheel (modal part) (n, 4) (up +)"),
    Channel("secondary_stroke", (2,), "m",
            "secondary stroke, car body minus bogie (n, 2), from static equilibrium"),
    Channel("secondary_stroke_rate", (2,), "m/s", "its rate (n, 2)"),
    Channel("actuator_force", (2,), "N", "actuator forces (n, 2), pushing the car body up +"),
    Channel("carbody_vel", (2,), "m/s", "absolute car-body velocity above each bogie (up +)",
            saved=False),
    Channel("bogie_vel", (2,), "m/s", "absolute bogie velocities (up +)", saved=False),
    Channel("pad_force_lead", (), "N", "rail pad/fastener force nearest the leading wheel"),
    Channel("support_disp_lead", (), "m", "sleeper/slab displacement there (up +)"),
    Channel("carbody_pitch_acc", (), "rad/s^2", "car-body pitch acceleration (nose up +)"),
])
N_CHANNELS = CHANNELS.size
CH_T = CHANNELS.offset("t")
CH_X_LEAD = CHANNELS.offset("x_lead")
CH_CARBODY_ACC = CHANNELS.offset("carbody_acc")
CH_CARBODY_ACC_FRONT = CHANNELS.offset("carbody_acc_front")
CH_CARBODY_ACC_REAR = CHANNELS.offset("carbody_acc_rear")
CH_BOGIE_ACC = CHANNELS.offset("bogie_acc")
CH_WHEELSET_ACC = CHANNELS.offset("wheelset_acc")
CH_WHEEL_RAIL_FORCE = CHANNELS.offset("wheel_rail_force")
# the channels of the track's response, left out of a vehicle-only recording
TRACK_CHANNELS = ("rail_disp", "rail_acc", "pad_force_lead", "support_disp_lead")
CH_RAIL_DISP = CHANNELS.offset("rail_disp")
CH_RAIL_ACC = CHANNELS.offset("rail_acc")
CH_STROKE = CHANNELS.offset("secondary_stroke")
CH_STROKE_RATE = CHANNELS.offset("secondary_stroke_rate")
CH_ACTUATOR_FORCE = CHANNELS.offset("actuator_force")
CH_CARBODY_VEL = CHANNELS.offset("carbody_vel")
CH_BOGIE_VEL = CHANNELS.offset("bogie_vel")
CH_PAD_FORCE_LEAD = CHANNELS.offset("pad_force_lead")
CH_SUPPORT_DISP_LEAD = CHANNELS.offset("support_disp_lead")
CH_CARBODY_PITCH_ACC = CHANNELS.offset("carbody_pitch_acc")

# --- kernel argument structures
TrackGeometry = namedtuple("TrackGeometry", [
    "wheel_offsets",  # (4,) m behind the leading wheel
    "s_offset",  # m: modelled-track position of the leading wheel at x_lead = 0
    "length",  # m, modelled track (ring circumference or span)
    "basis",  # 0 ring (Fourier), 1 simply supported span (sine)
    "n_harmonics",
    "rail_mass_per_m",
    "support_spacing",  # m
    "span",  # m, leading to trailing wheel
    "structural_period",  # m: a sleeper bay, or a whole slab
])
TrackArrays = namedtuple("TrackArrays", [
    "mode_omega2",  # (n_modes,) rail modal stiffness (unit modal mass)
    "pad_k", "pad_c",  # (n_pads,) nominal pad/fastener stiffness and damping
    "pad_phi",  # (n_pads, n_modes) rail mode shapes at the pads
    "pad_sub_ptr", "pad_sub_idx", "pad_sub_coef",  # CSR: pad -> substructure DOFs
    "sub_inv_mass",  # (n_sub,)
    "elem_i", "elem_j", "elem_k", "elem_c",  # substructure spring-dampers (j = -1: ground)
    "elem_owner",  # support each element belongs to (-1: none)
    "elem_kind",  # 0 shear/other, 1 ballast under a sleeper (gap applies), 2 subgrade/mortar
    "residual_flexibility",  # table over one structural period, m/N
    "pad_uniform",  # (2,) the pads' common stiffness and damping, or (0,) if they differ
    "pad_one_dof",  # (1,) if every pad rests on one substructure DOF with coefficient 1, or (0,)
    # the elements' assembled stiffness and damping as diagonals (track.substructure_diagonals;
    # no offsets: the element loop)
    "dia_offset", "dia_k", "dia_c",
    "dia_span",  # (n_diagonals, 2): the rows holding each diagonal's nonzeros
    # the pad <-> mode projections folded by the supports' symmetry (track.PadModeFolding)
    "fold_rows", "fold_sign", "fold_idx4", "fold_block4",
    # (4, G): the substructure DOF under image m of group g, where every pad rests on one
    # DOF with coefficient 1 (pad_one_dof) and the pads fold; else (4, 0)
    "fold_image_dof",
])
RunExcitation = namedtuple("RunExcitation", [
    "profile_down",  # (n_grid,) rail irregularity, m, DOWN positive
    "x0", "dx",  # grid start and step, m
    "flat_table",  # (4, n) wheel-centre drop over one revolution, m
    "flat_circumference",  # m
    "support_first",  # absolute support number of support_table's first row
    "support_table",  # (n, 5) pad k, pad c, foundation k, foundation c factors, gap m
])
BatchExcitation = namedtuple("BatchExcitation", RunExcitation._fields)  # per-run arrays
BatchState = namedtuple("BatchState", [
    "X", "V", "A", "Aprev",  # (n_envs, n_dof)
    "t", "x_lead", "speed",  # (n_envs,)
    "first",  # (n_envs,) bool: the next step is the run's first (no previous acceleration)
    "actuator_force",  # (n_envs, 2) N, pushing the car body UP
    "stroke_ref",  # (n_envs, 2) static secondary strokes (reported as 0)
    "last",  # (n_envs, N_CHANNELS) the channels of the latest state
])
# one run's arguments of the force routine but its position, handed to it and to the
# recorder by reference (vtgym.physics.byref)
RunArguments = namedtuple("RunArguments", [
    "X", "V", "A", "u_up", "veh", "geo", "trk", "exc", "Yw", "P", "sup_row", "ws",
])


@njit(cache=True, inline="always")
def _wheel_position(x_lead, offset, s_offset, length, basis):
    s = x_lead - offset + s_offset
    if basis == 0:
        s = s - length * math.floor(s / length)
    return s


@njit(cache=True)
def _fill_mode_shapes(s, basis, nh, length, mrail, out):
    """Rail mode shapes at s (recurrence for cos/sin(k theta): no trig per mode)."""
    if out.shape[0] == 0:
        return
    a = math.sqrt(2.0 / (mrail * length))
    if basis == 0:
        th = 2.0 * math.pi * s / length
        c1, s1 = math.cos(th), math.sin(th)
        ck, sk = 1.0, 0.0
        out[0] = 1.0 / math.sqrt(mrail * length)
        for k in range(nh):
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            out[1 + 2 * k] = a * ck
            out[2 + 2 * k] = a * sk
    else:
        th = math.pi * s / length
        c1, s1 = math.cos(th), math.sin(th)
        ck, sk = 1.0, 0.0
        for k in range(nh):
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            out[k] = a * sk


@njit(cache=True, inline="always")
def _fill_mode_shapes4(s0, s1, s2, s3, basis, nh, length, mrail, out):
    """:func:`_fill_mode_shapes` at the four wheels at once: four independent recurrences
    interleaved, so their multiply latencies overlap instead of adding up."""
    if out.shape[1] == 0:
        return
    a = math.sqrt(2.0 / (mrail * length))
    w = (2.0 if basis == 0 else 1.0) * math.pi / length
    c10, s10 = math.cos(w * s0), math.sin(w * s0)
    c11, s11 = math.cos(w * s1), math.sin(w * s1)
    c12, s12 = math.cos(w * s2), math.sin(w * s2)
    c13, s13 = math.cos(w * s3), math.sin(w * s3)
    ck0, sk0, ck1, sk1, ck2, sk2, ck3, sk3 = 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0
    if basis == 0:
        a0 = 1.0 / math.sqrt(mrail * length)
        for i in range(4):
            out[i, 0] = a0
        for k in range(nh):
            ck0, sk0 = ck0 * c10 - sk0 * s10, sk0 * c10 + ck0 * s10
            ck1, sk1 = ck1 * c11 - sk1 * s11, sk1 * c11 + ck1 * s11
            ck2, sk2 = ck2 * c12 - sk2 * s12, sk2 * c12 + ck2 * s12
            ck3, sk3 = ck3 * c13 - sk3 * s13, sk3 * c13 + ck3 * s13
            out[0, 1 + 2 * k] = a * ck0
            out[0, 2 + 2 * k] = a * sk0
            out[1, 1 + 2 * k] = a * ck1
            out[1, 2 + 2 * k] = a * sk1
            out[2, 1 + 2 * k] = a * ck2
            out[2, 2 + 2 * k] = a * sk2
            out[3, 1 + 2 * k] = a * ck3
            out[3, 2 + 2 * k] = a * sk3
    else:
        for k in range(nh):
            ck0, sk0 = ck0 * c10 - sk0 * s10, sk0 * c10 + ck0 * s10
            ck1, sk1 = ck1 * c11 - sk1 * s11, sk1 * c11 + ck1 * s11
            ck2, sk2 = ck2 * c12 - sk2 * s12, sk2 * c12 + ck2 * s12
            ck3, sk3 = ck3 * c13 - sk3 * s13, sk3 * c13 + ck3 * s13
            out[0, k] = a * sk0
            out[1, k] = a * sk1
            out[2, k] = a * sk2
            out[3, k] = a * sk3


@njit(cache=True, inline="always")
def _profile_at(z0, x, x0, dx):
    """Linear interpolation of the (down-positive) irregularity; held at the ends."""
    u = (x - x0) / dx
    n = z0.shape[0]
    if u <= 0.0:
        return z0[0]
    if u >= n - 1:
        return z0[n - 1]
    i = int(u)
    f = u - i
    return z0[i] * (1.0 - f) + z0[i + 1] * f


# Reassociation lets LLVM vectorise the modal dot products and axpys (the bulk of the
# work); NaN/inf semantics are kept so that a diverging run is still detected.
FASTMATH = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True, inline="always")
def _residual_flexibility(s, period, res_tab):
    """Static flexibility of the truncated rail modes at s (periodic over the track's
    structural period: a sleeper bay, or a whole slab)."""
    n = res_tab.shape[0]
    if n == 0:
        return 0.0
    u = (s / period) % 1.0 * (n - 1)
    i = min(int(u), n - 2)
    f = u - i
    return res_tab[i] * (1.0 - f) + res_tab[i + 1] * f


@njit(cache=True)
def _contact_force(delta, ch, r):
    """Hertz spring in series with the residual rail flexibility r (m/N).

    Solves G P^(2/3) + r P = delta for P >= 0 (G = ch^(-2/3)); with r = 0 this is
    P = ch delta^(3/2). In y = P^(1/3) the residual g(y) = G y^2 + r y^3 - delta is convex
    and increasing, so Newton from y0 = sqrt(delta / G) (the r = 0 root, to the right of
    the solution) converges monotonically.
    """
    return _hertz_in_series(delta, ch, ch ** (-2.0 / 3.0), r)


@njit(cache=True)
def _hertz_in_series(delta, ch, G, r):
    """:func:`_contact_force` with G = ch^(-2/3) given (a power per step, not per wheel)."""
    if delta <= 0.0:
        return 0.0
    if r == 0.0:
        return ch * delta * math.sqrt(delta)
    y = math.sqrt(delta / G)
    for _ in range(30):
        gy = G * y * y + r * y * y * y - delta
        step = gy / (2.0 * G * y + 3.0 * r * y * y)
        y -= step
        if step < 1e-15 * y:
            break
    return y * y * y


@njit(cache=True, inline="always")
def _support_index(p, x_lead, geo):
    """Absolute support number of modelled pad p (on a ring: in the lap nearest the
    vehicle's centre, so a support's properties change only far from the wheels)."""
    x_p = (p + 0.5) * geo.support_spacing - geo.s_offset
    if geo.basis == 0:
        x_centre = x_lead - 0.5 * geo.span
        x_p += geo.length * math.floor((x_centre - x_p) / geo.length + 0.5)
    return int(math.floor(x_p / geo.support_spacing))


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _vehicle_forces(X, V, A, u_up, veh):
    """Secondary suspensions (+ actuators), primary suspensions and gravity, into A."""
    lc = veh[V_LC]
    lt = veh[V_LT]
    ks, cs, kp, cp = veh[V_KS], veh[V_CS], veh[V_KP], veh[V_CP]
    # secondary suspensions (+ actuators) between car body and bogie j
    for j in range(2):
        lj = lc if j == 0 else -lc
        zb = BOGIE_Z + 2 * j
        stroke = X[zb] - (X[CARBODY_Z] - lj * X[CARBODY_PITCH])
        rate = V[zb] - (V[CARBODY_Z] - lj * V[CARBODY_PITCH])
        fs = ks * stroke + cs * rate - u_up[j]  # on the car body, down positive
        A[CARBODY_Z] += fs
        A[CARBODY_PITCH] -= lj * fs
        A[zb] -= fs
    # primary suspensions between bogie j and its wheels
    for i in range(N_WHEELS):
        zb = BOGIE_Z + 2 * (i // 2)
        li = lt if i % 2 == 0 else -lt
        stroke = X[WHEELSET_Z + i] - (X[zb] - li * X[zb + 1])
        rate = V[WHEELSET_Z + i] - (V[zb] - li * V[zb + 1])
        fp = kp * stroke + cp * rate
        A[zb] += fp
        A[zb + 1] -= li * fp
        A[WHEELSET_Z + i] -= fp
    g = veh[V_G]
    A[CARBODY_Z] += veh[V_MC] * g
    A[BOGIE_Z] += veh[V_MT] * g
    A[BOGIE_Z + 2] += veh[V_MT] * g
    for i in range(N_WHEELS):
        A[WHEELSET_Z + i] += veh[V_MW] * g


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _contact_forces(X, A, x_lead, veh, geo, trk, exc, Yw, P):
    """Hertz wheel-rail springs (loss of contact allowed) into A; the rail mode shapes
    under the wheels are left in Yw and the contact forces in P."""
    nm = trk.mode_omega2.shape[0]
    r0 = N_VEHICLE_DOF
    ch = veh[V_HERTZ]
    G = ch ** (-2.0 / 3.0)
    flat_tab = exc.flat_table
    n_flat = flat_tab.shape[1]
    off, so, L, bs = geo.wheel_offsets, geo.s_offset, geo.length, geo.basis
    _fill_mode_shapes4(_wheel_position(x_lead, off[0], so, L, bs),
                       _wheel_position(x_lead, off[1], so, L, bs),
                       _wheel_position(x_lead, off[2], so, L, bs),
                       _wheel_position(x_lead, off[3], so, L, bs),
                       bs, geo.n_harmonics, L, geo.rail_mass_per_m, Yw)
    for i in range(N_WHEELS):
        s = _wheel_position(x_lead, off[i], so, L, bs)
        zr = 0.0
        for k in range(nm):
            zr += Yw[i, k] * X[r0 + k]
        delta = X[WHEELSET_Z + i] - zr - _profile_at(exc.profile_down,
                                                     x_lead - geo.wheel_offsets[i], exc.x0,
                                                     exc.dx)
        if n_flat > 0:  # wheel-fixed defect: repeats every revolution (x_lead mod 2 pi R)
            u = (x_lead / exc.flat_circumference) % 1.0 * (n_flat - 1)
            q = min(int(u), n_flat - 2)
            f = u - q
            delta -= flat_tab[i, q] * (1.0 - f) + flat_tab[i, q + 1] * f
        p = _hertz_in_series(delta, ch, G, _residual_flexibility(s, geo.structural_period,
                                                                 trk.residual_flexibility))
        P[i] = p
        A[WHEELSET_Z + i] -= p
        for k in range(nm):
            A[r0 + k] += p * Yw[i, k]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _support_rows(x_lead, geo, trk, exc, sup_row):
    """Which row of the run's support-defect table each pad uses (-1: intact)."""
    n_sup = exc.support_table.shape[0]
    for p_i in range(trk.pad_k.shape[0]):
        row = _support_index(p_i, x_lead, geo) - exc.support_first
        sup_row[p_i] = row if 0 <= row < n_sup else -1


@njit(cache=True, fastmath=FASTMATH, inline="always")
def csr_row_dot(ptr, idx, coef, row, X, V, s0):
    """(sum coef[q] X[s0 + idx[q]], the same of V) over row ``row`` of a CSR coupling (a
    pad's or an element's substructure DOFs); shared by the vertical and spatial kernels."""
    d = 0.0
    dv = 0.0
    for q in range(ptr[row], ptr[row + 1]):
        d += coef[q] * X[s0 + idx[q]]
        dv += coef[q] * V[s0 + idx[q]]
    return d, dv


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _pad_ends(p_i, X, V, phi, psp, psi, psc):
    """(rail displacement, rail velocity, support displacement, support velocity) at pad
    p_i (down positive): the rail's modal sum and the substructure's CSR gather."""
    r0 = N_VEHICLE_DOF
    nm = phi.shape[1]
    s0 = r0 + nm
    zr = 0.0
    vr = 0.0
    for k in range(nm):
        zr += phi[p_i, k] * X[r0 + k]
        vr += phi[p_i, k] * V[r0 + k]
    ws, vs = csr_row_dot(psp, psi, psc, p_i, X, V, s0)
    return zr, vr, ws, vs


@njit(cache=True, inline="always")
def _foundation_defect(k_e, c_e, d, dv, kind, sup_tab, row):
    """A substructure element under a defective support (support-table row ``row``): its
    stiffness and damping scaled by the foundation factors and, for the ballast under a
    hanging sleeper (kind 1), the gap: it acts only once the gap has closed. Returns
    (k, c, compression, its rate). Shared by the vertical and spatial kernels."""
    k_e *= sup_tab[row, 2]
    c_e *= sup_tab[row, 3]
    gap = sup_tab[row, 4]
    if kind == 1 and gap > 0.0:
        if d > gap:
            d -= gap
        else:
            d = 0.0
            dv = 0.0
    return k_e, c_e, d, dv


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _pad_force(p_i, zr, vr, X, V, s0, trk, sup_tab, sup_row):
    """Force of pad p_i (compression +) at rail motion (zr, vr), added to the substructure
    DOFs under it; the pad's support-defect factors applied."""
    ws, vs = csr_row_dot(trk.pad_sub_ptr, trk.pad_sub_idx, trk.pad_sub_coef, p_i, X, V, s0)
    kf = trk.pad_k[p_i]
    cf = trk.pad_c[p_i]
    if sup_tab.shape[0] > 0 and sup_row[p_i] >= 0:
        kf *= sup_tab[sup_row[p_i], 0]
        cf *= sup_tab[sup_row[p_i], 1]
    return kf * (zr - ws) + cf * (vr - vs)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def banded_forces(X, V, A, s0, offsets, spans, dk, dc):
    """A[s0 + r] -= sum_d dk[d, r] X[s0 + r + offsets[d]] + dc[d, r] V[...]: a substructure's
    spring-dampers as the diagonals of their assembled matrices
    (:func:`vtgym.physics.track.element_diagonals`), each over the rows that hold its
    nonzeros (``spans``, :func:`vtgym.physics.track.diagonal_spans`); shared by the
    vertical and spatial kernels. Through slices, so every index is provably >= 0: numba's
    negative-index wrap per element kept the loop from vectorising (measured 1.15 -> 0.24
    us, vertical)."""
    for d in range(offsets.shape[0]):
        o = offsets[d]
        lo = spans[d, 0]
        hi = spans[d, 1]
        x = X[s0 + lo + o:s0 + hi + o]
        v = V[s0 + lo + o:s0 + hi + o]
        a = A[s0 + lo:s0 + hi]
        k_d = dk[d, lo:hi]
        c_d = dc[d, lo:hi]
        for r in range(hi - lo):
            a[r] -= k_d[r] * x[r] + c_d[r] * v[r]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _element_deformation(e, X, V, s0, ei, ej):
    """(DOF i, DOF j or -1, compression, its rate) of substructure element e (j = -1:
    to the ground)."""
    i = s0 + ei[e]
    j = ej[e]
    d = X[i]
    dv = V[i]
    if j >= 0:
        d -= X[s0 + j]
        dv -= V[s0 + j]
    return i, j, d, dv


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _uniform_pads(g, w0, w1, w2, w3, kp, cp, X, V, A, s0, trk, g4):
    """The four image pads of fold group g on a track of alike, intact pads: from the
    group's class sums w of k q + c q' (the rail's share of each pad force), each pad's
    force, onto its substructure DOFs and, signed by class, back onto the rail lanes."""
    rows, sign = trk.fold_rows, trk.fold_sign
    psp, psi, psc = trk.pad_sub_ptr, trk.pad_sub_idx, trk.pad_sub_coef
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    f3 = 0.0
    one_dof = trk.pad_one_dof.shape[0] > 0
    for m in range(4):
        p_i = rows[g, m]
        w_rail = sign[m, 0] * w0 + sign[m, 1] * w1 + sign[m, 2] * w2 + sign[m, 3] * w3
        if one_dof:  # each pad on one substructure DOF, coefficient 1 (a sleeper)
            i = s0 + psi[p_i]
            f = w_rail - (kp * X[i] + cp * V[i])
            A[i] += f
        else:
            ws, vs = csr_row_dot(psp, psi, psc, p_i, X, V, s0)
            f = w_rail - (kp * ws + cp * vs)
            for e in range(psp[p_i], psp[p_i + 1]):
                A[s0 + psi[e]] += psc[e] * f
        f0 += sign[m, 0] * f
        f1 += sign[m, 1] * f
        f2 += sign[m, 2] * f
        f3 += sign[m, 3] * f
    add_class_forces(trk.fold_block4, g, g4, 0, f0, f1, f2, f3)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _uniform_sleeper_pads(X, V, A, s0, kp, cp, trk, ws):
    """Alike, intact pads, each on one substructure DOF (a sleeper), folded: every group's
    four class sums of the rail's k q + c q' (its share of the pad forces) first, then the
    images' forces and their class sums with the groups as the contiguous, vectorised
    dimension (one loop per image, where a group's four images took scalar code each), then
    each group's forces onto the rail lanes. The arithmetic of :func:`_uniform_pads`."""
    block4, sign, image_dof = trk.fold_block4, trk.fold_sign, trk.fold_image_dof
    n_groups, n_rows = block4.shape[0], block4.shape[1]
    # (4, G) each: the groups' class sums, the images' forces, their class sums
    w, f_img, f_cls = ws.grp[GRP_DISPLACEMENT, 0], ws.rows, ws.grp[GRP_FORCE, 0]
    lane_sums_many(block4, 0, n_rows * 4, ws.q4, 0, n_rows, n_groups, w, 0, n_groups)
    w0, w1, w2, w3 = w[0], w[1], w[2], w[3]
    for m in range(4):
        # image m of every group: the rail's share minus the sleeper's, onto the sleeper
        s_0, s_1, s_2, s_3 = sign[m, 0], sign[m, 1], sign[m, 2], sign[m, 3]
        dof = image_dof[m]
        f_m = f_img[m]
        for g in range(n_groups):
            i = s0 + dof[g]
            f_m[g] = (s_0 * w0[g] + s_1 * w1[g] + s_2 * w2[g] + s_3 * w3[g]
                      - (kp * X[i] + cp * V[i]))
        for g in range(n_groups):
            A[s0 + dof[g]] += f_m[g]
    f0, f1, f2, f3 = f_img[0], f_img[1], f_img[2], f_img[3]
    for c in range(4):
        # the images' forces, signed by class (the fold's transpose)
        s_0, s_1, s_2, s_3 = sign[0, c], sign[1, c], sign[2, c], sign[3, c]
        f_c = f_cls[c]
        for g in range(n_groups):
            f_c[g] = s_0 * f0[g] + s_1 * f1[g] + s_2 * f2[g] + s_3 * f3[g]
    lane_axpy_many(ws.g4, 0, f_cls, 0, n_groups, block4, 0, n_rows * 4, n_rows, n_groups)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _track_forces(X, V, A, trk, exc, sup_row, ws):
    """Rail bending, pads (rail <-> substructure) and substructure elements into A."""
    # the arrays as locals: LLVM then keeps their pointers and extents out of the loops
    w2, pad_k, phi = trk.mode_omega2, trk.pad_k, trk.pad_phi
    psp, psi, psc = trk.pad_sub_ptr, trk.pad_sub_idx, trk.pad_sub_coef
    ei, ej, ek, ec = trk.elem_i, trk.elem_j, trk.elem_k, trk.elem_c
    eo, ekind = trk.elem_owner, trk.elem_kind
    sup_tab = exc.support_table
    nm = w2.shape[0]
    r0 = N_VEHICLE_DOF
    s0 = r0 + nm
    # rail bending (modal stiffness)
    for k in range(nm):
        A[r0 + k] -= w2[k] * X[r0 + k]
    n_sup = sup_tab.shape[0]
    rows, sign, block4 = trk.fold_rows, trk.fold_sign, trk.fold_block4
    if rows.shape[0] > 0 and trk.pad_uniform.shape[0] > 0 and n_sup == 0:
        # pads alike and intact: each pad's force is its share of k z_r + c v_r of the rail
        # (one class sum per class, not two) minus the same of its support's motion
        kp, cp = trk.pad_uniform[0], trk.pad_uniform[1]
        g4 = ws.g4
        gather_lanes_combined(X, V, r0, trk.fold_idx4, ws, 0, kp, cp)
        n_groups = rows.shape[0]
        if trk.fold_image_dof.shape[1] == n_groups:  # each pad on one DOF (sleepers)
            _uniform_sleeper_pads(X, V, A, s0, kp, cp, trk, ws)
        else:
            for g in range(0, n_groups - 1, 2):  # two groups at a time (class_sums_pair)
                a0, a1, a2, a3, b0, b1, b2, b3 = class_sums_pair(block4, g, ws.q4, 0)
                _uniform_pads(g, a0, a1, a2, a3, kp, cp, X, V, A, s0, trk, g4)
                _uniform_pads(g + 1, b0, b1, b2, b3, kp, cp, X, V, A, s0, trk, g4)
            if n_groups % 2:
                g = n_groups - 1
                # an odd count's last group alone (class_sums of q4 twice: once a step)
                a0, a1, a2, a3, _, _, _, _ = class_sums(block4, g, ws.q4, ws.q4, 0)
                _uniform_pads(g, a0, a1, a2, a3, kp, cp, X, V, A, s0, trk, g4)
        scatter_lanes(A, r0, trk.fold_idx4, g4, 0, -1.0)
    elif rows.shape[0] > 0:
        # pads in groups of four mirror images (vtgym.physics.folding)
        q4, v4, g4 = ws.q4, ws.v4, ws.g4
        gather_lanes(X, V, r0, trk.fold_idx4, ws, 0)
        for g in range(rows.shape[0]):
            a0, a1, a2, a3, b0, b1, b2, b3 = class_sums(block4, g, q4, v4, 0)
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            f3 = 0.0
            for m in range(4):
                zr = sign[m, 0] * a0 + sign[m, 1] * a1 + sign[m, 2] * a2 + sign[m, 3] * a3
                vr = sign[m, 0] * b0 + sign[m, 1] * b1 + sign[m, 2] * b2 + sign[m, 3] * b3
                p_i = rows[g, m]
                f = _pad_force(p_i, zr, vr, X, V, s0, trk, sup_tab, sup_row)
                for e in range(psp[p_i], psp[p_i + 1]):
                    A[s0 + psi[e]] += psc[e] * f
                f0 += sign[m, 0] * f
                f1 += sign[m, 1] * f
                f2 += sign[m, 2] * f
                f3 += sign[m, 3] * f
            add_class_forces(block4, g, g4, 0, f0, f1, f2, f3)
        scatter_lanes(A, r0, trk.fold_idx4, g4, 0, -1.0)
    else:
        # dense: each pad's rail motion by its mode shapes, its force back onto them
        for p_i in range(pad_k.shape[0]):
            zr = 0.0
            vr = 0.0
            for k in range(nm):
                zr += phi[p_i, k] * X[r0 + k]
                vr += phi[p_i, k] * V[r0 + k]
            f = _pad_force(p_i, zr, vr, X, V, s0, trk, sup_tab, sup_row)
            for k in range(nm):
                A[r0 + k] -= f * phi[p_i, k]
            for e in range(psp[p_i], psp[p_i + 1]):
                A[s0 + psi[e]] += psc[e] * f
    # substructure elements (sleeper-ballast, subgrade, shear; slab modes on mortar)
    dia_off = trk.dia_offset
    if dia_off.shape[0] > 0:
        # their nominal forces as a banded product; then, under defective supports, each
        # affected element's defective force in place of its nominal one
        banded_forces(X, V, A, s0, dia_off, trk.dia_span, trk.dia_k, trk.dia_c)
        if n_sup > 0:
            for e in range(ei.shape[0]):
                if eo[e] < 0 or ekind[e] == 0 or sup_row[eo[e]] < 0:
                    continue
                i, j, d, dv = _element_deformation(e, X, V, s0, ei, ej)
                k_e, c_e, dd, ddv = _foundation_defect(ek[e], ec[e], d, dv, ekind[e], sup_tab,
                                                       sup_row[eo[e]])
                f = (k_e * dd + c_e * ddv) - (ek[e] * d + ec[e] * dv)
                A[i] -= f
                if j >= 0:
                    A[s0 + j] += f
        return
    for e in range(ei.shape[0]):
        i, j, d, dv = _element_deformation(e, X, V, s0, ei, ej)
        k_e = ek[e]
        c_e = ec[e]
        if n_sup > 0 and eo[e] >= 0 and ekind[e] != 0:
            row = sup_row[eo[e]]
            if row >= 0:
                k_e, c_e, d, dv = _foundation_defect(k_e, c_e, d, dv, ekind[e], sup_tab, row)
        f = k_e * d + c_e * dv
        A[i] -= f
        if j >= 0:
            A[s0 + j] += f


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _divide_by_mass(A, veh, trk):
    A[CARBODY_Z] /= veh[V_MC]
    A[CARBODY_PITCH] /= veh[V_JC]
    for j in range(2):
        A[BOGIE_Z + 2 * j] /= veh[V_MT]
        A[BOGIE_Z + 2 * j + 1] /= veh[V_JT]
    for i in range(N_WHEELS):
        A[WHEELSET_Z + i] /= veh[V_MW]
    # rail modes are mass-normalised (unit modal mass)
    s0 = N_VEHICLE_DOF + trk.mode_omega2.shape[0]
    sub_minv = trk.sub_inv_mass
    a = A[s0:s0 + sub_minv.shape[0]]  # a slice: provably non-negative indices (vectorises)
    for i in range(sub_minv.shape[0]):
        a[i] *= sub_minv[i]


# No reference counting inside the force routine and the recorder (numba's _nrt=False):
# they allocate nothing, and the parts they inline would otherwise incref/decref every
# array of the named argument tuples on each call (about 10 % of the step).
@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def accelerations(X, V, A, x_lead, u_up, veh, geo, trk, exc, Yw, P, sup_row, ws):
    """Generalised forces -> accelerations A for one run.

    X, V, A: (n_dof,) state and output; u_up: (2,) actuator forces, positive pushing the car
    body UP; ``geo``, ``trk``: :data:`TrackGeometry`, :data:`TrackArrays`; ``exc``: this
    run's :data:`RunExcitation`; Yw: (4, n_modes) scratch for the rail mode shapes under the
    wheels (left filled on return); P: (4,) wheel-rail forces (output); sup_row: (n_pads,)
    scratch, each pad's support-table row; ws: this run's :data:`vtgym.physics.folding.FoldScratch`.
    """
    run_accelerations(by_reference(RunArguments(X, V, A, u_up, veh, geo, trk, exc, Yw, P,
                                                sup_row, ws)), x_lead)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def run_accelerations(run, x_lead):
    """:func:`accelerations` on the run's other arguments by reference (``run``: its
    :data:`RunArguments`, :func:`vtgym.physics.byref.by_reference`): the loops' form, one
    pointer passed a step instead of ~390 words."""
    X, V, A, u_up, veh, geo, trk, exc, Yw, P, sup_row, ws = dereference(run)
    for i in range(X.shape[0]):
        A[i] = 0.0
    _vehicle_forces(X, V, A, u_up, veh)
    _contact_forces(X, A, x_lead, veh, geo, trk, exc, Yw, P)
    if exc.support_table.shape[0] > 0:
        _support_rows(x_lead, geo, trk, exc, sup_row)
    _track_forces(X, V, A, trk, exc, sup_row, ws)
    _divide_by_mass(A, veh, trk)


@njit(cache=True, fastmath=FASTMATH, _nrt=False)
def record_channels(run, t, x_lead, stroke_ref, rows, row, track=True):
    """User-facing signals (up positive) of one run's current state into ``rows[row]``
    (the row taken here, where no reference is counted: see :func:`advance_run`); ``run``:
    the run's :data:`RunArguments` by reference (the state, mode shapes and forces after
    :func:`run_accelerations`).

    Secondary strokes are measured from ``stroke_ref`` (the static equilibrium). Without
    ``track`` the track's channels (:data:`TRACK_CHANNELS`: the rail under the wheels, the
    pad and support under the leading one) are left NaN: they cost a modal sum per wheel.
    """
    args = dereference(run)
    X, V, A, u_up, veh = args.X, args.V, args.A, args.u_up, args.veh
    geo, trk, Yw, P = args.geo, args.trk, args.Yw, args.P
    out = rows[row]
    nm = trk.mode_omega2.shape[0]
    r0 = N_VEHICLE_DOF
    lc = veh[V_LC]
    out[CH_T] = t
    out[CH_X_LEAD] = x_lead
    out[CH_CARBODY_ACC] = -A[CARBODY_Z]
    out[CH_CARBODY_ACC_FRONT] = -(A[CARBODY_Z] - lc * A[CARBODY_PITCH])
    out[CH_CARBODY_ACC_REAR] = -(A[CARBODY_Z] + lc * A[CARBODY_PITCH])
    for j in range(2):
        out[CH_BOGIE_ACC + j] = -A[BOGIE_Z + 2 * j]
    for i in range(N_WHEELS):
        out[CH_WHEELSET_ACC + i] = -A[WHEELSET_Z + i]
        out[CH_WHEEL_RAIL_FORCE + i] = P[i]
        if not track:
            out[CH_RAIL_DISP + i] = np.nan
            out[CH_RAIL_ACC + i] = np.nan
            continue
        zr = 0.0
        ar = 0.0
        for k in range(nm):
            zr += Yw[i, k] * X[r0 + k]
            ar += Yw[i, k] * A[r0 + k]
        # the rail under the wheel also deflects by the truncated modes' static share r P
        s_i = _wheel_position(x_lead, geo.wheel_offsets[i], geo.s_offset, geo.length,
                              geo.basis)
        out[CH_RAIL_DISP + i] = -(zr + _residual_flexibility(s_i, geo.structural_period,
                                                             trk.residual_flexibility) * P[i])
        out[CH_RAIL_ACC + i] = -ar
    for j in range(2):
        lj = lc if j == 0 else -lc
        zb = BOGIE_Z + 2 * j
        out[CH_STROKE + j] = X[zb] - (X[CARBODY_Z] - lj * X[CARBODY_PITCH]) - stroke_ref[j]
        out[CH_STROKE_RATE + j] = V[zb] - (V[CARBODY_Z] - lj * V[CARBODY_PITCH])
        out[CH_ACTUATOR_FORCE + j] = u_up[j]
        out[CH_CARBODY_VEL + j] = -(V[CARBODY_Z] - lj * V[CARBODY_PITCH])
        out[CH_BOGIE_VEL + j] = -V[zb]
    # pad and support under the leading wheel (supports at (i + 1/2) * spacing); the pad's
    # nominal stiffness (support defects aside)
    n_pads = trk.pad_k.shape[0]
    if not track:
        out[CH_PAD_FORCE_LEAD] = np.nan
        out[CH_SUPPORT_DISP_LEAD] = np.nan
    elif n_pads > 0:
        s = _wheel_position(x_lead, geo.wheel_offsets[0], geo.s_offset, geo.length, geo.basis)
        p_i = min(max(int(s / geo.support_spacing), 0), n_pads - 1)
        zr, vr, ws, vs = _pad_ends(p_i, X, V, trk.pad_phi, trk.pad_sub_ptr, trk.pad_sub_idx,
                                   trk.pad_sub_coef)
        out[CH_PAD_FORCE_LEAD] = trk.pad_k[p_i] * (zr - ws) + trk.pad_c[p_i] * (vr - vs)
        out[CH_SUPPORT_DISP_LEAD] = -ws
    else:
        out[CH_PAD_FORCE_LEAD] = 0.0
        out[CH_SUPPORT_DISP_LEAD] = 0.0
    out[CH_CARBODY_PITCH_ACC] = A[CARBODY_PITCH]  # nose up positive (beta > 0 lifts the front)


@njit(cache=True, fastmath=FASTMATH)
def advance_run(b, n_steps, decimation, track_every, dt, state, veh, geo, trk, exc, rec):
    """Advance run ``b`` of the batch by ``n_steps`` Zhai steps (see :func:`run_batch`).

    ``veh`` is (n_envs, N_VEH_PARAMS): each run may carry its own vehicle parameters;
    ``exc`` is the :data:`BatchExcitation` (per-run arrays)."""
    nm = trk.mode_omega2.shape[0]
    Yw = np.zeros((N_WHEELS, nm))
    P = np.zeros(N_WHEELS)
    sup_row = np.full(trk.pad_k.shape[0], -1, dtype=np.int64)
    ws = new_fold_scratch(1, trk.fold_idx4.shape[0], trk.fold_block4.shape[0])
    Xb = state.X[b]
    Vb = state.V[b]
    Ab = state.A[b]
    Apb = state.Aprev[b]
    ub = state.actuator_force[b]
    vb = veh[b]
    # views taken once: one taken on every step (the record's row) would incref and decref
    # the counter the whole batch shares, an atomic whose cache line the threads of a
    # parallel batch bounce between the cores (record_channels takes the row)
    stroke_ref = state.stroke_ref[b]
    run_rec = rec[b]
    run_exc = RunExcitation(exc.profile_down[b], exc.x0, exc.dx, exc.flat_table[b],
                            exc.flat_circumference, exc.support_first, exc.support_table[b])
    # the run's clock, position and first-step flag in locals, stored once at the end: a
    # store to state.t/x_lead on every step kept LLVM from holding the run's other values
    # in registers across it (arrays may alias), and the batch's runs share those arrays'
    # cache lines (threads would bounce them between the cores)
    t, x_lead, first = state.t[b], state.x_lead[b], state.first[b]
    speed = state.speed[b]
    # the force routine's and the recorder's arguments by reference (vtgym.physics.byref)
    run = by_reference(RunArguments(Xb, Vb, Ab, ub, vb, geo, trk, run_exc, Yw, P, sup_row,
                                    ws))
    for n in range(n_steps):
        zhai_step(Xb, Vb, Ab, Apb, dt, first)
        first = False
        t += dt
        x_lead += speed * dt
        run_accelerations(run, x_lead)
        if decimation > 0 and (n + 1) % decimation == 0:
            # the track's channels (a modal sum per wheel) only where asked for
            track = track_every > 0 and (n + 1) % track_every == 0
            record_channels(run, t, x_lead, stroke_ref, run_rec, (n + 1) // decimation - 1,
                            track)
    state.t[b], state.x_lead[b], state.first[b] = t, x_lead, first
    # the scratch (mode shapes, contact forces) is current unless no step was taken
    if n_steps == 0:
        run_accelerations(run, x_lead)
    record_channels(run, t, x_lead, stroke_ref, state.last, b)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def run_batch(n_steps, decimation, track_every, dt, state, veh, geo, trk, exc, rec):
    """Advance every run of the batch by ``n_steps`` Zhai steps, runs spread over threads.

    Zhai's explicit two-step method (psi = phi = 1/2; the first step of a run uses
    psi = phi = 0, having no previous acceleration):
      X+ = X + V dt + (1/2 + psi) A dt^2 - psi A- dt^2
      V+ = V + (1 + phi) A dt - phi A- dt
    ``state``: :data:`BatchState`; ``exc``: :data:`BatchExcitation`. Every
    ``decimation``-th step's channels go to ``rec[b, n // decimation]`` (0: none), the
    track's (:data:`TRACK_CHANNELS`) on the rows of steps n (counted from 1 in this call)
    that are multiples of ``track_every``, left NaN on the others (``track_every`` 1: every
    row; 0: none, the vehicle's channels alone); the final state's channels always go to
    ``state.last[b]``, all of them. Runs never synchronise inside.
    """
    for b in prange(state.X.shape[0]):
        advance_run(b, n_steps, decimation, track_every, dt, state, veh, geo, trk, exc, rec)


@njit(cache=True, fastmath=FASTMATH)
def run_batch_serial(n_steps, decimation, track_every, dt, state, veh, geo, trk, exc, rec):
    """:func:`run_batch` on the calling thread (no parallel-region launch: for one run and
    short calls, e.g. a control step)."""
    for b in range(state.X.shape[0]):
        advance_run(b, n_steps, decimation, track_every, dt, state, veh, geo, trk, exc, rec)


@njit(cache=True)
def fd_jacobian(X, V, x_lead, u, veh, geo, trk, exc, Yw, P, sup_row, ws, mass, h, wrt_x, J):
    """J[:, j] = (F(. + h e_j) - F(. - h e_j)) / 2h with F = mass * accelerations,
    perturbing X (``wrt_x``) or V: ``CoupledModel.jacobian``'s central differences in one
    compiled loop, the same arithmetic (X + 0.0 where numpy adds a zero, the products with
    the masses before the difference), without a Python call per column."""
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
        accelerations(Xp, Vp, Ap, x_lead, u, veh, geo, trk, exc, Yw, P, sup_row, ws)
        if wrt_x:
            Xp[j] = X[j] - h
        else:
            Vp[j] = V[j] - h
        accelerations(Xp, Vp, Am, x_lead, u, veh, geo, trk, exc, Yw, P, sup_row, ws)
        if wrt_x:
            Xp[j] = X[j] + 0.0
        else:
            Vp[j] = V[j] + 0.0
        for i in range(n):
            J[i, j] = (Ap[i] * mass[i] - Am[i] * mass[i]) / (2 * h)

# the batch kernels for compiled callers of vtgym.physics.bundle.run_model
register_batch_kernels(BatchState, run_batch_serial, run_batch)
