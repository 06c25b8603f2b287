"""Rail-top vertical irregularity: measured/random profiles from CSV and local defects.

User convention: elevation positive UP, in metres inside the library (CSV files carry
millimetres), distance 0 at the leading wheel's start position; every wheel sees the
profile at its own position. The random/measured profile is ramped in by a raised cosine
over the first ``ramp_length_m`` so that a run starts on a flat track; defects are not ramped.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .config import ConfigError, DefectConfig, ExcitationConfig, LateralDefectConfig
from .irregularity import RandomProfile, compose_rails
from .spectra import get_spectrum

__all__ = ["ProfileFileError", "ProfileTooShortError", "read_profile_csv", "write_profile_csv",
           "defect_elevation", "build_profile", "ramp_in", "random_rail_profile",
           "wheel_flat_tables", "support_table", "wheel_flat_depth",
           "RAIL_GEOMETRY_KEYS", "GEOMETRY_HEADER", "read_geometry_csv", "write_geometry_csv",
           "random_rail_geometry", "lateral_defect_offsets", "build_rail_geometry"]


class ProfileFileError(ConfigError):
    """A profile file is malformed (names the file and row)."""


def read_profile_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``distance_m,elevation_mm`` (positive up). Returns (distance m, elevation m)."""
    path = Path(path)
    if not path.is_file():
        raise ProfileFileError(f"irregularity file not found: {path}")
    with path.open(newline="") as fh:
        reader = csv.reader(row for row in fh if row.strip() and not row.lstrip().startswith("#"))
        try:
            header = [h.strip().lower() for h in next(reader)]
        except StopIteration:
            raise ProfileFileError(f"{path}: empty file") from None
        if header != ["distance_m", "elevation_mm"]:
            raise ProfileFileError(
                f"{path}: header must be 'distance_m,elevation_mm' (units: metres, millimetres, "
                f"elevation positive up), got {','.join(header)!r}")
        xs, zs = [], []
        for row_no, row in enumerate(reader, start=2):
            if len(row) != 2:
                raise ProfileFileError(f"{path}: row {row_no} has {len(row)} columns, expected 2")
            try:
                x, z = float(row[0]), float(row[1])
            except ValueError:
                raise ProfileFileError(f"{path}: row {row_no} is not numeric: {row!r}") from None
            if not (math.isfinite(x) and math.isfinite(z)):
                raise ProfileFileError(f"{path}: row {row_no} holds NaN or infinity: {row!r}")
            if xs and x <= xs[-1]:
                raise ProfileFileError(
                    f"{path}: row {row_no}: distance {x} m is not greater than the previous "
                    f"{xs[-1]} m (distance must increase strictly)")
            xs.append(x)
            zs.append(z)
    if len(xs) < 2:
        raise ProfileFileError(f"{path}: needs at least two data rows")
    return np.array(xs), np.array(zs) * 1e-3


def write_profile_csv(path, distance_m, elevation_m) -> None:
    """Write a profile in the format :func:`read_profile_csv` reads."""
    with Path(path).open("w", newline="") as fh:
        fh.write("distance_m,elevation_mm\n")
        for x, z in zip(np.asarray(distance_m), np.asarray(elevation_m) * 1e3, strict=True):
            fh.write(f"{x:.6f},{z:.6f}\n")


def ramp_in(x: np.ndarray, ramp_length_m: float) -> np.ndarray:
    """Raised-cosine window: 0 for x <= 0, 1 for x >= ramp_length_m."""
    if ramp_length_m <= 0:
        return (x >= 0).astype(float)
    x = np.asarray(x, float)
    out = np.where(x >= ramp_length_m, 1.0, 0.0)  # the window's value there, exactly
    part = (x > 0) & (x < ramp_length_m)  # the cosine only where it is neither 0 nor 1
    out[part] = 0.5 * (1.0 - np.cos(np.pi * (x[part] / ramp_length_m)))
    return out


