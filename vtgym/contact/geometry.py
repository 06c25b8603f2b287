"""Rigid contact geometry of a wheelset on two rails, and contact tables.

Frames and signs
----------------
* **Track frame**: x forward (running direction), y towards the **right** rail, z **down**
  (right-handed, as CONTACT and SIMPACK). The wheelset's lateral shift ``y`` is positive
  towards the right rail. ``roll`` is the rotation about x (right-hand rule): positive
  lowers the right wheel. ``yaw`` is the rotation about z: positive turns the leading end
  of the axle towards the right. Heights in results are given as ``rise`` (positive up)
  to match the rest of vtgym.
* **Side frame** (one per wheel/rail): the track frame for the right side; mirrored in y
  for the left side, so that for both sides the lateral coordinate is positive towards the
  field side, the flange is on the negative side, and the same (right-hand) profiles serve
  both wheels. A wheel's roll and yaw in its side frame are (roll, yaw) on the right and
  (-roll, -yaw) on the left.
* **Contact angle**: the inclination of the contact plane, positive when the contact
  normal (rail into wheel) tilts towards the track centre, i.e. towards the wheel's flange;
  for ordinary tread contact it equals the absolute value, and it is large at the flange.
* **Lateral positions on the profiles**: ``wheel_lateral`` from the taping line and
  ``rail_lateral`` from the rail's centre line in its own inclined frame, both positive
  towards the field side.

Method
------
The rail is a prism along x. Its contact with the wheel (a surface of revolution) is found
exactly from the wheel's silhouette seen along x (the "trace line": the points where the
wheel surface normal has no x component; with yaw they lie ahead of or behind the axle).
For a wheel pose (lateral and vertical position of the wheel's taping-line centre, roll,
yaw) the vertical gap between the rail and the silhouette is evaluated at every rail sample
(0.05 mm along the arc); its lowest local minimum is the contact point, refined by a
parabola. A second local minimum separated from the first by a ridge of at least
``separation_m`` (5 micrometres by default) and within ``max_gap_m`` is a second contact
candidate; with the first it is stored in two slots: ``TREAD`` (field-ward) and ``FLANGE``
(flange-ward). A single candidate goes to the flange slot when its contact angle in the
wheel's frame exceeds ``flange_angle_rad`` (0.35 rad), else to the tread slot.
``n_contacts`` counts the candidates within ``contact_tolerance_m`` (0.01 mm) of touching.

The rigid wheelset's roll and height follow from the condition that both wheels touch:
gap_right(roll) = gap_left(roll), solved by Brent's method. Rail displacements (lateral,
vertical, roll about the rail head's reference point, the top of its centre line) are
applied by moving the wheel into each rail's frame.

Tables
------
``build_wheel_table`` tabulates one wheel's contact candidates over its lateral position
and roll relative to its rail, at zero yaw (the quantities a spatial kernel needs with
elastic contact and moving rails); ``wheel_contact_from_table`` turns a wheel pose into
per-contact gaps (penetrations), positions, angles, radii and curvatures, with yaw to
second order (the silhouette of a wheel yawed by psi lies lower by r tan^2(gamma_w)
psi^2 / 2 where its profile slope is tan(gamma_w); the contact leads by r tan(gamma_w)
tan(psi)). ``build_wheelset_table`` tabulates the rigid wheelset solution over the shift
y. Both are read in compiled code (numba) by ``lookup_wheel`` / ``lookup_wheelset``:
bilinear/linear interpolation on uniform grids; a cell returns two contacts only where
both candidates exist at all its nodes, otherwise the lowest candidate alone, whose
clearance is continuous across contact jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numba as nb
import numpy as np
from scipy.optimize import brentq

from ..config import ConfigError
from .profiles import RailProfile, WheelProfile, load_rail, load_wheel, sample_curve

__all__ = [
    "ContactPoint", "FIELDS", "N_FIELDS", "TREAD", "FLANGE", "WheelContactTable",
    "WheelsetContactTable", "WheelsetOnTrack", "WheelsetState", "build_wheel_table",
    "build_wheelset_table", "lookup_wheel", "lookup_wheelset", "make_wheelset",
    "parse_inclination", "wheel_candidates", "wheel_contact_from_table",
    "wheel_pose_in_rail_frame",
]

# ----------------------------------------------------------------------------- layout
TREAD, FLANGE, MAIN = 0, 1, 2  # MAIN: a copy of the lowest candidate (tables only)
F_GAP, F_ANGLE, F_RADIUS, F_WHEEL_S, F_RAIL_Q = 0, 1, 2, 3, 4
F_Y, F_Z, F_X, F_WHEEL_CURV, F_RAIL_CURV, F_WHEEL_SLOPE = 5, 6, 7, 8, 9, 10
N_FIELDS = 11
FIELDS = ("gap_m", "contact_angle_rad", "rolling_radius_m", "wheel_lateral_m",
          "rail_lateral_m", "y_m", "z_m", "x_m", "wheel_curvature_1pm",
          "rail_curvature_1pm", "wheel_slope")
NO_CONTACT = 1.0  # gap (m) stored for an empty slot
_KNIFE_CURVATURE = 1.0e6  # 1/m, a knife edge's "curvature"


def parse_inclination(value) -> float:
    """Rail inclination as an angle (rad) from ``"1/40"``, ``"1:20"``, ``"none"``, ``0``
    or a number (a ratio below 0.2, e.g. 0.025 for 1:40)."""
    if value is None:
        return 0.0
    if isinstance(value, (int, float)):
        ratio = float(value)
    else:
        s = str(value).strip().lower()
        if s in ("none", "0", "no", "upright", "vertical"):
            return 0.0
        for sep in ("/", ":"):
            if sep in s:
                num, den = s.split(sep, 1)
                try:
                    ratio = float(num) / float(den)
                except (ValueError, ZeroDivisionError):
                    raise ConfigError(f"inclination = {value!r}: use 1/40, 1:20, none or a "
                                      f"ratio") from None
                break
        else:
            try:
                ratio = float(s)
            except ValueError:
                raise ConfigError(f"inclination = {value!r}: use 1/40, 1:20, none or a "
                                  f"ratio") from None
    if not 0.0 <= ratio <= 0.2:
        raise ConfigError(f"inclination = {value!r}: ratio {ratio:g} outside 0 to 0.2 "
                          f"(1:5)")
    return math.atan(ratio)


# ----------------------------------------------------------------------------- numba core
@nb.njit(cache=True)
def _interp_uniform_index(arr, t):
    """arr at fractional index t (linear), clamped to the ends."""
    n = arr.shape[0]
    if n == 1:
        return arr[0]
    if t <= 0.0:
        return arr[0]
    if t >= n - 1:
        return arr[n - 1]
    i = int(t)
    f = t - i
    return arr[i] * (1.0 - f) + arr[i + 1] * f


@nb.njit(cache=True)
def _trace_point(ell, rise, slope, r0, yc, zc, ca, sa, cp, sp):
    """Silhouette point (x, y, z) of the wheel circle at axle coordinate ``ell`` and the
    wheel's outward normal (n_y, n_z) there; ``ca, sa`` cos/sin of roll, ``cp, sp`` of
    yaw. Returns ok=False when the circle has no silhouette point (steep slope + yaw)."""
    # axle direction a, radial directions b (down at theta=0) and c (forward)
    ax, ay, az = -sp * ca, cp * ca, sa
    bx, by, bz = sp * sa, -cp * sa, ca
    cx, cy, cz = cp, sp, 0.0
    r = r0 + rise
    # n_x = 0:  cos(th) b_x + sin(th) c_x = r' a_x
    A, B, C = bx, cx, slope * ax
    R = math.sqrt(A * A + B * B)
    s = C / R
    if s > 1.0 or s < -1.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    th = math.asin(s) - math.atan2(A, B)
    ct, st = math.cos(th), math.sin(th)
    ex, ey, ez = ct * bx + st * cx, ct * by + st * cy, ct * bz + st * cz
    px = ell * ax + r * ex
    py = yc + ell * ay + r * ey
    pz = zc + ell * az + r * ez
    ny = ey - slope * ay
    nz = ez - slope * az
    return True, px, py, pz, ny, nz


@nb.njit(cache=True)
def _silhouette(w_ell, w_rise, w_slope, r0, yc, zc, ca, sa, cp, sp):
    """The side-frame trace (y, z) of every wheel circle's silhouette point (see
    :func:`_trace_point`, with the pose's constants); NaN where a circle has none."""
    nw = w_ell.shape[0]
    ty = np.empty(nw)
    tz = np.empty(nw)
    ax, ay, az = -sp * ca, cp * ca, sa
    bx, by, bz = sp * sa, -cp * sa, ca
    rab = math.sqrt(bx * bx + cp * cp)
    cal, sal = cp / rab, bx / rab
    for k in range(nw):
        s = w_slope[k] * ax / rab
        if s > 1.0 or s < -1.0:
            ty[k] = np.nan
            tz[k] = np.nan
            continue
        cs = math.sqrt(1.0 - s * s)
        st = s * cal - cs * sal
        ct = cs * cal + s * sal
        r = r0 + w_rise[k]
        ty[k] = yc + w_ell[k] * ay + r * (ct * by + st * sp)
        tz[k] = zc + w_ell[k] * az + r * ct * bz
    return ty, tz


