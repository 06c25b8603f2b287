"""The spatial model's vehicle: 35 DOF of seven rigid bodies and their suspensions.

Bodies: car body, two bogie frames (front = 1), four wheelsets (wheelset 1 leads). Each
body has five DOF in the order (lateral y, vertical z, roll phi, pitch beta, yaw psi); a
wheelset's fourth DOF is its spin perturbation (rotation about the axle relative to the
nominal rolling), which the axle boxes do not follow.

Frame (Zhai's): x forward (running direction), y towards the RIGHT rail, z DOWN; rotations
by the right-hand rule about those axes, so positive roll moves the right side down,
positive pitch lifts the nose (as in the vertical model: a point ahead moves by Z - l beta),
positive yaw turns the nose to the right. A point at offset r = (a, b, h) from a body's
centre of gravity moves by u = t + theta x r (small rotations):

    u_x = beta h - psi b,   u_y = y + psi a - phi h,   u_z = z + phi b - beta a.

Every suspension component is an element between a point of one body and a point of another
along one axis; its elongation is a linear function of the 35 DOF, Delta = G_e q, so the
linear suspension is K = G^T diag(k) G and C = G^T diag(c) G (symmetric by construction;
the heights of the centres of gravity and of the suspension points enter roll and pitch
through the offsets). Non-linear elements (yaw dampers with saturation and series stiffness,
lateral bump stops) and the actuators act along their own rows of G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...config import ConfigError, VehicleConfig

BODIES = ("carbody", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4")
COMPONENTS = ("y", "z", "roll", "pitch", "yaw")
WHEELSET_COMPONENTS = ("y", "z", "roll", "spin", "yaw")
N_BODY_DOF = 5
N_VEHICLE_DOF = N_BODY_DOF * len(BODIES)  # 35
CARBODY, BOGIE1, WHEELSET1 = 0, 1, 3  # bogie j is BOGIE1 + j, wheelset i is WHEELSET1 + i
Y, Z, ROLL, PITCH, YAW = range(N_BODY_DOF)
SPIN = PITCH  # a wheelset's fourth DOF
SIDES = (-1.0, 1.0)  # left (y < 0), right (y > 0)

DOF_NAMES = tuple(f"{body}_{c}" for body in BODIES
                  for c in (WHEELSET_COMPONENTS if body.startswith("wheelset") else COMPONENTS))


def dof(body: int, component: int) -> int:
    """Index of a body's DOF in the 35-vector."""
    return N_BODY_DOF * body + component


@dataclass(frozen=True)
class Element:
    """A spring-damper (or actuator / non-linear element) along one axis between two body
    points: ``Delta = axis . (u_upper(r_upper) - u_lower(r_lower))``."""

    name: str
    lower: int  # body index
    r_lower: tuple  # offset from its centre of gravity (x, y, z), m (z down)
    upper: int
    r_upper: tuple
    axis: int  # 0 x, 1 y, 2 z
    stiffness: float = 0.0
    damping: float = 0.0


def point_displacement_rows(body: int, r) -> np.ndarray:
    """(3, 35): the displacement (x, y, z) of a point at offset ``r`` of ``body`` as a
    linear function of the DOF (a wheelset's spin does not move its axle boxes)."""
    a, b, h = (float(v) for v in r)
    J = np.zeros((3, N_VEHICLE_DOF))
    is_wheelset = body >= WHEELSET1
    J[1, dof(body, Y)] = 1.0
    J[2, dof(body, Z)] = 1.0
    # u = theta x r with theta = (phi, beta, psi)
    J[0, dof(body, YAW)] = -b
    J[1, dof(body, YAW)] = a
    J[1, dof(body, ROLL)] = -h
    J[2, dof(body, ROLL)] = b
    if not is_wheelset:
        J[0, dof(body, PITCH)] = h
        J[2, dof(body, PITCH)] = -a
    return J


def element_row(e: Element) -> np.ndarray:
    return (point_displacement_rows(e.upper, e.r_upper)[e.axis]
            - point_displacement_rows(e.lower, e.r_lower)[e.axis])


