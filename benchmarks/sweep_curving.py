"""Steady curving in flange contact (issue 33): a sweep of radius, cant, speed, track and
creep law on the spatial model without irregularity, each case judged by

* it runs to its end (no ``SimulationDivergedError``);
* step-rate chatter in the wheel loads (physics rate, over the last ``steady_s`` of the
  circle): the RMS of their second difference / 4 (a Nyquist-rate oscillation's
  amplitude) against their standard deviation there, ``d2/std`` (criterion: below 2 %).
  The plain step-to-step RMS (first difference), ``d1/std``, is reported beside it but is
  no measure of chatter: any smooth content at f gives 2 pi f dt of its amplitude, and
  the sleeper passing (V / 0.6 m, ~100 Hz) alone gives 6-7 % at dt = 1e-4 s, the more so
  where the std is a few hundred N (no irregularity);
* the quasi-static balance: the sum of the axles' lateral forces on the rails against
  -M a_u (a_u = v^2 kappa cos(theta) - g sin(theta) on the circle), relative error
  (criterion 1 %; the car body's slow sway needs the default 6 s window: over 2 s the
  same runs read up to -1.6 %, on rigid track too);
* with ``--dt-check``: the same case at dt / 2: the wheels' mean loads and lateral forces
  (quasi-static, criterion 1 % of the largest mean) and their standard deviations
  (dynamic, 5 %).

    python benchmarks/sweep_curving.py                      # the default grid
    python benchmarks/sweep_curving.py --quick              # the issue's 250 km/h case
    python benchmarks/sweep_curving.py --radius 2000 --cant 100 --speed 250 \\
        --track ballasted slab rigid --law she linear fastsim polach --dt-check
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

import vtgym
from vtgym import load_scenario
from vtgym.curves import cant_angle_at, curvature_at, track_plane_lateral_acceleration

G = 9.81


def speed_for(radius_m: float, cant_mm: float, a_u: float) -> float:
    """km/h at which a_u (small-angle) is reached on R with the cant."""
    return 3.6 * math.sqrt(max(radius_m * (a_u + G * cant_mm / 1500.0), 1.0))


def run_case(radius_m, cant_mm, speed_kmh, track, law, dt=None, steady_s=6.0,
             transition_m=100.0):
    """One curving run; returns a dict of the criteria's figures (or the error)."""
    v = speed_kmh / 3.6
    # run to steady_s + 1.5 s into the circle (the vehicle's length past its start)
    circle_s = steady_s + 1.5
    start_m = 20.0
    duration = (start_m + transition_m) / v + circle_s
    over = {"model": "spatial", "track": track, "excitation.spectrum": None,
            "excitation.defects": [], "speed_kmh": speed_kmh, "contact.creep_law": law,
            "curve.radius_m": radius_m, "curve.cant_mm": cant_mm, "curve.start_m": start_m,
            "curve.transition_in_m": transition_m,
            "curve.circular_m": v * circle_s + 100.0,
            "curve.transition_out_m": transition_m}
    if dt is not None:
        over["numerics.dt_s"] = dt
    cfg = load_scenario("curve").replace(**over)
    out = {"R": radius_m, "cant": cant_mm, "V": speed_kmh, "track": track, "law": law,
           "dt": cfg.numerics.dt_s}
    c = cfg.curve
    x_end = c.start_m + c.transition_in_m
    out["a_u"] = float(track_plane_lateral_acceleration(
        v, float(curvature_at(c, np.array([x_end + 1.0]))[0]),
        float(cant_angle_at(c, np.array([x_end + 1.0]))[0])))
    t0 = time.perf_counter()
    try:
        r = vtgym.simulate(cfg, duration=duration, seed=1, record_hz="physics")
    except vtgym.SimulationDivergedError as e:
        out["error"] = str(e)
        return out
    except vtgym.ConfigError as e:  # refused before the run (a step it would ring at)
        out["refused"] = str(e)
        return out
    out["wall_s"] = time.perf_counter() - t0
    t = r.t
    sel = t > t[-1] - steady_s
    P = r.wheel_rail_force[sel].reshape(sel.sum(), -1)
    Q = r.lateral_wheel_rail_force[sel].reshape(sel.sum(), -1)
    std = P.std(axis=0)
    d1 = np.sqrt(np.mean(np.diff(P, axis=0) ** 2, axis=0))
    d2 = np.sqrt(np.mean(np.diff(P, 2, axis=0) ** 2, axis=0)) / 4.0
    out["P_std_kN"] = float(std.max() / 1e3)
    out["d1/std"] = float(np.max(d1 / np.maximum(std, 1.0)))
    out["d2/std"] = float(np.max(d2 / np.maximum(std, 1.0)))
    vc = cfg.vehicle
    mass = vc.carbody_mass_kg + 2 * vc.bogie_mass_kg + 4 * vc.wheelset_mass_kg
    H = r.axle_lateral_force[sel].sum(axis=1)
    expected = -mass * out["a_u"]
    out["balance_err"] = float((H.mean() - expected) / max(abs(expected), 1e3))
    out["P_mean"] = P.mean(axis=0)
    out["Q_mean"] = Q.mean(axis=0)
    out["P_sd"] = std
    out["Q_sd"] = Q.std(axis=0)
    out["Q/P_max"] = float(np.max(np.abs(Q) / np.maximum(np.abs(P), 1.0)))
    out["y_ws_mm"] = float(np.max(np.abs(r.wheelset_lateral_disp[sel])) * 1e3)
    return out