@nb.njit(cache=True)
def _longest_valid_run(ty):
    """(k0, k1): the first run of valid, strictly increasing trace points."""
    nw = ty.shape[0]
    k0 = 0
    while k0 < nw and not (ty[k0] == ty[k0]):
        k0 += 1
    k1 = k0
    while k1 + 1 < nw and ty[k1 + 1] == ty[k1 + 1] and ty[k1 + 1] > ty[k1]:
        k1 += 1
    return k0, k1


@nb.njit(cache=True)
def _rail_gaps(r_y, r_z, tyv, tzv):
    """The vertical gap from each rail sample up to the wheel's trace (inf outside it)."""
    nr = r_y.shape[0]
    gap = np.empty(nr)
    nt = tyv.shape[0]
    k = 1
    for j in range(nr):
        y = r_y[j]
        if y < tyv[0] or y > tyv[nt - 1]:
            gap[j] = np.inf
            continue
        # walk from the previous rail sample's interval (rails are nearly monotonic)
        while k < nt - 1 and tyv[k] < y:
            k += 1
        while k > 1 and tyv[k - 1] > y:
            k -= 1
        f = (y - tyv[k - 1]) / (tyv[k] - tyv[k - 1])
        gap[j] = r_z[j] - (tzv[k - 1] * (1.0 - f) + tzv[k] * f)
    return gap


@nb.njit(cache=True)
def _two_minima(gap, separation_m, max_gap_m):
    """(j1, j2): the rail sample of the least gap (-1: none) and of a second local minimum
    within ``max_gap_m`` of it, separated from it by a ridge of at least ``separation_m``
    (-1: none)."""
    nr = gap.shape[0]
    j1 = -1
    gmin = np.inf
    for j in range(nr):
        if gap[j] < gmin:
            gmin = gap[j]
            j1 = j
    if j1 < 0:
        return -1, -1
    # ridge height between j1 and every j (running maximum outward from j1)
    ridge = np.empty(nr)
    ridge[j1] = gap[j1]
    for j in range(j1 + 1, nr):
        ridge[j] = max(ridge[j - 1], gap[j])
    for j in range(j1 - 1, -1, -1):
        ridge[j] = max(ridge[j + 1], gap[j])
    j2 = -1
    g2 = np.inf
    for j in range(nr):
        if j == j1 or not gap[j] < np.inf:
            continue
        left_ok = j == 0 or gap[j] <= gap[j - 1]
        right_ok = j == nr - 1 or gap[j] < gap[j + 1]
        if not (left_ok and right_ok):
            continue
        if gap[j] - gmin > max_gap_m:
            continue
        if ridge[j] - gap[j] < separation_m:
            continue
        if gap[j] < g2:
            g2 = gap[j]
            j2 = j
    return j1, j2