@dataclass
class VehicleAssembly:
    """The vehicle's geometry, mass matrix, linear suspension and named element rows."""

    mass: np.ndarray  # (35,) diagonal generalised masses
    K: np.ndarray  # (35, 35) linear suspension stiffness
    C: np.ndarray  # (35, 35) linear suspension damping
    elements: tuple  # the linear elements (for energy and diagnostics)
    G: np.ndarray  # (n_elements, 35)
    body_x: np.ndarray  # (7,) longitudinal positions of the bodies, m (front +)
    body_z: np.ndarray  # (7,) heights of the centres of gravity above the axles, m (up +)
    # (7,) heights of the centres of gravity above the rail top (body_z + the wheel radius),
    # m (up +): the lever of each track frame's cant, which rolls about the track's centre
    # line at rail level (the curve frames, kernels.frame_pose)
    body_height: np.ndarray
    weight_N: np.ndarray  # (35,) gravity's generalised forces (z down)
    actuator_rows: np.ndarray  # (6, 35) lateral front/rear, vertical left/right front/rear
    actuator_sign: np.ndarray  # (6,) generalised force = sign * row * u
    actuator_names: tuple
    yaw_damper_rows: np.ndarray  # (4, 35): bogie 1 left/right, bogie 2 left/right
    bump_stop_rows: np.ndarray  # (2, 35): lateral car body - bogie j at the secondary
    stroke_rows: np.ndarray  # (6, 35): secondary lateral j, vertical left/right j
    wheel_load_N: float  # static load per wheel (symmetric vehicle)