def compare_dt(a, b):
    """(quasi-static, dynamic) relative differences between runs at dt and dt/2."""
    scale = max(np.abs(a["P_mean"]).max(), 1.0)
    qs = max(np.abs(a["P_mean"] - b["P_mean"]).max(), np.abs(a["Q_mean"] - b["Q_mean"]).max())
    sd_scale = max(np.abs(a["P_sd"]).max(), np.abs(a["Q_sd"]).max(), 1.0)
    dyn = max(np.abs(a["P_sd"] - b["P_sd"]).max(), np.abs(a["Q_sd"] - b["Q_sd"]).max())
    return qs / scale, dyn / sd_scale


def line(o):
    head = (f"R {o['R']:6.0f}  h {o['cant']:4.0f}  V {o['V']:5.1f}  a_u {o['a_u']:+5.2f}  "
            f"{o['track']:9s} {o['law']:8s} dt {o['dt']:.1e}")
    if "error" in o:
        return head + "  DIVERGED: " + o["error"]
    if "refused" in o:
        return head + "  REFUSED: " + o["refused"]
    return (head + f"  ok  d1/std {100 * o['d1/std']:6.2f} %  d2/std {100 * o['d2/std']:5.2f} %"
            f"  P std {o['P_std_kN']:5.2f} kN  balance {100 * o['balance_err']:+6.2f} %"
            f"  Q/P {o['Q/P_max']:.2f}  |y| {o['y_ws_mm']:4.1f} mm  ({o['wall_s']:.0f} s)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--radius", type=float, nargs="+", default=[2000.0, 4000.0])
    ap.add_argument("--cant", type=float, nargs="+", default=[100.0])
    ap.add_argument("--a-u", type=float, nargs="+", default=None,
                    help="unbalanced accelerations (m/s^2) to reach; instead of --speed")
    ap.add_argument("--speed", type=float, nargs="+", default=None)
    ap.add_argument("--track", nargs="+", default=["ballasted", "slab", "rigid"])
    ap.add_argument("--law", nargs="+", default=["she"])
    ap.add_argument("--dt-check", action="store_true")
    ap.add_argument("--dt", type=float, default=None, help="numerics.dt_s (default the preset's)")
    ap.add_argument("--steady", type=float, default=6.0,
                    help="the window at the circle's end the criteria use (s)")
    ap.add_argument("--quick", action="store_true", help="the issue's case only")
    a = ap.parse_args(argv)
    if a.quick:
        a.radius, a.cant, a.speed = [2000.0], [100.0], [250.0]
    if a.speed is None and a.a_u is None:
        a.a_u = [1.0, 2.0]
    n_bad = n_refused = 0
    for R in a.radius:
        for h in a.cant:
            speeds = a.speed or [speed_for(R, h, au) for au in a.a_u]
            for V in speeds:
                for tr in a.track:
                    for law in a.law:
                        o = run_case(R, h, V, tr, law, dt=a.dt, steady_s=a.steady)
                        print(line(o), flush=True)
                        if "refused" in o:
                            n_refused += 1
                            continue
                        bad = ("error" in o or o["d2/std"] > 0.02
                               or abs(o["balance_err"]) > 0.01)
                        if a.dt_check and "error" not in o:
                            o2 = run_case(R, h, V, tr, law, dt=o["dt"] / 2, steady_s=a.steady)
                            if "error" in o2:
                                print("    dt/2: DIVERGED: " + o2["error"], flush=True)
                                bad = True
                            else:
                                qs, dyn = compare_dt(o, o2)
                                print(f"    dt/2: quasi-static {100 * qs:.3f} %  dynamic "
                                      f"{100 * dyn:.2f} %  (d1/std {100 * o2['d1/std']:.2f} %,"
                                      f" balance {100 * o2['balance_err']:+.2f} %)", flush=True)
                                bad |= qs > 0.01 or dyn > 0.05 or o2["d2/std"] > 0.02
                        n_bad += bool(bad)
    print(f"{n_bad} case(s) outside the criteria" + (f", {n_refused} refused before the run"
                                                       if n_refused else ""))
    return 1 if n_bad else 0


if __name__ == "__main__":
    sys.exit(main())
