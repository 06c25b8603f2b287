"""``vtgym contact``: contact geometry table, equivalent conicity and (optionally) loaded
contact of a wheelset on two rails.

``add_arguments(parser)`` adds the options to an ``argparse.ArgumentParser``;
``run(args)`` executes them and returns 0, or 2 with a message on stderr that names the
offending option. Columns of the CSV (one row per shift; units in the names):

``y_mm`` shift (+ towards the right rail, looking in the running direction), ``yaw_mrad``,
``roll_rad`` (+ lowers the right wheel), ``rise_mm`` (wheelset centre above the centred
wheelset's), ``r_left_mm``, ``r_right_mm``, ``delta_r_mm`` (r_right - r_left),
``contact_angle_left_rad``, ``contact_angle_right_rad`` (+ towards the flange),
``rail_contact_y_left_mm``, ``rail_contact_y_right_mm`` (on each rail's own profile from
its centre line, + field side), ``wheel_contact_y_left_mm``, ``wheel_contact_y_right_mm``
(on the wheel profile from the taping line, + field side), ``contact_track_y_left_mm``,
``contact_track_y_right_mm`` (track frame, + right), ``contact_lead_left_mm``,
``contact_lead_right_mm`` (ahead of the wheel's centre), ``n_contacts_left``,
``n_contacts_right`` (points within 0.01 mm of touching), ``second_gap_left_mm``,
``second_gap_right_mm`` (gap at the other contact candidate; empty if none).
With ``--load-N`` (vertical load per wheel), for each wheel's most loaded point:
``normal_force_<side>_N`` (all its points), ``normal_force_2_<side>_N`` (the second point),
``a_<side>_mm`` (rolling direction), ``b_<side>_mm``, ``p0_<side>_MPa``,
``creep_long_<side>``, ``creep_lat_<side>``, ``spin_<side>_1pm``, ``Fx_<side>_N``,
``Fy_<side>_N`` (contact plane, towards track +y), ``Mz_<side>_Nm`` (forces on the wheel).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
from pathlib import Path

import numpy as np

from ..config import ConfigError

__all__ = ["add_arguments", "run"]

# the options' own ranges (the units their names give), checked before any geometry
OPTION_RANGES = {"--gauge-mm": (500.0, 2200.0), "--gauge-depth-mm": (0.0, 30.0),
             "--back-to-back-mm": (500.0, 2000.0), "--radius-mm": (150.0, 800.0),
             "--amplitude-mm": (0.1, 15.0), "--yaw-mrad-per-mm": (-20.0, 20.0),
             "--load-N": (1.0, 1e6), "--speed-m-s": (0.01, 200.0), "--friction": (0.01, 2.0),
             "--shear-modulus-gpa": (1.0, 1000.0), "--poisson": (0.0, 0.5)}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    # let "--shift-mm -10:10:0.5" read as a value, like a negative number
    if hasattr(parser, "_negative_number_matcher"):
        parser._negative_number_matcher = re.compile(
            r"^-\d+$|^-\d*\.\d+$|^-\d*\.?\d*(e-?\d+)?:[-\d.:e]*$")
    g = parser.add_argument_group("wheelset and track")
    g.add_argument("--wheel", default="LMA",
                   help="wheel preset (LMA, LMB/S1002CN, XP55, S1002) or profile file "
                        "(.prw SIMPACK, else 'lateral vertical' mm) [LMA]")
    g.add_argument("--rail", default="60N",
                   help="rail preset (60N/CHN60, UIC60/60E1) or profile file (.prr SIMPACK,"
                        " else 'lateral vertical' mm) [60N]")
    g.add_argument("--inclination", default="1/40",
                   help="rail inclination: 1/40, 1/20, none [1/40]")
    g.add_argument("--gauge-mm", type=float, default=1435.0, help="track gauge [1435]")
    g.add_argument("--gauge-depth-mm", type=float, default=None,
                   help="depth below the rail top at which the gauge is measured "
                        "[16 for Chinese rails (60N), else 14]")
    g.add_argument("--back-to-back-mm", type=float, default=None,
                   help="flange back-to-back distance [1353 for LMA/LMB/XP55, else 1360]")
    g.add_argument("--radius-mm", type=float, default=None,
                   help="nominal rolling radius [430 for LMA/LMB/XP55, else 460]")
    s = parser.add_argument_group("sweep")
    s.add_argument("--shift-mm", default="-10:10:0.5", metavar="START:STOP:STEP",
                   help="lateral shifts of the wheelset [-10:10:0.5]")
    s.add_argument("--yaw-mrad-per-mm", type=float, default=0.0, metavar="K",
                   help="yaw angle K * shift (mrad; A-2.2 uses 2.4) [0]")
    s.add_argument("--amplitude-mm", type=float, default=3.0,
                   help="amplitude for the equivalent conicity [3]")
    s.add_argument("--conicity-method", choices=("harmonic", "integration"),
                   default="harmonic", help="EN 15302 method [harmonic]")
    ld = parser.add_argument_group("loaded contact (optional)")
    ld.add_argument("--load-N", type=float, default=None,
                    help="vertical load per wheel: adds forces, ellipses and creep")
    ld.add_argument("--speed-m-s", type=float, default=2.0, help="rolling speed [2]")
    ld.add_argument("--friction", type=float, default=0.3, help="friction coefficient [0.3]")
    ld.add_argument("--law", default="fastsim",
                    choices=("fastsim", "she", "linear", "polach"),
                    help="creep law [fastsim]")
    ld.add_argument("--shear-modulus-gpa", type=float, default=82.0, help="[82]")
    ld.add_argument("--poisson", type=float, default=0.28, help="[0.28]")
    o = parser.add_argument_group("output")
    o.add_argument("--out", default=None, help="CSV file (one row per shift)")
    o.add_argument("--plot", default=None, help="PNG: delta r, contact angles, contact points")


def _fail(option: str, message: str) -> int:
    print(f"vtgym contact: error: {option}: {message}", file=sys.stderr)
    return 2


GAUGE_DEFAULT_MM = 1435.0
# gauge minus back-to-back of a new wheelset on standard gauge (1435 - 1353 mm, LMA; 75 mm
# for S1002 at 1360): where the search for the gauges a back-to-back allows (or the
# reverse) starts
NOMINAL_GAUGE_MINUS_BACK_TO_BACK_MM = 82.0


def _check_output(option: str, path: str, plot: bool = False) -> None:
    """An output file checked before the work (the sweep can take seconds): not a folder,
    in a folder that exists and is writable; a plot's suffix one matplotlib writes."""
    p = Path(path).expanduser()
    if p.is_dir() or not p.name:
        raise ValueError(f"{path} is a folder; give a file name in it")
    folder = p.parent
    if not folder.is_dir():
        raise ValueError(f"folder {str(folder)!r} does not exist (create it first)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"folder {str(folder)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{path} exists and is not writable")
    if plot and p.suffix:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        if p.suffix[1:].lower() not in kinds:
            raise ValueError(f"matplotlib cannot write {p.suffix!r} files; use one of "
                             f"{', '.join('.' + k for k in sorted(kinds))}")


def _feasible_range(build, start: float, lo: float, hi: float, tol: float = 0.5):
    """(a, b): the values v in [lo, hi] around ``start`` for which ``build(v)`` raises no
    ConfigError, each end found by bisection to ``tol``; None where ``start`` fails too."""
    def ok(v):
        try:
            build(v)
        except ConfigError:
            return False
        return True

    if not ok(start):
        return None
    ends = []
    for bad in (lo, hi):
        good = start
        if ok(bad):
            ends.append(bad)
            continue
        while abs(bad - good) > tol:
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if ok(mid) else (good, mid)
        ends.append(good)
    return tuple(ends)


def _pair_error(args, wheel, rail, incl, msg: str):
    """The option to blame for a gauge / back-to-back pair the wheelset cannot sit on (the
    centred wheel off its rail, or on its flanges), with the range it allows given the
    other: the one the user set (both where both were), searched around the nominal
    clearance between them."""
    from .geometry import make_wheelset

    mm = 1e-3
    given_gauge = args.gauge_mm != GAUGE_DEFAULT_MM
    given_b2b = args.back_to_back_mm is not None

    def build(gauge_mm, b2b_mm):
        return make_wheelset(
            wheel, rail, inclination=math.tan(incl), track_gauge_m=gauge_mm * mm,
            back_to_back_m=None if b2b_mm is None else b2b_mm * mm,
            nominal_radius_m=None if args.radius_mm is None else args.radius_mm * mm,
            gauge_depth_m=None if args.gauge_depth_mm is None else args.gauge_depth_mm * mm)

    if given_b2b and not given_gauge:  # the back-to-back distance, at the gauge given
        option, value = "--back-to-back-mm", args.back_to_back_mm
        span = _feasible_range(lambda v: build(args.gauge_mm, v),
                               args.gauge_mm - NOMINAL_GAUGE_MINUS_BACK_TO_BACK_MM,
                               *OPTION_RANGES[option])
        other = f"gauge {args.gauge_mm:g} mm"
        also = ""
    else:  # the gauge, at the back-to-back distance given or the wheel's default
        option, value = "--gauge-mm", args.gauge_mm
        start = (args.back_to_back_mm + NOMINAL_GAUGE_MINUS_BACK_TO_BACK_MM if given_b2b
                 else GAUGE_DEFAULT_MM)
        span = _feasible_range(lambda v: build(v, args.back_to_back_mm), start,
                               *OPTION_RANGES[option])
        if given_b2b:
            other = f"back-to-back {args.back_to_back_mm:g} mm"
            also = " (or change --back-to-back-mm)"
        else:
            other = "the default back-to-back" + (
                f" {build(start, None).back_to_back_m / mm:g} mm" if span else "")
            also = ""
    if span is None:
        hint = f"no {option} near the nominal clearance fits {other} either"
    else:
        # whole mm inside the ends found (each end a value that was built)
        hint = (f"with {other}, {wheel.name} on {rail.name} sits on its treads for {option} "
                f"{math.ceil(span[0]):.0f} to {math.floor(span[1]):.0f} mm{also}")
    return option, f"{value:g} mm: {msg}; {hint}"


def _shifts(text: str):
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ValueError("use START:STOP:STEP in mm, e.g. -10:10:0.5")
    a, b, step = (float(p) for p in parts)
    if not (math.isfinite(a) and math.isfinite(b) and step > 0 and b >= a):
        raise ValueError("need STOP >= START and STEP > 0")
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    if n > 20001:
        raise ValueError(f"{n} shifts; at most 20001")
    if max(abs(a), abs(b)) > 30:
        raise ValueError("shifts beyond +-30 mm leave the rail head")
    return a + step * np.arange(n)


def run(args) -> int:
    from .conicity import equivalent_conicity, klingel_wavelength
    from .geometry import make_wheelset, parse_inclination
    from .hertz import Material
    from .loaded import load_wheelset

    try:
        shifts = _shifts(args.shift_mm)
    except ValueError as exc:
        return _fail("--shift-mm", str(exc))
    try:
        incl = parse_inclination(args.inclination)
    except ConfigError as exc:
        return _fail("--inclination", str(exc))
    mm = 1e-3
    checks = ["--gauge-mm", "--gauge-depth-mm", "--back-to-back-mm", "--radius-mm",
              "--amplitude-mm", "--yaw-mrad-per-mm"]
    if args.load_N is not None:
        checks += ["--load-N", "--speed-m-s", "--friction", "--shear-modulus-gpa", "--poisson"]
    for opt in checks:
        val = getattr(args, opt[2:].replace("-", "_"))
        lo, hi = OPTION_RANGES[opt]
        if val is not None and not (math.isfinite(val) and lo <= val <= hi):
            return _fail(opt, f"{val:g} is outside {lo:g} to {hi:g}")
    for opt, path in (("--out", args.out), ("--plot", args.plot)):
        try:  # before the work, which prints its results first
            if path:
                _check_output(opt, path, plot=opt == "--plot")
        except ValueError as exc:
            return _fail(opt, f"{path}: {exc}")
    try:
        from .profiles import load_rail, load_wheel

        wheel = load_wheel(args.wheel)
    except ConfigError as exc:
        return _fail("--wheel", str(exc))
    try:
        rail = load_rail(args.rail)
    except ConfigError as exc:
        return _fail("--rail", str(exc))
    try:
        setup = make_wheelset(
            wheel, rail, inclination=math.tan(incl), track_gauge_m=args.gauge_mm * mm,
            back_to_back_m=None if args.back_to_back_mm is None else args.back_to_back_mm * mm,
            nominal_radius_m=None if args.radius_mm is None else args.radius_mm * mm,
            gauge_depth_m=None if args.gauge_depth_mm is None else args.gauge_depth_mm * mm)
    except ConfigError as exc:
        msg = str(exc)
        if "gauge_depth" in msg:
            return _fail("--gauge-depth-mm", msg)
        if "nominal_radius" in msg:
            return _fail("--radius-mm", msg)
        # the gauge and the back-to-back distance together: blame the one set, with the
        # range that the other allows
        return _fail(*_pair_error(args, wheel, rail, incl, msg))
    material = Material(args.shear_modulus_gpa * 1e9, args.poisson)
    k = args.yaw_mrad_per_mm  # mrad per mm = rad per m
    rows, states = [], []
    for y in shifts:
        try:
            st = setup.solve(y * mm, k * y * mm)
        except ConfigError as exc:
            return _fail("--shift-mm", str(exc))
        states.append(st)
        row = _geometry_row(st)
        if args.load_N is not None:
            try:
                loaded = load_wheelset(setup, st, args.load_N, speed_m_s=args.speed_m_s,
                                       mu=args.friction, law=args.law, material=material)
            except ConfigError as exc:
                return _fail("--load-N", str(exc))
            row.update(_load_columns(loaded))
        rows.append(row)
    # equivalent conicity on its own fine grid (independent of the sweep's range/step)
    amp = args.amplitude_mm * mm
    try:
        half = amp * (2.2 if args.conicity_method == "integration" else 1.0) + 5e-4
        yc = np.arange(-half, half + 1e-12, 1e-4)
        dr = np.array([setup.solve(float(v)).delta_r_m for v in yc])
        con = equivalent_conicity(yc, dr, amp, args.conicity_method)
    except ConfigError as exc:
        return _fail("--amplitude-mm", str(exc))
    centred = setup.solve(0.0)
    e = 0.5 * (centred.main("right").y_m - centred.main("left").y_m)
    print(f"pair                {wheel.name} on {rail.name}, inclination "
          f"{f'1:{round(1 / math.tan(incl)):g}' if incl else 'none'}, gauge {args.gauge_mm:g} mm"
          f" at {setup.gauge_depth_m * 1e3:g} mm, back-to-back {setup.back_to_back_m * 1e3:g}"
          f" mm, r0 {setup.nominal_radius_m * 1e3:g} mm")
    if con > 0:
        lam = klingel_wavelength(con, setup.nominal_radius_m, e)
        print(f"equivalent conicity {con:.4f} (EN 15302 {args.conicity_method}, "
              f"{args.amplitude_mm:g} mm); e = {e * 1e3:.1f} mm; Klingel wavelength "
              f"{lam:.2f} m")
    else:
        print(f"equivalent conicity {con:.4f} (EN 15302 {args.conicity_method}, "
              f"{args.amplitude_mm:g} mm): not positive, no kinematic oscillation")
    onset = _flange_onset(shifts, rows)
    print(f"flange contact      {onset}")
    if args.out:
        try:
            _write_csv(args.out, rows)
        except OSError as exc:
            return _fail("--out", f"cannot write {args.out}: {exc.strerror or exc}")
        print(f"table               {args.out} ({len(rows)} rows)")
    if args.plot:
        try:
            _plot(args.plot, setup, shifts, rows, states)
        except OSError as exc:
            return _fail("--plot", f"cannot write {args.plot}: {exc.strerror or exc}")
        print(f"plot                {args.plot}")
    return 0


def _geometry_row(st) -> dict:
    mm = 1e3
    row = {"y_mm": st.y_m * mm, "yaw_mrad": st.yaw_rad * 1e3, "roll_rad": st.roll_rad,
           "rise_mm": st.rise_m * mm}
    main = {s: st.main(s) for s in ("left", "right")}
    row["r_left_mm"] = main["left"].rolling_radius_m * mm
    row["r_right_mm"] = main["right"].rolling_radius_m * mm
    row["delta_r_mm"] = row["r_right_mm"] - row["r_left_mm"]
    for s in ("left", "right"):
        row[f"contact_angle_{s}_rad"] = main[s].contact_angle_rad
    for s in ("left", "right"):
        row[f"rail_contact_y_{s}_mm"] = main[s].rail_lateral_m * mm
    for s in ("left", "right"):
        row[f"wheel_contact_y_{s}_mm"] = main[s].wheel_lateral_m * mm
    for s in ("left", "right"):
        row[f"contact_track_y_{s}_mm"] = main[s].y_m * mm
    for s in ("left", "right"):
        row[f"contact_lead_{s}_mm"] = main[s].lead_m * mm
    for s in ("left", "right"):
        row[f"n_contacts_{s}"] = st.n_contacts(s)
    for s in ("left", "right"):
        others = [p for p in getattr(st, s) if p is not main[s]]
        row[f"second_gap_{s}_mm"] = others[0].gap_m * mm if others else float("nan")
    return row


def _load_columns(loaded) -> dict:
    row = {}
    for s in ("left", "right"):
        pts = sorted(loaded[s], key=lambda c: -c.normal_force_N)
        row[f"normal_force_{s}_N"] = sum(c.normal_force_N for c in pts)
        row[f"normal_force_2_{s}_N"] = pts[1].normal_force_N if len(pts) > 1 else 0.0
        c = pts[0]
        row.update({f"a_{s}_mm": c.a_m * 1e3, f"b_{s}_mm": c.b_m * 1e3,
                    f"p0_{s}_MPa": c.max_pressure_pa / 1e6, f"creep_long_{s}": c.creepage_long,
                    f"creep_lat_{s}": c.creepage_lat, f"spin_{s}_1pm": c.spin_1pm,
                    f"Fx_{s}_N": c.Fx_N, f"Fy_{s}_N": c.Fy_N, f"Mz_{s}_Nm": c.Mz_Nm})
    return row


def _flange_onset(shifts, rows) -> str:
    parts = []
    for side, sgn in (("right", 1), ("left", -1)):
        ys = [r["y_mm"] for r in rows
              if sgn * r["y_mm"] >= 0 and r[f"contact_angle_{side}_rad"] > 0.6]
        if ys:
            y = min(ys) if sgn > 0 else max(ys)
            parts.append(f"{side} wheel from y = {y:+g} mm (contact angle > 0.6 rad)")
        else:
            parts.append(f"{side} wheel: none in the sweep")
    return "; ".join(parts)


def _write_csv(path, rows):
    cols = list(rows[0].keys())
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if isinstance(r[c], float) and math.isnan(r[c]) else
                        (f"{r[c]:.9g}" if isinstance(r[c], float) else r[c]) for c in cols])