def assemble_vehicle(v: VehicleConfig, gravity: float) -> VehicleAssembly:
    """The 35-DOF vehicle of a config with its ``spatial`` section."""
    sp = v.spatial
    if sp is None:
        raise ConfigError(f"vehicle {v.name!r} has no 'spatial' section: the spatial model "
                          f"needs its lateral, roll and yaw parameters (VehicleConfig.spatial)")
    lc, lt = v.half_bogie_spacing_m, v.half_wheelbase_m
    h_tw = sp.bogie_cg_above_axle_m
    h_bt = sp.secondary_above_bogie_cg_m
    h_cb = sp.carbody_cg_above_secondary_m
    body_x = np.array([0.0, lc, -lc, lc + lt, lc - lt, -lc + lt, -lc - lt])
    body_z = np.array([h_tw + h_bt + h_cb, h_tw, h_tw, 0.0, 0.0, 0.0, 0.0])
    masses = ([v.carbody_mass_kg, sp.carbody_roll_inertia_kgm2, v.carbody_pitch_inertia_kgm2,
               sp.carbody_yaw_inertia_kgm2],
              [v.bogie_mass_kg, sp.bogie_roll_inertia_kgm2, v.bogie_pitch_inertia_kgm2,
               sp.bogie_yaw_inertia_kgm2],
              [v.wheelset_mass_kg, sp.wheelset_roll_inertia_kgm2,
               sp.wheelset_spin_inertia_kgm2, sp.wheelset_yaw_inertia_kgm2])
    mass = np.zeros(N_VEHICLE_DOF)
    weight = np.zeros(N_VEHICLE_DOF)
    for b in range(len(BODIES)):
        m, jr, jp, jy = masses[0 if b == CARBODY else 1 if b < WHEELSET1 else 2]
        mass[dof(b, Y)] = mass[dof(b, Z)] = m
        mass[dof(b, ROLL)], mass[dof(b, PITCH)], mass[dof(b, YAW)] = jr, jp, jy
        weight[dof(b, Z)] = m * gravity

    def offset(body, x, y, z_up):
        """Offset of the point (x, y, height above the axles) from the body's CG, z down."""
        return (x - body_x[body], y, -(z_up - body_z[body]))

    elements = []
    # primary: axle box (wheelset side) to bogie frame, per wheelset and side
    for i in range(4):
        w = WHEELSET1 + i
        bogie = BOGIE1 + i // 2
        for s, side in zip(SIDES, ("left", "right"), strict=True):
            y = s * sp.primary_half_spacing_m
            for axis, k, c in ((0, sp.primary_longitudinal_stiffness_N_per_m,
                                sp.primary_longitudinal_damping_Ns_per_m),
                               (1, sp.primary_lateral_stiffness_N_per_m,
                                sp.primary_lateral_damping_Ns_per_m),
                               (2, v.primary_stiffness_N_per_m, v.primary_damping_Ns_per_m)):
                elements.append(Element(f"primary_{'xyz'[axis]}_{i + 1}_{side}", w,
                                        offset(w, body_x[w], y, 0.0), bogie,
                                        offset(bogie, body_x[w], y, 0.0), axis, k, c))
    # secondary: bogie frame to car body at the air springs, per bogie and side
    h_sec = h_tw + h_bt
    for j in range(2):
        bogie = BOGIE1 + j
        xb = body_x[bogie]
        for s, side in zip(SIDES, ("left", "right"), strict=True):
            y = s * sp.secondary_half_spacing_m
            for axis, k, c in ((0, sp.secondary_longitudinal_stiffness_N_per_m, 0.0),
                               (1, sp.secondary_lateral_stiffness_N_per_m,
                                sp.secondary_lateral_damping_Ns_per_m),
                               (2, v.secondary_stiffness_N_per_m,
                                v.secondary_damping_Ns_per_m)):
                elements.append(Element(f"secondary_{'xyz'[axis]}_{j + 1}_{side}", bogie,
                                        offset(bogie, xb, y, h_sec), CARBODY,
                                        offset(CARBODY, xb, y, h_sec), axis, k, c))
    G = np.array([element_row(e) for e in elements])
    k = np.array([e.stiffness for e in elements])
    c = np.array([e.damping for e in elements])
    K = G.T @ (k[:, None] * G)
    C = G.T @ (c[:, None] * G)
    # anti-roll bar: a torsion spring between the car body's and each bogie's roll
    for j in range(2):
        row = np.zeros(N_VEHICLE_DOF)
        row[dof(CARBODY, ROLL)] = 1.0
        row[dof(BOGIE1 + j, ROLL)] = -1.0
        K += sp.anti_roll_stiffness_Nm_per_rad * np.outer(row, row)

    def row(lower, upper, x, y, z_up, axis):
        return element_row(Element("", lower, offset(lower, x, y, z_up), upper,
                                   offset(upper, x, y, z_up), axis))

    act_rows, act_sign, act_names, stroke_rows = [], [], [], []
    for j in range(2):
        bogie = BOGIE1 + j
        xb = body_x[bogie]
        name = ("front", "rear")[j]
        lat = row(bogie, CARBODY, xb, 0.0, h_sec, 1)
        act_rows.append(lat)
        act_sign.append(1.0)  # +u pushes the car body towards +y (the right rail)
        act_names.append(f"lateral_{name}")
        stroke_rows.append(lat)
    for j in range(2):
        bogie = BOGIE1 + j
        xb = body_x[bogie]
        for s, side in zip(SIDES, ("left", "right"), strict=True):
            vert = row(bogie, CARBODY, xb, s * sp.secondary_half_spacing_m, h_sec, 2)
            act_rows.append(vert)
            act_sign.append(-1.0)  # +u pushes the car body UP (-z)
            act_names.append(f"vertical_{side}_{('front', 'rear')[j]}")
            stroke_rows.append(vert)
    yaw_rows = []
    for j in range(2):
        bogie = BOGIE1 + j
        for s in SIDES:
            yaw_rows.append(row(bogie, CARBODY, body_x[bogie],
                                s * sp.yaw_damper_half_spacing_m, h_sec, 0))
    bump_rows = [row(BOGIE1 + j, CARBODY, body_x[BOGIE1 + j], 0.0, h_sec, 1) for j in range(2)]
    total = v.carbody_mass_kg + 2 * v.bogie_mass_kg + 4 * v.wheelset_mass_kg
    return VehicleAssembly(
        mass=mass, K=K, C=C, elements=tuple(elements), G=G, body_x=body_x, body_z=body_z,
        body_height=body_z + float(v.wheel_radius_m),
        weight_N=weight, actuator_rows=np.array(act_rows), actuator_sign=np.array(act_sign),
        actuator_names=tuple(act_names), yaw_damper_rows=np.array(yaw_rows),
        bump_stop_rows=np.array(bump_rows), stroke_rows=np.array(stroke_rows),
        wheel_load_N=total * gravity / 8.0)