@nb.njit(cache=True)
def _fill_candidate(row, j, gap, r_y, r_z, r_q, r_curv, tyv, k0, w_ell, w_rise, w_slope,
                    w_curv, r0, yc, zc, ca, sa, cp, sp):
    """The candidate at rail sample j into ``row`` (fields F_*): its position refined by a
    parabola through the gaps at j-1, j, j+1, the wheel's axle coordinate there from the
    trace, the contact angle, radius, profiles' curvatures."""
    nr = gap.shape[0]
    t = float(j)
    g = gap[j]
    if 0 < j < nr - 1 and gap[j - 1] < np.inf and gap[j + 1] < np.inf:
        gm, gp = gap[j - 1], gap[j + 1]
        den = gm - 2.0 * g + gp
        if den > 0.0:
            dt = 0.5 * (gm - gp) / den
            if dt > 0.5:
                dt = 0.5
            elif dt < -0.5:
                dt = -0.5
            t = j + dt
            g = g - 0.25 * (gm - gp) * dt
    ys = _interp_uniform_index(r_y, t)
    zs = _interp_uniform_index(r_z, t)
    qs = _interp_uniform_index(r_q, t)
    kr = _interp_uniform_index(r_curv, t) if nr > 1 else _KNIFE_CURVATURE
    # wheel axle coordinate at the contact: invert the trace y(ell)
    k = np.searchsorted(tyv, ys)
    if k <= 0:
        k = 1
    if k >= tyv.shape[0]:
        k = tyv.shape[0] - 1
    f = (ys - tyv[k - 1]) / (tyv[k] - tyv[k - 1])
    kk = k0 + k - 1
    ell = w_ell[kk] * (1.0 - f) + w_ell[kk + 1] * f
    rise = w_rise[kk] * (1.0 - f) + w_rise[kk + 1] * f
    slope = w_slope[kk] * (1.0 - f) + w_slope[kk + 1] * f
    kw = w_curv[kk] * (1.0 - f) + w_curv[kk + 1] * f
    ok, px, py, pz, ny, nz = _trace_point(ell, rise, slope, r0, yc, zc, ca, sa, cp, sp)
    row[F_GAP] = g
    row[F_ANGLE] = math.atan2(ny, nz)
    row[F_RADIUS] = r0 + rise
    row[F_WHEEL_S] = ell
    row[F_RAIL_Q] = qs
    row[F_Y] = ys
    row[F_Z] = zs
    row[F_X] = px
    row[F_WHEEL_CURV] = kw
    row[F_RAIL_CURV] = kr
    row[F_WHEEL_SLOPE] = slope


@nb.njit(cache=True)
def wheel_candidates(w_ell, w_rise, w_slope, w_curv, r_y, r_z, r_q, r_curv, r0,
                     yc, zc, phi, psi, separation_m, max_gap_m, flange_angle_rad, out):
    """Contact candidates of one wheel on its rail, both in the rail's side frame.

    Wheel samples (from the flange tip to the field end): axle coordinate ``w_ell`` from
    the taping line, radius excess ``w_rise``, its slope d rise/d ell and the profile's
    convex-positive lateral curvature. Rail samples along the arc: side-frame position
    ``r_y, r_z`` (z down), own-frame lateral ``r_q`` and curvature. Wheel pose: taping-line
    centre (yc, zc), roll ``phi`` and yaw ``psi`` in the side frame.

    Fills ``out[slot, field]`` (slots TREAD, FLANGE and MAIN, a copy of the lowest one;
    fields F_*) and returns the number of candidates (0 when the wheel is off the rail's
    lateral extent): the wheel's silhouette, the gap over the rail's samples, its two
    separated minima, each refined, then sorted into the slots.
    """
    for s in range(3):
        for f in range(N_FIELDS):
            out[s, f] = np.nan
        out[s, F_GAP] = NO_CONTACT
    ca, sa, cp, sp = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    ty, tz = _silhouette(w_ell, w_rise, w_slope, r0, yc, zc, ca, sa, cp, sp)
    k0, k1 = _longest_valid_run(ty)
    if k1 - k0 < 2:
        return 0
    tyv = ty[k0:k1 + 1]
    gap = _rail_gaps(r_y, r_z, tyv, tz[k0:k1 + 1])
    j1, j2 = _two_minima(gap, separation_m, max_gap_m)
    if j1 < 0:
        return 0
    cand = np.empty((2, N_FIELDS))
    ncand = 1 if j2 < 0 else 2
    for c in range(ncand):
        _fill_candidate(cand[c], j1 if c == 0 else j2, gap, r_y, r_z, r_q, r_curv, tyv, k0,
                        w_ell, w_rise, w_slope, w_curv, r0, yc, zc, ca, sa, cp, sp)
    if ncand == 2:
        # field-ward candidate (larger axle coordinate) is the tread one
        field = 0 if cand[0, F_WHEEL_S] > cand[1, F_WHEEL_S] else 1
        for f in range(N_FIELDS):
            out[TREAD, f] = cand[field, f]
            out[FLANGE, f] = cand[1 - field, f]
    else:
        slot = FLANGE if -math.atan(cand[0, F_WHEEL_SLOPE]) > flange_angle_rad else TREAD
        for f in range(N_FIELDS):
            out[slot, f] = cand[0, f]
    for f in range(N_FIELDS):
        out[MAIN, f] = cand[0, f]
    return ncand