def _ramped(ramp: np.ndarray):
    """Where the ramp-in window is nonzero (a mask; None: nowhere). Behind the start it is
    0, and a random profile there would only be multiplied by it: the grid behind the start
    (the pre-roll and the vehicle's length, 38 m of a reset's 138 m at 300 km/h) is not
    evaluated. The profile is a function of absolute position, so the points ahead get the
    same values either way, and those behind stay exactly 0."""
    live = ramp > 0.0
    if not live.any():
        return None
    return slice(None) if live.all() else live


def defect_elevation(defect: DefectConfig, x: np.ndarray, wheel_radius_m: float) -> np.ndarray:
    """Rail-top elevation (m, positive up) that a wheel centre follows over one defect."""
    x = np.asarray(x, float)
    x0 = defect.position_m
    if defect.type == "cosine":
        d = defect.depth_mm * 1e-3
        u = (x - x0) / defect.length_m
        inside = (u >= 0) & (u <= 1)
        return np.where(inside, -0.5 * d * (1 - np.cos(2 * np.pi * u)), 0.0)
    if defect.type == "harmonic":
        a = defect.amplitude_mm * 1e-3
        inside = (x >= x0) & (x <= x0 + defect.length_m)
        return np.where(inside, a * np.sin(2 * np.pi * (x - x0) / defect.wavelength_m), 0.0)
    if defect.type == "weld":
        z = np.zeros_like(x)
        for length, depth in ((defect.length_m, defect.depth_mm),
                              (defect.short_length_m, defect.short_depth_mm)):
            u = (x - (x0 - 0.5 * length)) / length
            inside = (u >= 0) & (u <= 1)
            z += np.where(inside, -0.5 * depth * 1e-3 * (1 - np.cos(2 * np.pi * u)), 0.0)
        return z
    if defect.type == "settlement":
        d = defect.depth_mm * 1e-3
        u = (x - x0) / defect.length_m
        if (defect.shape or "basin") == "basin":
            inside = (u >= 0) & (u <= 1)
            return np.where(inside, -0.5 * d * (1 - np.cos(2 * np.pi * u)), 0.0)
        return -d * np.clip(u, 0.0, 1.0)  # ramp: settles over L, then stays down
    if defect.type == "wheel_flat":
        return np.zeros_like(x)  # wheel-fixed: see wheel_flat_tables
    if defect.type == "dipped_joint":
        alpha = 0.5 * defect.total_angle_rad
        a = defect.half_length_m
        return -alpha * np.clip(a - np.abs(x - x0), 0.0, None)
    if defect.type == "step":
        # the wheel centre follows the envelope of a wheel of radius R over the corner
        h = defect.height_mm * 1e-3
        R = wheel_radius_m
        z = np.where(x >= x0, h, 0.0)
        if h > 0:  # step up: the corner lifts the wheel before x0
            dxc = np.clip(x0 - x, 0.0, R)
            lift = h - R + np.sqrt(R**2 - dxc**2)
            z = np.where(x < x0, np.maximum(0.0, lift), z)
        elif h < 0:  # step down: the wheel pivots over the corner (if it stays in contact)
            dxc = np.clip(x - x0, 0.0, R)
            pivot = np.sqrt(R**2 - dxc**2) - R
            z = np.where(x >= x0, np.maximum(h, pivot), z)
        return z
    raise ConfigError(f"unknown defect type {defect.type!r}")