def _plot(path, setup, shifts, rows, states):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    y = np.array([r["y_mm"] for r in rows])
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(y, [r["delta_r_mm"] for r in rows], "k.-", ms=3)
    ax[0, 0].set(xlabel="wheelset shift y (mm)", ylabel="r_right - r_left (mm)",
                 title="rolling radius difference")
    ax[0, 1].plot(y, [r["contact_angle_left_rad"] for r in rows], "b.-", ms=3, label="left")
    ax[0, 1].plot(y, [r["contact_angle_right_rad"] for r in rows], "r.-", ms=3,
                  label="right")
    ax[0, 1].set(xlabel="wheelset shift y (mm)", ylabel="contact angle (rad)",
                 title="contact angles (+ towards the flange)")
    ax[0, 1].legend()
    rail, wheel = setup.rail, setup.wheel
    for a, side in ((ax[1, 0], "left"), (ax[1, 1], "right")):
        if not rail.knife_edge:
            a.plot(rail.lateral_m * 1e3, -rail.depth_m * 1e3, "k-", lw=1, label="rail")
        q = [p.rail_lateral_m * 1e3 for st in states for p in getattr(st, side) if p.in_contact]
        s = [p.wheel_lateral_m * 1e3 for st in states for p in getattr(st, side) if p.in_contact]
        c = [st.y_m * 1e3 for st in states for p in getattr(st, side) if p.in_contact]
        depth = np.interp(q, rail.lateral_m * 1e3, rail.depth_m * 1e3) if not rail.knife_edge \
            else np.zeros(len(q))
        sc = a.scatter(q, -depth, c=c, cmap="coolwarm", s=12, zorder=3)
        # wheel profile drawn above the rail, shifted to the centred position
        off = (setup.wheel_reference_y_m - setup.rail_reference[0]) * 1e3
        a.plot(wheel.lateral_m * 1e3 + off, wheel.rise_m * -1e3 + 12, "g-", lw=1,
               label="wheel (+12 mm)")
        ws = np.interp(s, wheel.lateral_m * 1e3, wheel.rise_m * 1e3)
        a.scatter(np.array(s) + off, -ws + 12, c=c, cmap="coolwarm", s=12, zorder=3)
        a.set(xlabel=f"lateral on the {side} rail (mm, + field side)", ylabel="height (mm)",
              title=f"{side}: contact points (colour: shift y, mm)")
        a.set_aspect("equal", adjustable="datalim")
        a.legend(loc="lower left", fontsize=8)
        fig.colorbar(sc, ax=a, shrink=0.7)
    fig.suptitle(f"{wheel.name} on {rail.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