@nb.njit(cache=True)
def wheel_pose_in_rail_frame(yc, zc, phi, rail_ref_y, rail_ref_z, rail_dy, rail_dz,
                             rail_roll):
    """A wheel pose (side frame: taping-line centre ``yc, zc`` (z down), roll ``phi``)
    expressed in the frame of a rail that is displaced by ``rail_dy, rail_dz`` (side
    frame, z down) and rolled by ``rail_roll`` about its reference point
    ``(rail_ref_y, rail_ref_z)`` (the top of its centre line). Returns (y, z, roll)."""
    c, s = math.cos(rail_roll), math.sin(rail_roll)
    dy = yc - rail_ref_y - rail_dy
    dz = zc - rail_ref_z - rail_dz
    # inverse rotation (rotation by +roll takes +y towards +z)
    y = rail_ref_y + c * dy + s * dz
    z = rail_ref_z - s * dy + c * dz
    return y, z, phi - rail_roll


@nb.njit(cache=True)
def _fill_wheel_table(w_ell, w_rise, w_slope, w_curv, r_y, r_z, r_q, r_curv, r0, y_ref,
                      y_grid, phi_grid, separation_m, max_gap_m, flange_angle_rad, values):
    out = np.empty((3, N_FIELDS))
    for i in range(y_grid.shape[0]):
        for j in range(phi_grid.shape[0]):
            wheel_candidates(w_ell, w_rise, w_slope, w_curv, r_y, r_z, r_q, r_curv, r0,
                             y_ref + y_grid[i], -r0, phi_grid[j], 0.0, separation_m,
                             max_gap_m, flange_angle_rad, out)
            for s in range(3):
                for f in range(N_FIELDS):
                    values[i, j, s, f] = out[s, f]
                if values[i, j, s, F_GAP] < NO_CONTACT:
                    # positions relative to the wheel centre (pose-independent storage)
                    values[i, j, s, F_Y] -= y_ref + y_grid[i]
                    values[i, j, s, F_Z] -= -r0