def random_rail_profile(excitation: ExcitationConfig, x_min: float, x_max: float, seed=0):
    """The scenario's random rail profile (x, z up, m) on [x_min, x_max], from ``seed``.

    Components get the children of ``SeedSequence(seed)`` in the fixed order of
    :func:`vtgym.irregularity.random_rails` (vertical, alignment, cross-level, gauge), so
    the vertical profile of a run equals ``random_rails(spectrum, ..., seed)["vertical"]``.
    """
    name = excitation.spectrum
    children = np.random.SeedSequence(seed).spawn(5 if name == "china_trunk" else 4)
    kw = dict(band_m=excitation.spectrum_band_m, n_harmonics=excitation.spectrum_harmonics,
              scale=excitation.spectrum_scale)

    def component(comp, child):
        spec = get_spectrum(name, comp, excitation.spectrum_class,
                            excitation.spectrum_short_wave)
        gen = RandomProfile(spec, seed=child, **kw)
        return gen.sample(x_min, x_max - x_min)

    if name == "china_trunk":  # left and right rails are spectra of their own
        comp, child = (("vertical_right", children[1]) if excitation.rail == "right"
                       else ("vertical_left", children[0]))
        return component(comp, child)
    x, z = component("vertical", children[0])
    if excitation.rail != "mean":
        xc, zc = component("cross_level", children[2])
        z = z + (0.5 if excitation.rail == "left" else -0.5) * np.interp(x, xc, zc)
    return x, z


class ProfileTooShortError(ConfigError):
    """A measured profile ends before the run does (and ``extend_profile`` is not set)."""


def check_profile_length(excitation: ExcitationConfig, px: np.ndarray,
                          grid_x: np.ndarray) -> None:
    need = float(grid_x[-1])
    # one grid step of slack: the grid's last point rounds the run's end up
    tol = float(grid_x[1] - grid_x[0]) if grid_x.size > 1 else 0.0
    if px[-1] >= need - tol - 1e-9 or getattr(excitation, "extend_profile", False):
        return
    src = f" ({excitation.profile_file})" if excitation.profile_file else ""
    raise ProfileTooShortError(
        f"measured profile{src} covers {px[0]:.2f} to {px[-1]:.2f} m "
        f"({px[-1] - px[0]:.2f} m), but the run needs it up to {need:.2f} m (its excitation "
        f"grid spans {float(grid_x[0]):.2f} to {need:.2f} m, incl. the vehicle span and "
        f"pre-roll behind the start and a margin past the last wheel position); give a longer "
        f"profile, shorten the run, or set excitation.extend_profile = true "
        f"(vtgym simulate --extend-profile) to hold its last value after its end")


def build_profile(excitation: ExcitationConfig, grid_x: np.ndarray, wheel_radius_m: float,
                  profile: tuple[np.ndarray, np.ndarray] | None = None, seed=0,
                  random: bool = True) -> np.ndarray:
    """Elevation (m, up) on ``grid_x``: ramped random + measured profile plus local defects.

    ``profile`` = (distance_m, elevation_m) overrides ``excitation.profile_file``; before
    its start the elevation is zero. It must reach the end of ``grid_x`` (the model's grid
    covers the whole run: the vehicle span and pre-roll behind the start, the last wheel
    position and a margin ahead): a shorter one raises :class:`ProfileTooShortError`
    unless ``excitation.extend_profile`` is set, which holds its last value beyond its end.
    ``random=False`` leaves the random profile out (the CLI's --irregularity-file replaces
    it).
    """
    grid_x = np.asarray(grid_x, float)
    z = np.zeros_like(grid_x)
    if random and excitation.spectrum is not None:
        ramp = ramp_in(grid_x, excitation.ramp_length_m)
        live = _ramped(ramp)  # the harmonic sums only where the ramp lets them through
        if live is not None:
            x = grid_x[live]
            xr, zr = random_rail_profile(excitation, float(x.min()), float(x.max()), seed)
            z[live] += np.interp(x, xr, zr) * ramp[live]
    if profile is None and excitation.profile_file:
        profile = read_profile_csv(excitation.profile_file)
    if profile is not None:
        px, pz = (np.asarray(a, float) for a in profile)
        if px.ndim != 1 or px.shape != pz.shape or px.size < 2:
            raise ConfigError("profile must be two 1-D arrays of equal length >= 2")
        if np.any(np.diff(px) <= 0):
            i = int(np.argmax(np.diff(px) <= 0)) + 1
            raise ConfigError(f"profile distance must increase strictly (index {i})")
        if not (np.all(np.isfinite(px)) and np.all(np.isfinite(pz))):
            raise ConfigError("profile holds NaN or infinite values")
        check_profile_length(excitation, px, grid_x)
        z += np.interp(grid_x, px, pz, left=0.0, right=pz[-1]) * ramp_in(
            grid_x, excitation.ramp_length_m)
    for d in excitation.defects:
        z += defect_elevation(d, grid_x, wheel_radius_m)
    return z


