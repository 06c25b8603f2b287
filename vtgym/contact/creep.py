"""Creepages and tangential (creep) forces: Kalker linear, Shen-Hedrick-Elkins, FASTSIM,
Polach.

Contact frame and signs
-----------------------
At each contact: e1 = the rolling direction (track x, forward), e2 = the lateral
direction in the contact plane, pointing towards the track's +y (right), and
n = e1 x e2, which points from the wheel into the rail (downwards). Creepages are the
velocity of the **wheel's** material point relative to the rail's, over the rolling speed
V, and the spin is the relative angular velocity about n over V:
    xi = (v_w - v_r) . e1 / V,   eta = (v_w - v_r) . e2 / V,   phi = (w_w - w_r) . n / V.
Creep forces (Fx along e1, Fy along e2) and the spin moment Mz (about n) act **on the
wheel**; in the linear theory (Kalker):
    Fx = -G c^2 C11 xi,  Fy = -G c^2 C22 eta - G c^3 C23 phi,  Mz = G c^3 C23 eta - G c^4 C33 phi
with c^2 = a b (a along e1). A wheel that rolls forward spins about the axle at
Omega = V / r0 (``omega_ws`` > 0, see ``wheelset_creepages``): a centred wheelset rolling
at its nominal radius then has xi = eta = 0, and only the geometric spin
phi = +-sin(gamma) / r (equal and opposite on the two wheels).

Kalker's coefficients: Kalker, "Three-dimensional elastic bodies in rolling contact"
(Kluwer 1990), Table E3 (the same values as his 1967 thesis), for nu = 0, 0.25, 0.5 and
a/b or b/a = 0.1 ... 1; interpolated linearly in g = min(a/b, b/a) and quadratically in
nu (through the three tabulated values); a/b is clamped to [0.1, 10].

Laws (``LAW_*``; all compiled, one call per contact):
* linear: Kalker's linear theory above, unbounded.
* Shen-Hedrick-Elkins (1983): the linear forces' resultant F0 saturated as
  F = mu N (x - x^2/3 + x^3/27), x = F0/(mu N) <= 3, else mu N; Fx, Fy, Mz scaled by F/F0.
* FASTSIM (Kalker 1982, the simplified theory): parabolic traction bound mu p(x, y),
  flexibilities L1 = 8a/(3 C11 G), L2 = 8a/(3 C22 G), L3 = pi a sqrt(a/b)/(4 C23 G),
  strips at Gauss-Legendre points across the ellipse, cells along each strip (16 x 16 by
  default: the linear limit is exact for xi and eta and within 0.2 % for the spin's
  lateral force; full slip gives mu N).
* Polach (2000), without spin: F = 2 mu N / pi (k_A eps/(1 + (k_A eps)^2) + atan(k_S eps)),
  eps = 2/3 C pi a^2 b s/(mu N), C = 3/8 G/a sqrt((C11 xi/s)^2 + (C22 eta/s)^2), with
  k_A = k_S = 1 (no reduction of the initial slope); spin is ignored by this law.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numba as nb
import numpy as np

from ..config import ConfigError

__all__ = ["KALKER_G", "KALKER_TABLE", "LAWS", "LAW_FASTSIM", "LAW_LINEAR", "LAW_POLACH",
           "LAW_SHE", "creep_forces", "creep_forces_nb", "creepages_nb",
           "kalker_coefficients", "kalker_coefficients_nb", "law_id", "wheelset_creepages"]

# Kalker (1990) Table E3: rows g = 0.1 ... 1.0; [case, row, coefficient, nu]
# case 0: a/b = g (a <= b), case 1: b/a = g (a >= b); coefficients C11, C22, C23, C33;
# nu = 0, 0.25, 0.5.
KALKER_G = np.linspace(0.1, 1.0, 10)
KALKER_TABLE = np.array([
    [  # a/b = g
        [[2.51, 3.31, 4.85], [2.51, 2.52, 2.53], [0.334, 0.473, 0.731], [6.42, 8.28, 11.7]],
        [[2.59, 3.37, 4.81], [2.59, 2.63, 2.66], [0.483, 0.603, 0.809], [3.46, 4.27, 5.66]],
        [[2.68, 3.44, 4.80], [2.68, 2.75, 2.81], [0.607, 0.715, 0.889], [2.49, 2.96, 3.72]],
        [[2.78, 3.53, 4.82], [2.78, 2.88, 2.98], [0.720, 0.823, 0.977], [2.02, 2.32, 2.77]],
        [[2.88, 3.62, 4.83], [2.88, 3.01, 3.14], [0.827, 0.929, 1.07], [1.74, 1.93, 2.22]],
        [[2.98, 3.72, 4.91], [2.98, 3.14, 3.31], [0.930, 1.03, 1.18], [1.56, 1.68, 1.86]],
        [[3.09, 3.81, 4.97], [3.09, 3.28, 3.48], [1.03, 1.14, 1.29], [1.43, 1.50, 1.60]],
        [[3.19, 3.91, 5.05], [3.19, 3.41, 3.65], [1.13, 1.25, 1.40], [1.34, 1.37, 1.42]],
        [[3.29, 4.01, 5.12], [3.29, 3.54, 3.82], [1.23, 1.36, 1.51], [1.27, 1.27, 1.27]],
        [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63], [1.21, 1.19, 1.16]],
    ],
    [  # b/a = g
        [[10.7, 11.7, 12.9], [10.7, 12.8, 16.0], [12.2, 14.6, 18.0], [0.795, 0.526, 0.228]],
        [[6.96, 7.78, 8.82], [6.96, 8.14, 9.79], [5.72, 6.63, 7.89], [0.828, 0.601, 0.341]],
        [[5.57, 6.34, 7.34], [5.57, 6.40, 7.51], [3.79, 4.32, 5.01], [0.868, 0.674, 0.446]],
        [[4.84, 5.57, 6.57], [4.84, 5.48, 6.31], [2.88, 3.24, 3.70], [0.912, 0.747, 0.549]],
        [[4.37, 5.10, 6.11], [4.37, 4.90, 5.56], [2.35, 2.62, 2.96], [0.958, 0.819, 0.650]],
        [[4.06, 4.78, 5.80], [4.06, 4.50, 5.04], [2.01, 2.23, 2.50], [1.01, 0.892, 0.751]],
        [[3.82, 4.54, 5.58], [3.82, 4.21, 4.67], [1.76, 1.95, 2.18], [1.05, 0.965, 0.852]],
        [[3.65, 4.36, 5.42], [3.65, 3.99, 4.39], [1.58, 1.75, 1.94], [1.10, 1.04, 0.954]],
        [[3.51, 4.22, 5.30], [3.51, 3.81, 4.16], [1.44, 1.59, 1.77], [1.16, 1.11, 1.06]],
        [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63], [1.21, 1.19, 1.16]],
    ],
])

LAW_LINEAR, LAW_SHE, LAW_FASTSIM, LAW_POLACH = 0, 1, 2, 3
LAWS = {"linear": LAW_LINEAR, "she": LAW_SHE, "fastsim": LAW_FASTSIM, "polach": LAW_POLACH}


def law_id(law) -> int:
    """The integer id of a creep law name ('linear', 'she', 'fastsim', 'polach')."""
    if isinstance(law, (int, np.integer)) and int(law) in LAWS.values():
        return int(law)
    key = str(law).lower().replace("-", "").replace("_", "")
    key = {"shenhedrickelkins": "she", "kalker": "linear"}.get(key, key)
    if key not in LAWS:
        raise ConfigError(f"law = {law!r}; allowed: {', '.join(LAWS)}")
    return LAWS[key]


# ----------------------------------------------------------------------------- Kalker
@nb.njit(cache=True)
def kalker_tuple_nb(a_over_b, nu, table):
    """(C11, C22, C23, C33) at a/b and nu (see the module docstring)."""
    r = a_over_b
    if r < 0.1:
        r = 0.1
    elif r > 10.0:
        r = 10.0
    if r <= 1.0:
        case, g = 0, r
    else:
        case, g = 1, 1.0 / r
    t = (g - 0.1) * 10.0
    if t < 0.0:
        t = 0.0
    elif t > 9.0:
        t = 9.0
    i = int(t + 1e-9)
    if i > 8:
        i = 8
    f = t - i
    if f < 0.0:
        f = 0.0
    # quadratic Lagrange weights in nu through 0, 0.25, 0.5
    w0 = (nu - 0.25) * (nu - 0.5) / ((0.0 - 0.25) * (0.0 - 0.5))
    w1 = (nu - 0.0) * (nu - 0.5) / ((0.25 - 0.0) * (0.25 - 0.5))
    w2 = (nu - 0.0) * (nu - 0.25) / ((0.5 - 0.0) * (0.5 - 0.25))
    g0 = 1.0 - f
    c11 = (g0 * (w0 * table[case, i, 0, 0] + w1 * table[case, i, 0, 1] + w2 * table[case, i, 0, 2])
           + f * (w0 * table[case, i + 1, 0, 0] + w1 * table[case, i + 1, 0, 1]
                  + w2 * table[case, i + 1, 0, 2]))
    c22 = (g0 * (w0 * table[case, i, 1, 0] + w1 * table[case, i, 1, 1] + w2 * table[case, i, 1, 2])
           + f * (w0 * table[case, i + 1, 1, 0] + w1 * table[case, i + 1, 1, 1]
                  + w2 * table[case, i + 1, 1, 2]))
    c23 = (g0 * (w0 * table[case, i, 2, 0] + w1 * table[case, i, 2, 1] + w2 * table[case, i, 2, 2])
           + f * (w0 * table[case, i + 1, 2, 0] + w1 * table[case, i + 1, 2, 1]
                  + w2 * table[case, i + 1, 2, 2]))
    c33 = (g0 * (w0 * table[case, i, 3, 0] + w1 * table[case, i, 3, 1] + w2 * table[case, i, 3, 2])
           + f * (w0 * table[case, i + 1, 3, 0] + w1 * table[case, i + 1, 3, 1]
                  + w2 * table[case, i + 1, 3, 2]))
    return c11, c22, c23, c33


@nb.njit(cache=True)
def kalker_coefficients_nb(a_over_b, nu, table, out):
    """C11, C22, C23, C33 into out[0:4] (see the module docstring)."""
    out[0], out[1], out[2], out[3] = kalker_tuple_nb(a_over_b, nu, table)


def kalker_coefficients(a_over_b: float, nu: float):
    """Kalker's (C11, C22, C23, C33) at a/b and Poisson's ratio nu (Table E3, 1990)."""
    if not a_over_b > 0:
        raise ConfigError(f"a_over_b = {a_over_b!r} must be > 0")
    if not 0.0 <= nu <= 0.5:
        raise ConfigError(f"nu = {nu!r}; allowed 0 to 0.5")
    out = np.empty(4)
    kalker_coefficients_nb(float(a_over_b), float(nu), KALKER_TABLE, out)
    return tuple(float(v) for v in out)


# ----------------------------------------------------------------------------- laws
@nb.njit(cache=True)
def _fastsim(xi, eta, spin, normal_force, a, b, mu, G, c11, c22, c23, n_strips, n_cells,
             out):
    inv_l1 = 3.0 * c11 * G / (8.0 * a)
    inv_l2 = 3.0 * c22 * G / (8.0 * a)
    inv_l3 = 4.0 * c23 * G / (math.pi * a * math.sqrt(a / b))
    p_peak = 2.0 * normal_force / (math.pi * a * b)  # parabolic pressure of the theory
    inv_a2 = 1.0 / (a * a)
    fx = 0.0
    fy = 0.0
    mz = 0.0
    mp = mu * p_peak
    # strips s and n-1-s lie at +-y with the same length: march them together (two
    # independent recurrences per cell keep the processor busy)
    for s in range((n_strips + 1) // 2):
        s2 = n_strips - 1 - s
        pair = s2 != s
        xs = _GL_NODES[n_strips, s]
        half = a * math.sqrt(max(0.0, 1.0 - xs * xs))
        if half <= 0.0:
            continue
        dx = 2.0 * half / n_cells
        dA = dx * b * _GL_WEIGHTS[n_strips, s]  # same weight for the mirrored strip
        ya = b * xs
        yb = -ya
        gxa = xi * inv_l1 - spin * ya * inv_l3
        gxb = xi * inv_l1 - spin * yb * inv_l3
        gy_const = eta * inv_l2
        gy_spin = spin * inv_l3
        # bound mu p(x, y) averaged over the cell: mu p0 (c_strip - x^2 / a^2)
        c_strip = 1.0 - xs * xs - dx * dx / 12.0 * inv_a2
        pxa = 0.0
        pya = 0.0
        pxb = 0.0
        pyb = 0.0
        x_prev = half
        sfx = 0.0
        sfy = 0.0
        smz = 0.0
        for k in range(n_cells):
            x = half - (k + 0.5) * dx
            step = x_prev - x
            incy = step * (gy_const + gy_spin * 0.5 * (x_prev + x))
            x_prev = x
            bound = mp * (c_strip - x * x * inv_a2)
            if bound < 0.0:
                bound = 0.0
            bb = bound * bound
            pxa -= step * gxa
            pya -= incy
            m2a = pxa * pxa + pya * pya
            if m2a > bb:
                sc = bound / math.sqrt(m2a)
                pxa *= sc
                pya *= sc
            sfx += pxa
            sfy += pya
            smz += x * pya - ya * pxa
            if pair:
                pxb -= step * gxb
                pyb -= incy
                m2b = pxb * pxb + pyb * pyb
                if m2b > bb:
                    sc = bound / math.sqrt(m2b)
                    pxb *= sc
                    pyb *= sc
                sfx += pxb
                sfy += pyb
                smz += x * pyb - yb * pxb
        fx += sfx * dA
        fy += sfy * dA
        mz += smz * dA
    out[0] = fx
    out[1] = fy
    out[2] = mz


def _gauss_legendre_tables(n_max: int = 200, path: Path | None = None
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] for 1 ... n_max strips (row n: the first
    n), numpy's ``leggauss``. They take ~0.3 s to compute, and every process importing the
    contact package paid it (a vertical-model process too: numba's cache indexes load the
    spatial kernels' module), so they are kept in a file next to the package's compiled
    kernels once computed (read back exactly; computed afresh where that is not writable)."""
    if path is None:
        path = Path(__file__).parent / "__pycache__" / f"gauss_legendre_{n_max}.npy"
    try:
        table = np.load(path)
        if table.shape == (2, n_max + 1, n_max):
            return table[0], table[1]
    except (OSError, ValueError):
        pass
    table = np.zeros((2, n_max + 1, n_max))
    for n in range(1, n_max + 1):
        table[0, n, :n], table[1, n, :n] = np.polynomial.legendre.leggauss(n)
    try:
        path.parent.mkdir(exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
        np.save(tmp, table)
        os.replace(tmp, path)  # atomic: a concurrent reader sees the old file or the new
    except OSError:
        pass
    return table[0], table[1]


_GL_NODES, _GL_WEIGHTS = _gauss_legendre_tables()


@nb.njit(cache=True)
def creep_forces_nb(law, xi, eta, spin, normal_force, a, b, mu, G, nu, table, n_strips,
                    n_cells, out):
    """Creep forces on the wheel (Fx, Fy, Mz) into out[0:3] for one contact.

    ``law``: LAW_LINEAR, LAW_SHE, LAW_FASTSIM or LAW_POLACH; creepages xi, eta (-), spin
    (1/m); normal force (N); semi-axes a (rolling direction), b (m); friction mu; shear
    modulus G (Pa), Poisson nu; ``table`` = KALKER_TABLE; FASTSIM's strips and cells.
    """
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    if not (normal_force > 0.0 and a > 0.0 and b > 0.0):
        return
    c11, c22, c23, c33 = kalker_tuple_nb(a / b, nu, table)
    ab = a * b
    c = math.sqrt(ab)
    if law == LAW_FASTSIM:
        _fastsim(xi, eta, spin, normal_force, a, b, mu, G, c11, c22, c23, n_strips,
                 n_cells, out)
        return
    if law == LAW_POLACH:
        s = math.sqrt(xi * xi + eta * eta)
        if s <= 0.0:
            return
        C = 0.375 * G / a * math.sqrt((c11 * xi / s) ** 2 + (c22 * eta / s) ** 2)
        eps = 2.0 / 3.0 * C * math.pi * a * a * b * s / (mu * normal_force)
        F = 2.0 * mu * normal_force / math.pi * (eps / (1.0 + eps * eps) + math.atan(eps))
        out[0] = -F * xi / s
        out[1] = -F * eta / s
        return
    fx = -G * ab * c11 * xi
    fy = -G * ab * c22 * eta - G * ab * c * c23 * spin
    mz = G * ab * c * c23 * eta - G * ab * ab * c33 * spin
    if law == LAW_SHE:
        f0 = math.sqrt(fx * fx + fy * fy)
        lim = mu * normal_force
        if f0 > 0.0:
            x = f0 / lim
            F = lim * (x - x * x / 3.0 + x * x * x / 27.0) if x <= 3.0 else lim
            eps = F / f0
            fx *= eps
            fy *= eps
            mz *= eps
    out[0] = fx
    out[1] = fy
    out[2] = mz


def creep_forces(xi: float, eta: float, spin: float, normal_force_N: float, a_m: float,
                 b_m: float, *, mu: float = 0.3, law="fastsim", shear_modulus_pa=82e9,
                 poisson=0.28, n_strips: int = 16, n_cells: int = 16):
    """(Fx, Fy, Mz) on the wheel for one contact (validated front end of
    ``creep_forces_nb``)."""
    lid = law_id(law)
    if not 0.0 < mu <= 2.0:
        raise ConfigError(f"mu = {mu!r}; allowed 0 (exclusive) to 2")
    if not normal_force_N >= 0:
        raise ConfigError(f"normal_force_N = {normal_force_N!r} must be >= 0")
    if not (a_m > 0 and b_m > 0) and normal_force_N > 0:
        raise ConfigError("a_m and b_m must be > 0 when normal_force_N > 0")
    if not (2 <= n_strips <= 200 and 2 <= n_cells <= 400):
        raise ConfigError("n_strips must be 2-200 and n_cells 2-400")
    out = np.empty(3)
    creep_forces_nb(lid, float(xi), float(eta), float(spin), float(normal_force_N),
                    float(a_m), float(b_m), float(mu), float(shear_modulus_pa),
                    float(poisson), KALKER_TABLE, int(n_strips), int(n_cells), out)
    return float(out[0]), float(out[1]), float(out[2])


# ----------------------------------------------------------------------------- creepages
@nb.njit(cache=True)
def creepages_nb(speed, vy, vz, roll_rate, yaw, yaw_rate, omega_ws, roll, px, py, pz,
                 contact_angle_track, rail_vy, rail_vz, rail_roll_rate, rail_ry, rail_rz,
                 out):
    """Creepages (xi, eta, spin) of one contact into out[0:3] (track frame, z down).

    Wheelset: forward ``speed`` V (> 0), lateral/vertical centre velocity ``vy, vz``
    (z down), roll rate, yaw and yaw rate, spin ``omega_ws`` about the axle (positive
    for forward rolling, V / r0 nominally), roll. Contact point (px, py, pz) relative to
    the wheelset centre (track frame). ``contact_angle_track`` = atan(dz/dy) of the
    contact plane in the track frame (for a tread/flange contact: -gamma on the right
    wheel, +gamma on the left, gamma the flange-positive contact angle). Rail: velocity
    of its reference point (rail_vy, rail_vz) and roll rate about it; (rail_ry, rail_rz)
    the contact point relative to that reference point.
    """
    sp, cp = math.sin(yaw), math.cos(yaw)
    sr, cr = math.sin(roll), math.cos(roll)
    # axle direction a (towards the right wheel)
    ax, ay, az = -sp * cr, cp * cr, sr
    # wheelset angular velocity: roll rate about x', yaw rate about z, spin about -a
    wx = roll_rate * cp - omega_ws * ax
    wy = roll_rate * sp - omega_ws * ay
    wz = yaw_rate - omega_ws * az
    vwx = speed + wy * pz - wz * py
    vwy = vy + wz * px - wx * pz
    vwz = vz + wx * py - wy * px
    # rail material point: translation + roll about its reference point (axis x)
    vrx = 0.0
    vry = rail_vy - rail_roll_rate * rail_rz
    vrz = rail_vz + rail_roll_rate * rail_ry
    ca, sa = math.cos(contact_angle_track), math.sin(contact_angle_track)
    # e1 = x, e2 = (0, cos, sin), n = e1 x e2 = (0, -sin, cos)
    dvx, dvy, dvz = vwx - vrx, vwy - vry, vwz - vrz
    out[0] = dvx / speed
    out[1] = (dvy * ca + dvz * sa) / speed
    # the rail's angular velocity (roll about x) has no component along n
    out[2] = (-wy * sa + wz * ca) / speed


def wheelset_creepages(speed_m_s: float, contact, *, side: str, omega_ws=None,
                       nominal_radius_m=None, y_dot=0.0, z_dot=0.0, roll_rate=0.0,
                       yaw_rad=0.0, yaw_rate=0.0, roll_rad=0.0, center_z_m=None,
                       center_y_m=0.0, rail_velocity=(0.0, 0.0, 0.0)):
    """(xi, eta, spin) at a ``geometry.ContactPoint`` of the rigid wheelset.

    ``omega_ws`` defaults to V / r0 (pure rolling at the nominal radius). The contact's
    position relative to the wheelset centre comes from the point's track-frame position
    and ``center_y_m``, ``center_z_m`` (the wheelset centre, z down).
    """
    if not speed_m_s > 0:
        raise ConfigError(f"speed_m_s = {speed_m_s!r} must be > 0")
    if omega_ws is None:
        if nominal_radius_m is None:
            raise ConfigError("give omega_ws or nominal_radius_m")
        omega_ws = speed_m_s / nominal_radius_m
    sgn = 1.0 if side == "right" else -1.0
    angle_track = -sgn * contact.contact_angle_rad
    zc = -(nominal_radius_m or 0.0) if center_z_m is None else center_z_m
    out = np.empty(3)
    creepages_nb(float(speed_m_s), float(y_dot), float(z_dot), float(roll_rate),
                 float(yaw_rad), float(yaw_rate), float(omega_ws), float(roll_rad),
                 float(contact.x_m), float(contact.y_m - center_y_m),
                 float(contact.z_m - zc), angle_track, float(rail_velocity[0]),
                 float(rail_velocity[1]), float(rail_velocity[2]), 0.0, 0.0, out)
    return float(out[0]), float(out[1]), float(out[2])