# ----------------------------------------------------------------------------- the setup
@dataclass(frozen=True)
class WheelsetOnTrack:
    """A wheelset with two equal wheels on two equal, mirrored rails (validated).

    ``gauge_depth_m``: depth below the rail top at which the gauge is measured
    (14 mm: EN 13848-1 / UIC practice; 16 mm: Chinese practice, see the README section).
    ``rail_spacing_m`` (optional) places the rails' centre lines directly instead of by the
    gauge (needed for knife-edge and cylindrical rails).
    """

    wheel: WheelProfile
    rail: RailProfile
    nominal_radius_m: float
    back_to_back_m: float
    track_gauge_m: float
    inclination_rad: float
    gauge_depth_m: float
    rail_spacing_m: float | None = None
    wheel_step_m: float = 5.0e-5
    rail_step_m: float = 5.0e-5
    separation_m: float = 5.0e-6
    max_gap_m: float = 5.0e-3
    contact_tolerance_m: float = 1.0e-5
    flange_angle_rad: float = 0.35

    def __post_init__(self):
        _check("nominal_radius_m", self.nominal_radius_m, 0.15, 0.8)
        _check("back_to_back_m", self.back_to_back_m, 0.5, 2.0)
        _check("track_gauge_m", self.track_gauge_m, 0.5, 2.2)
        _check("inclination_rad", self.inclination_rad, 0.0, math.atan(0.2))
        _check("gauge_depth_m", self.gauge_depth_m, 0.0, 0.03)
        _check("wheel_step_m", self.wheel_step_m, 1e-6, 5e-4)
        _check("rail_step_m", self.rail_step_m, 1e-6, 5e-4)
        _check("separation_m", self.separation_m, 0.0, 1e-3)
        _check("max_gap_m", self.max_gap_m, 0.0, 0.05)
        _check("contact_tolerance_m", self.contact_tolerance_m, 0.0, 1e-3)
        _check("flange_angle_rad", self.flange_angle_rad, 0.0, 1.5)
        if self.rail_spacing_m is not None:
            _check("rail_spacing_m", self.rail_spacing_m, 0.5, 2.5)
        elif self.rail.knife_edge:
            raise ConfigError("rail_spacing_m is needed for a knife-edge rail (it has no "
                              "gauge face)")
        _ = self.rail_samples  # places the rails (and checks the gauge point exists)
        self._check_centred()

    # --- compiled arrays
    @cached_property
    def wheel_samples(self):
        """(ell, rise, slope, convex-positive curvature) from the flange tip outwards."""
        w = self.wheel
        c = sample_curve(w.lateral_m, w.rise_m, w.knot_spacing_m, self.wheel_step_m,
                         start_at_max_z=True)
        slope = c.tz / c.tx
        return (np.ascontiguousarray(c.x), np.ascontiguousarray(c.z),
                np.ascontiguousarray(slope), np.ascontiguousarray(-c.curvature))

    @cached_property
    def rail_samples(self):
        """(y, z, q, curvature) of the right rail in the side frame (z down, top at 0)."""
        r = self.rail
        if r.knife_edge:
            q, d, curv = np.zeros(1), np.zeros(1), np.full(1, _KNIFE_CURVATURE)
        else:
            c = sample_curve(r.lateral_m, r.depth_m, r.knot_spacing_m, self.rail_step_m)
            q, d, curv = c.x, c.z, c.curvature
        ci, si = math.cos(self.inclination_rad), math.sin(self.inclination_rad)
        y = q * ci + d * si
        z = -q * si + d * ci
        z_top = float(np.min(z))
        z = z - z_top
        if self.rail_spacing_m is not None:
            shift = 0.5 * self.rail_spacing_m
        else:
            y_gauge = self._gauge_point(y, z)
            shift = 0.5 * self.track_gauge_m - y_gauge
        y = y + shift
        ref = (shift, -z_top)  # the rail's own origin (top of centre line) in the side frame
        object.__setattr__(self, "_rail_ref", ref)
        return (np.ascontiguousarray(y), np.ascontiguousarray(z), np.ascontiguousarray(q),
                np.ascontiguousarray(curv))

    def _gauge_point(self, y, z):
        """Most gauge-ward point of the inclined rail within gauge_depth below its top."""
        k_top = int(np.argmin(z))
        ys, zs = y[:k_top + 1], z[:k_top + 1]  # gauge side (negative lateral)
        h = self.gauge_depth_m
        if zs.max() < h:
            raise ConfigError(f"gauge_depth_m = {h:g}: the rail profile {self.rail.name!r} "
                              f"does not reach that depth on its gauge side; give "
                              f"rail_spacing_m instead")
        inside = zs <= h
        y_min = float(np.min(ys[inside]))
        # refine at the crossing of the gauge depth (the face widens downwards)
        idx = np.nonzero((zs[:-1] - h) * (zs[1:] - h) <= 0)[0]
        for i in idx:
            t = (h - zs[i]) / (zs[i + 1] - zs[i]) if zs[i + 1] != zs[i] else 0.0
            y_min = min(y_min, float(ys[i] + t * (ys[i + 1] - ys[i])))
        return y_min

    @property
    def rail_reference(self):
        """Side-frame position (y, z down) of the rail's own origin (top of centre line)."""
        _ = self.rail_samples
        return self._rail_ref

    @property
    def wheel_reference_y_m(self) -> float:
        """Side-frame lateral position of a centred wheel's taping-line centre."""
        return 0.5 * self.back_to_back_m - self.wheel.flange_back_m

    def _check_centred(self):
        """The centred wheel must rest on its tread, clear of the flange."""
        n, out = self.wheel_contact(0.0, 0.0, 0.0)
        if n == 0:
            raise ConfigError("the centred wheel does not reach its rail: check "
                              "track_gauge_m, back_to_back_m and the profiles")
        k = int(np.argmin(out[:, F_GAP]))
        angle = -math.atan(out[k, F_WHEEL_SLOPE])
        if angle > self.flange_angle_rad or abs(out[k, F_GAP]) > 3e-3:
            raise ConfigError(f"back_to_back_m = {self.back_to_back_m:g} with track_gauge_m ="
                              f" {self.track_gauge_m:g}: the centred wheelset already bears"
                              f" on its flanges (contact angle {angle:.2f} rad)")

    def arrays(self):
        """The arrays ``wheel_candidates`` takes (wheel samples, rail samples)."""
        return (*self.wheel_samples, *self.rail_samples)

    # --- one wheel
    def wheel_contact(self, y_rel_m=0.0, roll_rad=0.0, yaw_rad=0.0, z_m=None,
                      side="right"):
        """Candidates of one wheel with its taping-line centre ``y_rel_m`` field-ward of
        its centred position, in its side frame (roll, yaw as seen in that frame),
        at height ``z_m`` (side frame, z down; default: the centre r0 above the rail top).
        Returns (n, out[3, N_FIELDS]) (slots TREAD, FLANGE, MAIN)."""
        out = np.empty((3, N_FIELDS))
        zc = -self.nominal_radius_m if z_m is None else z_m
        n = wheel_candidates(*self.arrays(), self.nominal_radius_m,
                             self.wheel_reference_y_m + y_rel_m, zc, roll_rad, yaw_rad,
                             self.separation_m, self.max_gap_m, self.flange_angle_rad, out)
        return n, out

    # --- the rigid wheelset
    def solve(self, y_m: float, yaw_rad: float = 0.0, *, rail_left=(0.0, 0.0, 0.0),
              rail_right=(0.0, 0.0, 0.0)) -> WheelsetState:
        """Roll and height of the rigid wheelset at shift ``y_m`` and yaw ``yaw_rad`` from
        the condition that both wheels touch, and each wheel's contact candidates.

        ``rail_left/right`` = (lateral_m positive right, rise_m positive up, roll_rad
        positive lowering the right side) of each rail's head reference point (the top of
        its centre line), track frame.
        """
        L = self.wheel_reference_y_m
        r0 = self.nominal_radius_m
        arrays = self.arrays()
        ref_y, ref_z = self.rail_reference
        # rail poses in the side frames (z down)
        dyr, dzr, rr = rail_right[0], -rail_right[1], rail_right[2]
        dyl, dzl, rl = -rail_left[0], -rail_left[1], -rail_left[2]
        outs = {"right": np.empty((3, N_FIELDS)), "left": np.empty((3, N_FIELDS))}
        cy = math.cos(yaw_rad)

        def gaps(phi, zc=-r0):
            cph, sph = math.cos(phi), math.sin(phi)
            res = []
            for side, sgn, (dy, dz, rroll) in (("right", 1.0, (dyr, dzr, rr)),
                                              ("left", -1.0, (dyl, dzl, rl))):
                yc = sgn * y_m + L * cy * cph
                zw = zc + sgn * L * sph
                y2, z2, p2 = wheel_pose_in_rail_frame(yc, zw, sgn * phi, ref_y, ref_z,
                                                      dy, dz, rroll)
                n = wheel_candidates(*arrays, r0, y2, z2, p2, sgn * yaw_rad,
                                     self.separation_m, self.max_gap_m,
                                     self.flange_angle_rad, outs[side])
                if n == 0:
                    raise ConfigError(f"y = {y_m * 1e3:g} mm: the {side} wheel is off the "
                                      f"rail (no contact)")
                g = float(outs[side][MAIN, F_GAP])
                res.append(g / math.cos(rroll))
            return res

        def f(phi):
            gr, gl = gaps(phi)
            return gr - gl

        lo, hi = -0.02, 0.02
        flo, fhi = f(lo), f(hi)
        while flo * fhi > 0 and hi < 0.3:
            lo, hi = 2 * lo, 2 * hi
            flo, fhi = f(lo), f(hi)
        if flo * fhi > 0:
            raise ConfigError(f"y = {y_m * 1e3:g} mm: no roll angle brings both wheels "
                              f"onto the rails")
        phi = brentq(f, lo, hi, xtol=1e-13, rtol=1e-12, maxiter=200)
        gr, gl = gaps(phi)
        zc = -r0 + gr  # both gaps closed (gr == gl)
        gaps(phi, zc)  # candidates at the touching pose
        z0 = self.centred_height_m
        state = WheelsetState(y_m=y_m, yaw_rad=yaw_rad, roll_rad=phi, rise_m=z0 - zc,
                              center_z_m=zc)
        for side, sgn in (("right", 1.0), ("left", -1.0)):
            o = outs[side]
            gmin = float(o[MAIN, F_GAP])
            pts = []
            # the wheel's taping-line centre lies at x = -+L a_x from the wheelset centre
            x_wheel = -sgn * L * math.sin(yaw_rad) * math.cos(phi)
            for slot in (TREAD, FLANGE):
                if o[slot, F_GAP] >= NO_CONTACT:
                    continue
                pts.append(ContactPoint.from_row(o[slot], slot, sgn, gmin,
                                                 self.contact_tolerance_m, x_wheel))
            setattr(state, side, pts)
        return state

    @cached_property
    def centred_height_m(self) -> float:
        """Wheelset centre height (z down) of the centred, unyawed wheelset."""
        n, out = self.wheel_contact(0.0, 0.0, 0.0)
        return -self.nominal_radius_m + float(np.min(out[:, F_GAP]))