def wheel_flat_depth(length_m: float, wheel_radius_m: float) -> float:
    """Depth (m) of a new flat of chord length L: R (1 - cos theta), sin theta = L / 2R."""
    return wheel_radius_m * (1 - math.cos(math.asin(length_m / (2 * wheel_radius_m))))


def wheel_flat_tables(excitation: ExcitationConfig, wheel_radius_m: float,
                      resolution_m: float = 5e-4) -> np.ndarray | None:
    """Wheel-centre drop (m) of each wheel over one revolution of the running distance.

    Returns (4, n) over x in [0, 2 pi R] (phase included: the flat first meets the rail at
    ``first_impact_m`` and every 2 pi R after), or None without wheel flats.
    """
    flats = [d for d in excitation.defects if d.type == "wheel_flat"]
    if not flats:
        return None
    circ = 2 * math.pi * wheel_radius_m
    n = int(math.ceil(circ / resolution_m)) + 1
    x = np.linspace(0.0, circ, n)
    tab = np.zeros((4, n))
    for d in flats:
        depth = d.depth_mm * 1e-3 if d.depth_mm is not None else wheel_flat_depth(
            d.length_m, wheel_radius_m)
        s = (x - d.first_impact_m) % circ
        drop = np.where(s <= d.length_m, 0.5 * depth * (1 - np.cos(2 * np.pi * s / d.length_m)),
                        0.0)
        tab[int(d.wheel) - 1] += drop
    return tab


def support_table(excitation: ExcitationConfig, spacing_m: float, x_min: float, x_max: float,
                  track_kind: str):
    """(first support, table (n, 5)) of per-support factors over [x_min, x_max], or None.

    Columns: pad stiffness factor, pad damping factor, foundation stiffness factor,
    foundation damping factor, gap (m). Support i sits at x = (i + 1/2) * spacing.
    """
    defects = excitation.support_defects
    if not defects:
        return None
    i0 = int(math.floor(x_min / spacing_m)) - 1
    i1 = int(math.ceil(x_max / spacing_m)) + 1
    xs = (np.arange(i0, i1 + 1) + 0.5) * spacing_m
    tab = np.zeros((xs.size, 5))
    tab[:, :4] = 1.0
    for d in defects:
        if d.type in ("stiffness_zone", "transition"):
            if track_kind != "ballasted" and d.foundation_factor not in (None, 1.0):
                raise ConfigError("excitation.support_defects: foundation_factor applies to "
                                  "ballasted track only")
            fp = 1.0 if d.pad_factor is None else d.pad_factor
            ff = 1.0 if d.foundation_factor is None else d.foundation_factor
            u = (xs - d.position_m) / d.length_m
            if d.type == "stiffness_zone":
                w = ((u >= 0) & (u <= 1)).astype(float)
            else:
                u = np.clip(u, 0.0, 1.0)
                w = u if (d.shape or "linear") == "linear" else 0.5 * (1 - np.cos(np.pi * u))
            tab[:, 0] *= 1 + w * (fp - 1)
            tab[:, 1] *= 1 + w * (fp - 1)
            tab[:, 2] *= 1 + w * (ff - 1)
            tab[:, 3] *= 1 + w * (ff - 1)
        else:
            first = int(np.argmax(xs >= d.position_m))
            rows = slice(first, first + int(d.count or 1))
            if d.type == "hanging_sleeper":
                if track_kind != "ballasted":
                    raise ConfigError("excitation.support_defects: hanging_sleeper applies to "
                                      "ballasted track only")
                tab[rows, 4] = d.gap_mm * 1e-3
            else:  # failed fastener
                tab[rows, 0] = 0.0
                tab[rows, 1] = 0.0
    return i0, tab