def _check(name, value, lo, hi):
    if not (isinstance(value, (int, float)) and lo <= value <= hi and math.isfinite(value)):
        raise ConfigError(f"{name} = {value!r}; allowed range {lo:g} to {hi:g}")


@dataclass
class ContactPoint:
    """One contact point of one wheel in the rigid solution (track-frame conventions of
    the module docstring; SI units)."""

    slot: str                 # "tread" or "flange"
    gap_m: float              # vertical gap left at this point (0 where it touches)
    in_contact: bool          # gap within the contact tolerance
    contact_angle_rad: float  # positive towards the flange
    rolling_radius_m: float
    wheel_lateral_m: float    # on the wheel profile from the taping line, + field side
    rail_lateral_m: float     # on the rail profile (own frame), + field side
    y_m: float                # track frame, + right
    z_m: float                # track frame, + down (rail top = 0)
    x_m: float                # track frame, ahead of the wheelset centre, m
    lead_m: float             # ahead of the wheel's own centre on the axle (lead/lag)
    wheel_curvature_1pm: float
    rail_curvature_1pm: float
    wheel_slope: float        # d(radius)/d(axle coordinate) at the contact, wheel frame

    @classmethod
    def from_row(cls, row, slot, sgn, gmin, tol, x_wheel=0.0):
        gap = float(row[F_GAP] - gmin)
        return cls("tread" if slot == TREAD else "flange", gap, gap <= tol,
                   float(row[F_ANGLE]), float(row[F_RADIUS]), float(row[F_WHEEL_S]),
                   float(row[F_RAIL_Q]), float(sgn * row[F_Y]), float(row[F_Z]),
                   float(row[F_X] + x_wheel), float(row[F_X]), float(row[F_WHEEL_CURV]),
                   float(row[F_RAIL_CURV]), float(row[F_WHEEL_SLOPE]))


@dataclass
class WheelsetState:
    """The rigid wheelset's position from the two-wheel contact constraint."""

    y_m: float
    yaw_rad: float
    roll_rad: float
    rise_m: float      # wheelset centre height above the centred wheelset's, + up
    center_z_m: float  # wheelset centre, side/track frame z (down) from the rail top
    left: list = field(default_factory=list)
    right: list = field(default_factory=list)

    def main(self, side: str) -> ContactPoint:
        """The touching point of a wheel (the flange one when both touch)."""
        pts = [p for p in getattr(self, side) if p.in_contact] or getattr(self, side)
        return max(pts, key=lambda p: (p.in_contact, p.slot == "flange", -p.gap_m))

    def n_contacts(self, side: str) -> int:
        return sum(p.in_contact for p in getattr(self, side))

    @property
    def delta_r_m(self) -> float:
        """Rolling radius difference r_right - r_left of the touching points."""
        return self.main("right").rolling_radius_m - self.main("left").rolling_radius_m


def make_wheelset(wheel="LMA", rail="60N", *, inclination="1/40", track_gauge_m=1.435,
                  back_to_back_m=None, nominal_radius_m=None, gauge_depth_m=None,
                  **kw) -> WheelsetOnTrack:
    """A validated ``WheelsetOnTrack`` from presets or profiles.

    Defaults follow the pair: Chinese high-speed practice for Chinese profiles (LMA, LMB,
    XP55 wheels: back-to-back 1353 mm, r0 430 mm; 60N rail: gauge measured 16 mm below the
    top), UIC practice otherwise (1360 mm, 460 mm, 14 mm).
    """
    w = load_wheel(wheel)
    r = load_rail(rail)
    chinese_wheel = w.name in ("LMA", "LMB", "XP55")
    if back_to_back_m is None:
        back_to_back_m = 1.353 if chinese_wheel else 1.360
    if nominal_radius_m is None:
        nominal_radius_m = 0.430 if chinese_wheel else 0.460
    if gauge_depth_m is None:
        gauge_depth_m = 0.016 if r.chinese_practice else 0.014
    return WheelsetOnTrack(w, r, float(nominal_radius_m), float(back_to_back_m),
                           float(track_gauge_m), parse_inclination(inclination),
                           float(gauge_depth_m), **kw)


# ----------------------------------------------------------------------------- tables
@dataclass
class WheelContactTable:
    """One wheel's contact candidates over (lateral offset, roll) relative to its rail.

    ``values[i, j, slot, field]`` (slots TREAD, FLANGE, MAIN) at y_rel = y0 + i dy,
    roll = phi0 + j dphi, with the
    wheel's taping-line centre at the reference height z = -r0 (side frame, z down): the
    ``F_GAP`` field is then the clearance h: a candidate touches when the centre has moved
    down by h. Positions F_Y, F_Z are relative to the wheel's taping-line centre.
    """

    y0: float
    dy: float
    phi0: float
    dphi: float
    values: np.ndarray
    nominal_radius_m: float
    wheel_reference_y_m: float
    rail_reference: tuple

    @property
    def y_grid(self):
        return self.y0 + self.dy * np.arange(self.values.shape[0])

    @property
    def phi_grid(self):
        return self.phi0 + self.dphi * np.arange(self.values.shape[1])