# =========================================================================== spatial model
# Left/right rail geometry for the spatial model. User convention: x forward (distance 0 at
# the leading wheel's start), lateral y positive towards the RIGHT rail, vertical positive
# UP (the kernels use Zhai's right-handed x forward, y right, z down: only the vertical sign
# differs). Cross-level c = z_L - z_R (positive: left rail higher), gauge g positive =
# widening (see vtgym.irregularity.compose_rails).

RAIL_GEOMETRY_KEYS = ("left_vertical_m", "right_vertical_m", "left_lateral_m",
                      "right_lateral_m")
GEOMETRY_HEADER = ("distance_m,left_vertical_mm,right_vertical_mm,left_lateral_mm,"
                   "right_lateral_mm")
_PROFILE_HEADER = "distance_m,elevation_mm"
GEOMETRY_MAX_ABS_MM = 500.0  # larger values are not rail irregularities in mm


def read_geometry_csv(path) -> dict:
    """Read a measured rail-geometry file (header line required), either

    * ``distance_m,left_vertical_mm,right_vertical_mm,left_lateral_mm,right_lateral_mm``, or
    * ``distance_m,elevation_mm`` (the vertical model's file): the same vertical profile on
      both rails and no lateral irregularity.

    Units: distance in metres, strictly increasing; irregularities in millimetres (finite,
    at most ``GEOMETRY_MAX_ABS_MM`` in magnitude), vertical positive up, lateral positive
    towards the right rail. Blank lines and lines starting with ``#`` are skipped; errors
    (:class:`ProfileFileError`) name the file, the row (its line number in the file) and
    the rule broken. Returns ``distance_m`` and the ``RAIL_GEOMETRY_KEYS`` arrays in metres,
    and ``format``: ``"rails"`` or ``"profile"``.
    """
    path = Path(path)
    if not path.is_file():
        raise ProfileFileError(f"geometry file not found: {path}")
    lines = [(n, line) for n, line in enumerate(path.read_text().splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise ProfileFileError(f"{path}: empty file (expected the header {GEOMETRY_HEADER!r} "
                               f"or {_PROFILE_HEADER!r} and data rows)")
    row_no, head = lines[0]
    header = [h.strip().lower() for h in next(csv.reader([head]))]
    joined = ",".join(header)
    if joined not in (GEOMETRY_HEADER, _PROFILE_HEADER):
        try:
            [float(h) for h in header]
            what = "a data row: the header line is required"
        except ValueError:
            what = repr(joined)
        raise ProfileFileError(
            f"{path}: row {row_no}: the header must be {GEOMETRY_HEADER!r} or "
            f"{_PROFILE_HEADER!r} (units: distance in metres, irregularities in millimetres; "
            f"vertical positive up, lateral positive towards the right rail), got {what}")
    cols = header
    data = []
    for row_no, line in lines[1:]:
        row = next(csv.reader([line]))
        if len(row) != len(cols):
            raise ProfileFileError(f"{path}: row {row_no} has {len(row)} columns, expected "
                                   f"{len(cols)} ({joined})")
        values = []
        for name, raw in zip(cols, row, strict=True):
            try:
                v = float(raw)
            except ValueError:
                raise ProfileFileError(f"{path}: row {row_no}: {name} = {raw.strip()!r} is "
                                       f"not a number") from None
            if not math.isfinite(v):
                raise ProfileFileError(f"{path}: row {row_no}: {name} = {raw.strip()} is not "
                                       f"finite (NaN and infinity are not allowed)")
            if name != "distance_m" and abs(v) > GEOMETRY_MAX_ABS_MM:
                raise ProfileFileError(
                    f"{path}: row {row_no}: {name} = {v:g} mm exceeds "
                    f"{GEOMETRY_MAX_ABS_MM:g} mm in magnitude: irregularities must be in "
                    f"millimetres (micrometres or absolute levels given?)")
            values.append(v)
        if data and values[0] <= data[-1][0]:
            raise ProfileFileError(
                f"{path}: row {row_no}: distance {values[0]} m is not greater than the "
                f"previous {data[-1][0]} m (distance must increase strictly)")
        data.append(values)
    if len(data) < 2:
        raise ProfileFileError(f"{path}: needs at least two data rows, got {len(data)}")
    arr = np.array(data)
    out = {"distance_m": arr[:, 0], "format": "rails" if joined == GEOMETRY_HEADER
           else "profile"}
    if joined == GEOMETRY_HEADER:
        for k, key in enumerate(RAIL_GEOMETRY_KEYS, start=1):
            out[key] = arr[:, k] * 1e-3
    else:
        z = arr[:, 1] * 1e-3
        out.update(left_vertical_m=z, right_vertical_m=z.copy(),
                   left_lateral_m=np.zeros_like(z), right_lateral_m=np.zeros_like(z))
    return out


def write_geometry_csv(path, distance_m, left_vertical_m, right_vertical_m, left_lateral_m,
                       right_lateral_m) -> None:
    """Write rail geometry (m in, mm out) in the five-column format
    :func:`read_geometry_csv` reads."""
    cols = [np.asarray(a, float) for a in (distance_m, left_vertical_m, right_vertical_m,
                                           left_lateral_m, right_lateral_m)]
    if any(c.ndim != 1 or c.shape != cols[0].shape for c in cols):
        raise ValueError("write_geometry_csv: distance and the four rail arrays must be 1-D "
                         "arrays of equal length")
    with Path(path).open("w", newline="") as fh:
        fh.write(GEOMETRY_HEADER + "\n")
        for x, *rails in zip(cols[0], *(c * 1e3 for c in cols[1:]), strict=True):
            fh.write(f"{x:.6f}," + ",".join(f"{v:.6f}" for v in rails) + "\n")


def _component_on_grid(excitation: ExcitationConfig, component: str, child,
                       grid_x: np.ndarray) -> np.ndarray:
    spec = get_spectrum(excitation.spectrum, component, excitation.spectrum_class,
                        excitation.spectrum_short_wave)
    gen = RandomProfile(spec, seed=child, band_m=excitation.spectrum_band_m,
                        n_harmonics=excitation.spectrum_harmonics,
                        scale=excitation.spectrum_scale)
    x0, x1 = float(grid_x[0]), float(grid_x[-1])
    xr, zr = gen.sample(x0, x1 - x0)
    return np.interp(grid_x, xr, zr)


def random_rail_geometry(excitation: ExcitationConfig, grid_x, seed=0) -> dict:
    """The scenario's random left/right rail geometry on ``grid_x`` (m; not ramped).

    Each component is a :class:`~vtgym.irregularity.RandomProfile` (a function of absolute
    position: chunk-invariant) seeded by the children of ``SeedSequence(seed)`` in the
    fixed order of :func:`random_rail_profile` (vertical, alignment, cross-level, gauge), so
    the vertical component is exactly the vertical model's profile of the same seed.
    Components not in ``excitation.spatial_components`` are zero. The Chinese trunk-line
    spectrum defines the rails directly (children: left and right vertical, left and right
    alignment): ``vertical`` draws both vertical rails, ``alignment`` both lateral ones;
    cross-level and gauge then follow from them (``cross_level``/``gauge`` are ignored).
    """
    grid_x = np.asarray(grid_x, float)
    zero = np.zeros_like(grid_x)
    comps = set(excitation.spatial_components)
    if excitation.spectrum is None:
        return {k: zero.copy() for k in RAIL_GEOMETRY_KEYS}
    if excitation.spectrum == "china_trunk":
        ch = np.random.SeedSequence(seed).spawn(5)
        out = {}
        for key, comp, child, group in (
                ("left_vertical_m", "vertical_left", ch[0], "vertical"),
                ("right_vertical_m", "vertical_right", ch[1], "vertical"),
                ("left_lateral_m", "alignment_left", ch[2], "alignment"),
                ("right_lateral_m", "alignment_right", ch[3], "alignment")):
            out[key] = (_component_on_grid(excitation, comp, child, grid_x)
                        if group in comps else zero.copy())
        return out
    ch = np.random.SeedSequence(seed).spawn(4)
    parts = {name: (_component_on_grid(excitation, name, child, grid_x) if name in comps
                    else zero)
             for name, child in zip(("vertical", "alignment", "cross_level", "gauge"), ch,
                                    strict=True)}
    return compose_rails(parts["vertical"], parts["alignment"], parts["cross_level"],
                         parts["gauge"])


def lateral_defect_offsets(defect: LateralDefectConfig, x) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) lateral rail offsets (m, positive towards the right rail) of one
    lateral defect at positions x (see :class:`~vtgym.config.LateralDefectConfig`)."""
    x = np.asarray(x, float)
    x0 = defect.position_m
    a = defect.amplitude_mm * 1e-3
    if defect.type in ("alignment_cosine", "gauge_cosine"):
        u = (x - x0) / defect.length_m
        y = np.where((u >= 0) & (u <= 1), 0.5 * a * (1 - np.cos(2 * np.pi * u)), 0.0)
    elif defect.type == "alignment_kink":
        y = a * np.clip(1.0 - np.abs(x - x0) / defect.half_length_m, 0.0, None)
    elif defect.type == "alignment_harmonic":
        inside = (x >= x0) & (x <= x0 + defect.length_m)
        y = np.where(inside, a * np.sin(2 * np.pi * (x - x0) / defect.wavelength_m), 0.0)
    else:
        raise ConfigError(f"unknown lateral defect type {defect.type!r}")
    if defect.type == "gauge_cosine":  # y is the gauge change: the rails move apart by it
        return -0.5 * y, 0.5 * y
    rail = defect.rail or "both"
    return (y if rail in ("both", "left") else np.zeros_like(y),
            y if rail in ("both", "right") else np.zeros_like(y))


def _measured_rails(profile) -> tuple[np.ndarray, dict]:
    """(distance, rail arrays) from a (x, z) pair or a geometry dict; validated."""
    if isinstance(profile, dict):
        if "distance_m" not in profile and "x" not in profile:
            raise ConfigError("a measured geometry needs 'distance_m' and the rail arrays "
                              f"{', '.join(RAIL_GEOMETRY_KEYS)}")
        px = np.asarray(profile.get("distance_m", profile.get("x")), float)
        missing = [k for k in ("left_vertical_m", "right_vertical_m") if k not in profile]
        if missing:
            raise ConfigError(f"measured geometry lacks {', '.join(missing)}")
        rails = {k: np.asarray(profile[k], float) if k in profile else np.zeros_like(px)
                 for k in RAIL_GEOMETRY_KEYS}
    else:
        px, pz = (np.asarray(a, float) for a in profile)
        rails = {"left_vertical_m": pz, "right_vertical_m": pz,
                 "left_lateral_m": np.zeros_like(pz), "right_lateral_m": np.zeros_like(pz)}
    if px.ndim != 1 or px.size < 2 or any(r.shape != px.shape for r in rails.values()):
        raise ConfigError("measured geometry: distance and rail arrays must be 1-D arrays of "
                          "equal length >= 2")
    if np.any(np.diff(px) <= 0):
        i = int(np.argmax(np.diff(px) <= 0)) + 1
        raise ConfigError(f"measured geometry: distance must increase strictly (index {i})")
    for k, r in (("distance_m", px), *rails.items()):
        if not np.all(np.isfinite(r)):
            i = int(np.argmax(~np.isfinite(r)))
            raise ConfigError(f"measured geometry: {k} holds NaN or infinity (index {i})")
    return px, rails


def build_rail_geometry(exc_cfg: ExcitationConfig, grid_x, wheel_radius_m: float, seed,
                        random: bool = True, profile=None) -> dict:
    """Left/right rail geometry on ``grid_x`` for the spatial model (m, user convention:
    vertical positive up, lateral positive towards the right rail).

    Sum of: the ramped random geometry (:func:`random_rail_geometry`; ``random=False``
    leaves it out, as the CLI's measured file replaces it), the ramped measured geometry
    (``profile``: a dict like :func:`read_geometry_csv` returns, or a (distance, elevation)
    pair meaning both rails; default ``exc_cfg.profile_file``, read with
    :func:`read_geometry_csv`; zero before its start, and it must reach the end of the grid
    unless ``extend_profile``, as in :func:`build_profile`), the vertical local defects
    (each on ``rail`` both/left/right; wheel flats are wheel-fixed: see
    :func:`wheel_flat_tables`) and the lateral defects (``exc_cfg.lateral_defects``).
    With rail = both and no cross-level, each rail's vertical equals :func:`build_profile`.

    Returns arrays (n_grid,): ``left_vertical_m``, ``right_vertical_m``, ``left_lateral_m``,
    ``right_lateral_m``, and the components they imply: ``vertical_m`` = (z_L + z_R)/2,
    ``cross_level_m`` = z_L - z_R, ``alignment_m`` = (y_L + y_R)/2, ``gauge_m`` = y_R - y_L.
    """
    grid_x = np.asarray(grid_x, float)
    rails = {k: np.zeros_like(grid_x) for k in RAIL_GEOMETRY_KEYS}
    ramp = None
    if random and exc_cfg.spectrum is not None:
        ramp = ramp_in(grid_x, exc_cfg.ramp_length_m)
        live = _ramped(ramp)  # the harmonic sums only where the ramp lets them through
        if live is not None:
            rg = random_rail_geometry(exc_cfg, grid_x[live], seed)
            for k in RAIL_GEOMETRY_KEYS:
                rails[k][live] += rg[k] * ramp[live]
    if profile is None and exc_cfg.profile_file:
        profile = read_geometry_csv(exc_cfg.profile_file)
    if profile is not None:
        px, measured = _measured_rails(profile)
        check_profile_length(exc_cfg, px, grid_x)
        if ramp is None:
            ramp = ramp_in(grid_x, exc_cfg.ramp_length_m)
        for k in RAIL_GEOMETRY_KEYS:
            pz = measured[k]
            rails[k] += np.interp(grid_x, px, pz, left=0.0, right=pz[-1]) * ramp
    for d in exc_cfg.defects:
        if d.type == "wheel_flat":
            continue
        z = defect_elevation(d, grid_x, wheel_radius_m)
        side = d.rail or "both"
        if side in ("both", "left"):
            rails["left_vertical_m"] += z
        if side in ("both", "right"):
            rails["right_vertical_m"] += z
    for d in exc_cfg.lateral_defects:
        dy_left, dy_right = lateral_defect_offsets(d, grid_x)
        rails["left_lateral_m"] += dy_left
        rails["right_lateral_m"] += dy_right
    zl, zr = rails["left_vertical_m"], rails["right_vertical_m"]
    yl, yr = rails["left_lateral_m"], rails["right_lateral_m"]
    return {**rails, "vertical_m": 0.5 * (zl + zr), "cross_level_m": zl - zr,
            "alignment_m": 0.5 * (yl + yr), "gauge_m": yr - yl}