def build_wheel_table(setup: WheelsetOnTrack, y_range_m=(-0.015, 0.015), dy_m=1e-4,
                      roll_range_rad=(-0.025, 0.025), droll_rad=5e-4) -> WheelContactTable:
    """Tabulate one wheel's contact candidates (compiled loop; about 1 s for the defaults).

    The roll step matters for conformal pairs (S1002/UIC60), where the contact point runs
    quickly across the tread as the wheel rolls: 0.5 mrad keeps the clearance within
    about 0.3 micrometres of the exact value (2 mrad: 5 micrometres)."""
    _check("dy_m", dy_m, 1e-6, 1e-3)
    _check("droll_rad", droll_rad, 1e-5, 0.02)
    ny = int(round((y_range_m[1] - y_range_m[0]) / dy_m)) + 1
    nphi = int(round((roll_range_rad[1] - roll_range_rad[0]) / droll_rad)) + 1
    if ny < 2 or nphi < 2:
        raise ConfigError("y_range_m and roll_range_rad must each span at least one step")
    yg = y_range_m[0] + dy_m * np.arange(ny)
    pg = roll_range_rad[0] + droll_rad * np.arange(nphi)
    values = np.empty((ny, nphi, 3, N_FIELDS))
    _fill_wheel_table(*setup.arrays(), setup.nominal_radius_m, setup.wheel_reference_y_m,
                      yg, pg, setup.separation_m, setup.max_gap_m, setup.flange_angle_rad,
                      values)
    return WheelContactTable(float(yg[0]), float(dy_m), float(pg[0]), float(droll_rad),
                             values, setup.nominal_radius_m, setup.wheel_reference_y_m,
                             setup.rail_reference)


@nb.njit(cache=True)
def _blend_slots(cell, wa0, wa1, wb0, wb1, out):
    """Interpolate the nodes of a table cell ``cell[ia, ib, slot, field]`` (ia, ib < 2;
    slots TREAD, FLANGE, MAIN) with weights wa[ia] wb[ib] into ``out[slot, field]``
    (TREAD, FLANGE); returns the number of contacts.

    Two contacts are returned only where both candidates exist at every node of the cell;
    otherwise the lowest candidate (MAIN, whose clearance is continuous) is returned alone,
    in the slot it holds at most of the weight. Empty slots: F_GAP = NO_CONTACT, NaN."""
    two = cell.shape[1] == 2
    w00 = wa0 * wb0
    w10 = wa1 * wb0
    w01 = wa0 * wb1 if two else 0.0
    w11 = wa1 * wb1 if two else 0.0
    both = True
    anyc = True
    w_tread = 0.0
    for k in range(4):
        ia, ib = k % 2, k // 2
        w = w00 if k == 0 else (w10 if k == 1 else (w01 if k == 2 else w11))
        if w <= 0.0:
            continue
        if cell[ia, ib, TREAD, F_GAP] >= NO_CONTACT or cell[ia, ib, FLANGE, F_GAP] >= NO_CONTACT:
            both = False
        if cell[ia, ib, MAIN, F_GAP] >= NO_CONTACT:
            anyc = False
        elif (cell[ia, ib, TREAD, F_GAP] < NO_CONTACT
              and cell[ia, ib, TREAD, F_WHEEL_S] == cell[ia, ib, MAIN, F_WHEEL_S]):
            w_tread += w
    for s in range(2):
        for f in range(N_FIELDS):
            out[s, f] = np.nan
        out[s, F_GAP] = NO_CONTACT
    if not anyc:
        return 0
    if both:
        _interp_cell(cell, TREAD, w00, w10, w01, w11, out, TREAD)
        _interp_cell(cell, FLANGE, w00, w10, w01, w11, out, FLANGE)
        return 2
    _interp_cell(cell, MAIN, w00, w10, w01, w11, out, TREAD if w_tread >= 0.5 else FLANGE)
    return 1


@nb.njit(cache=True)
def _interp_cell(cell, src, w00, w10, w01, w11, out, dst):
    two = cell.shape[1] == 2
    for f in range(N_FIELDS):
        v = 0.0
        if w00 > 0.0:
            v += w00 * cell[0, 0, src, f]
        if w10 > 0.0:
            v += w10 * cell[1, 0, src, f]
        if two:
            if w01 > 0.0:
                v += w01 * cell[0, 1, src, f]
            if w11 > 0.0:
                v += w11 * cell[1, 1, src, f]
        out[dst, f] = v


@nb.njit(cache=True)
def lookup_wheel(y0, dy, phi0, dphi, values, y_rel, phi, out):
    """Bilinear look-up of a ``WheelContactTable`` at (y_rel, phi) into ``out[2, N_FIELDS]``.

    Two contacts come back where both candidates exist at all four surrounding nodes,
    else the lowest one alone (``_blend_slots``). Empty slots have F_GAP = NO_CONTACT and
    NaN fields. Out-of-range arguments are clamped to the table's edge. Returns the number
    of contacts.
    """
    ny, nphi = values.shape[0], values.shape[1]
    ty = (y_rel - y0) / dy
    tp = (phi - phi0) / dphi
    if ty < 0.0:
        ty = 0.0
    elif ty > ny - 1.000001:
        ty = ny - 1.000001
    if tp < 0.0:
        tp = 0.0
    elif tp > nphi - 1.000001:
        tp = nphi - 1.000001
    i, j = int(ty), int(tp)
    fy, fp = ty - i, tp - j
    return _blend_slots(values[i:i + 2, j:j + 2], 1.0 - fy, fy, 1.0 - fp, fp, out)


@nb.njit(cache=True)
def wheel_contact_from_table(y0, dy, phi0, dphi, values, r0, y_ref, yc, zc, phi, psi, out):
    """Per-wheel contact state for a kernel, from a ``WheelContactTable``.

    The wheel's taping-line centre is at (yc, zc) in its rail's side frame (z down; use
    ``wheel_pose_in_rail_frame`` for a moving rail), rolled by ``phi`` and yawed by ``psi``.
    Fills ``out[2, N_FIELDS]`` like ``lookup_wheel`` but with ``F_GAP`` = the remaining
    vertical gap at this pose (negative = penetration; F_Y, F_Z absolute in the side frame;
    F_X the contact lead). Yaw enters to second order: the silhouette of a yawed wheel lies
    lower by r tan^2(gamma_w) psi^2 / 2 at a wheel slope tan(gamma_w), and the contact leads
    by x = r tan(gamma_w) tan(psi) (first order; exact values: ``WheelsetOnTrack.solve``).
    """
    n = lookup_wheel(y0, dy, phi0, dphi, values, yc - y_ref, phi, out)
    for s in range(2):
        if out[s, F_GAP] >= NO_CONTACT:
            continue
        r = out[s, F_RADIUS]
        sl = out[s, F_WHEEL_SLOPE]
        out[s, F_GAP] = out[s, F_GAP] - (zc + r0) - 0.5 * r * sl * sl * psi * psi
        out[s, F_X] = -r * sl * math.tan(psi) - out[s, F_Y] * math.sin(psi)
        out[s, F_Y] += yc
        out[s, F_Z] += zc
    return n


@dataclass
class WheelsetContactTable:
    """The rigid wheelset solution over the shift y (uniform grid, y0 + i dy).

    ``roll``, ``rise`` (m, + up), ``center_z`` (m, z down) per shift; ``values[i, side,
    slot, field]`` with side 0 = left, 1 = right, slots TREAD, FLANGE, MAIN (the lowest),
    in track-frame conventions (F_Y track lateral, F_X ahead of the wheelset centre, F_GAP
    the gap left at that point: 0 where it touches).
    """

    y0: float
    dy: float
    yaw_per_y: float
    roll: np.ndarray
    rise: np.ndarray
    center_z: np.ndarray
    values: np.ndarray
    setup: WheelsetOnTrack = field(repr=False)

    @property
    def y(self):
        return self.y0 + self.dy * np.arange(self.roll.shape[0])

    def column(self, side: str, name: str, slot: str = "main"):
        """A field along y for a side ('left'/'right'); slot 'tread', 'flange' or 'main'
        (the touching point; the flange one when both touch)."""
        s = 0 if side == "left" else 1
        f = FIELDS.index(name)
        v = self.values[:, s]
        if slot == "tread":
            return v[:, TREAD, f].copy()
        if slot == "flange":
            return v[:, FLANGE, f].copy()
        tol = self.setup.contact_tolerance_m
        use_flange = v[:, FLANGE, F_GAP] <= tol
        return np.where(use_flange, v[:, FLANGE, f], v[:, TREAD, f])

    def n_contacts(self, side: str):
        s = 0 if side == "left" else 1
        return np.sum(self.values[:, s, :2, F_GAP] <= self.setup.contact_tolerance_m, axis=1)

    @property
    def delta_r(self):
        return (self.column("right", "rolling_radius_m")
                - self.column("left", "rolling_radius_m"))


def build_wheelset_table(setup: WheelsetOnTrack, y_m, yaw_per_y: float = 0.0,
                         **solve_kw) -> WheelsetContactTable:
    """Solve the rigid wheelset at each shift of the uniform grid ``y_m`` (yaw =
    ``yaw_per_y`` * y, rad per m) and store the result for ``lookup_wheelset``."""
    y = np.asarray(y_m, float)
    if y.ndim != 1 or y.size < 2:
        raise ConfigError("y_m must be a 1-D grid of at least two shifts")
    dy = float(y[1] - y[0])
    if not dy > 0 or not np.allclose(np.diff(y), dy, rtol=1e-6, atol=1e-12):
        raise ConfigError("y_m must be uniform and increasing")
    n = y.size
    roll, rise, cz = np.empty(n), np.empty(n), np.empty(n)
    values = np.full((n, 2, 3, N_FIELDS), np.nan)
    for i, yi in enumerate(y):
        st = setup.solve(float(yi), yaw_per_y * float(yi), **solve_kw)
        roll[i], rise[i], cz[i] = st.roll_rad, st.rise_m, st.center_z_m
        for s, side in enumerate(("left", "right")):
            values[i, s, :, F_GAP] = NO_CONTACT  # TREAD, FLANGE, MAIN
            pts = getattr(st, side)
            for p in pts:
                slot = TREAD if p.slot == "tread" else FLANGE
                values[i, s, slot] = _row(p)
            if pts:
                values[i, s, MAIN] = _row(min(pts, key=lambda p: p.gap_m))
    return WheelsetContactTable(float(y[0]), dy, float(yaw_per_y), roll, rise, cz, values,
                                setup)


def _row(p):
    return (p.gap_m, p.contact_angle_rad, p.rolling_radius_m, p.wheel_lateral_m,
            p.rail_lateral_m, p.y_m, p.z_m, p.x_m, p.wheel_curvature_1pm,
            p.rail_curvature_1pm, p.wheel_slope)


@nb.njit(cache=True)
def lookup_wheelset(y0, dy, roll, rise, values, y, out):
    """Linear look-up of a ``WheelsetContactTable`` at shift ``y``: fills
    ``out[side, slot, field]`` (side 0 left, 1 right; slots blended as in
    ``lookup_wheel``) and returns (roll, rise)."""
    n = roll.shape[0]
    t = (y - y0) / dy
    if t < 0.0:
        t = 0.0
    elif t > n - 1.000001:
        t = n - 1.000001
    i = int(t)
    f = t - i
    for side in range(2):
        _blend_slots(values[i:i + 2, side:side + 1], 1.0 - f, f, 1.0, 0.0, out[side])
    return roll[i] * (1.0 - f) + roll[i + 1] * f, rise[i] * (1.0 - f) + rise[i + 1] * f
