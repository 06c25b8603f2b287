"""Speed of the spatial model's compiled kernel (not a test: nothing is asserted).

Reports, for the default spatial scenario (``spatial_rigid``: hs_passenger on rigid track at
300 km/h, the Chinese high-speed spectrum's four components) at dt = 1e-4 s:

* first-call compile time in a fresh process (numba cache cold and warm);
* microseconds per physics step and the real-time factor on one core (compile excluded),
  recording every step and not recording;
* the arithmetic one step needs (flops, bytes touched; dominant terms counted by hand:
  the 35 x 35 suspension K and C matvecs, yaw dampers and bump stops, the eight wheel
  contacts with table look-up + Hertz + creepages + creep law, the Zhai update);
* where the time goes: the model's own force routine and its parts (the suspension
  matvecs; the rails under the wheels + the eight contacts) timed in compiled loops over
  states of the run, and one wheel's contact in isolation (``bench_contact.py``'s loop) x 8;
* a batch of runs over all cores (n_envs = 2, 4, 16).

Run: ``python benchmarks/bench_spatial.py [--quick] [--scenario NAME]``.
"""

from __future__ import annotations

import argparse
import inspect
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = "spatial"  # ballasted; --scenario spatial_rigid for the vehicle on rigid track


def _make(scenario: str, n_envs: int = 1, duration_s: float = 2.0):
    """A reset model of ``scenario`` whose excitation grid covers ``duration_s``."""
    import vtgym
    from vtgym.physics import make_model

    sc = vtgym.load_scenario(scenario, duration_s=duration_s + 1.0)
    m = make_model(sc, n_envs=n_envs)
    m.set_excitation(sc, 0)
    m.reset()
    return m


def _compile_times(scenario: str) -> dict:
    """Time the first kernel call in a fresh process, with numba's cache cold and warm
    (model assembly, contact tables and the static solve included)."""
    code = ("import time; t=time.perf_counter(); import vtgym; from vtgym.physics import "
            f"make_model; sc=vtgym.load_scenario({scenario!r}, duration_s=1.0); "
            "m=make_model(sc); m.set_excitation(sc, 0); m.reset(); m.step(10, 1); "
            "print(time.perf_counter()-t)")
    out = {}
    cold_dir = tempfile.mkdtemp(prefix="vtgym_cold_cache_")
    try:
        for label, extra in (("cold", {"NUMBA_CACHE_DIR": cold_dir}), ("warm", {})):
            env = dict(os.environ, **extra)
            if label == "warm":  # make sure the default cache is populated first
                subprocess.run([sys.executable, "-c", code], env=env, capture_output=True)
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                               text=True)
            try:
                out[label] = float(r.stdout.strip().splitlines()[-1])
            except (IndexError, ValueError):
                out[label] = math.nan
                print(f"  (compile timing, {label}: failed: {r.stderr.strip()[-300:]})")
    finally:
        shutil.rmtree(cold_dir, ignore_errors=True)
    return out


# ----------------------------------------------------------------------------- arithmetic
def step_arithmetic(m) -> dict:
    """Flops and bytes of one physics step, dominant terms counted by hand from the
    kernels (``vtgym/physics/spatial/kernels.py``); per term, so the breakdown can be
    printed. On an elastic track: the rail modes, the pads' modal projections and
    scatters, the springs and substructure elements, the rails under the wheels."""
    from vtgym.physics.spatial import kernels as K

    veh, con = m._vehicle, m._contact
    nv = veh.K.shape[0]  # 35 vehicle DOF
    n_yaw = veh.yaw_damper_rows.shape[0]
    n_bump = veh.bump_rows.shape[0]
    n_fields = con.values.shape[-1]
    n_slots = con.values.shape[-2]
    wheels = 8
    terms = {
        # A_i -= sum_j K_ij (X_j + qf_j) + C_ij (V_j + vf_j): 2 adds, 2 mul, 2 add per (i, j)
        "suspension K, C matvecs": (6 * nv * nv, 8 * 2 * nv * nv),
        # yaw dampers: a dot and a scatter per row (V), saturation; bump stops: a dot
        "yaw dampers, bump stops": (4 * n_yaw * nv + 10 * n_yaw + 2 * n_bump * nv,
                                    8 * (n_yaw + n_bump) * nv),
        # frame poses and body loads: 7 bodies, ~6 table interpolations and 2 trig each
        "frames, gravity, curves": (7 * 6 * 8 + 7 * 20, 8 * 7 * 6 * 2),
        # per wheel: bilinear look-up of 2 slots x N_FIELDS at 4 nodes (mul-add + blend),
        # the pose (~6 trig, ~40 flops), Hertz from the coefficient table (~40), creepages
        # (~80), the creep law (SHE ~60 with a sqrt and an atan/exp), force assembly (~40)
        f"{wheels} wheel contacts": (
            wheels * (4 * n_slots * n_fields * 3 + 40 + 40 + 80 + 60 + 40),
            wheels * (8 * 4 * n_slots * n_fields + 8 * 2 * n_fields + 8 * 64)),
        # Zhai's explicit update (X, V from A, Aprev) and the division by the mass
        "Zhai update, masses": (12 * m.n_dof, 8 * 6 * m.n_dof),
    }
    nm = getattr(m, "n_modes", 0)
    if nm:
        tr = m.track
        n_pads, n_springs, n_elem = tr.n_pads, tr.n_springs, len(tr.elem_k)
        # per pad, rail and family: X and V projections (4 flop/mode), the scatter (2);
        # a quarter with the 4-class folded lanes (vtgym.physics.folding; older commits:
        # the dense products)
        fold = getattr(m, "pad_folding", None)
        k = 4 if fold is not None and fold.sign.shape[1] == 4 else 1
        terms["track: pad projections, scatter"] = (n_pads * 6 * nm * 6 // k,
                                                    8 * n_pads * (nm + 12 * nm) // k)
        # the substructure elements: element by element (CSR), or as the diagonals of
        # their assembled matrices (track.element_diagonals: 2 multiply-adds per entry)
        trk = m._track_arrays
        n_diag = getattr(trk, "dia_offset", np.zeros(0)).size
        n_sub = trk.sub_inv_mass.size
        elem = (4 * n_diag * n_sub, 8 * 4 * n_diag * n_sub) if n_diag else (n_elem * 12,
                                                                            8 * n_elem * 8)
        terms["track: springs, elements, modes"] = (
            n_springs * 20 + elem[0] + 6 * nm * 2,
            8 * (n_springs * 8 + 6 * nm * 2) + elem[1])
        # per wheel: the basis by recurrence, 3 families x (X, V) sums, reactions back
        terms["track: rails under the wheels"] = (4 * nm * 10 + 8 * 3 * nm * 6,
                                                  8 * 8 * 3 * nm * 3)
    rec = (2 * 2 * veh.stroke_rows.shape[0] * nv + 150,
           8 * (veh.stroke_rows.shape[0] * nv + K.N_CHANNELS))
    flops = sum(f for f, _ in terms.values())
    nbytes = sum(b for _, b in terms.values())
    return {"terms": terms, "flops": flops, "bytes": nbytes, "record": rec,
            "table_bytes": con.values.nbytes, "n_dof": m.n_dof, "n_vehicle_dof": nv}


# ----------------------------------------------------------------------------- timing
def bench_single(m, duration_s: float) -> dict:
    m.step(100, 1)
    n = int(round(duration_s / m.dt))
    rec = np.zeros((1, n, m.channels.size))
    best = {}
    for dec, label in ((1, "recording every step"), (0, "no recording")):
        times = []
        for _ in range(5):  # the best of five: a shared machine is noisy
            m.reset()
            t0 = time.perf_counter()
            m.step(n, dec, rec if dec else None)
            times.append(time.perf_counter() - t0)
        best[label] = min(times) / n
    return best


def bench_batch(scenario: str, n_envs: int, duration_s: float) -> float:
    m = _make(scenario, n_envs=n_envs, duration_s=duration_s)
    m.step(100, 0)
    n = int(round(duration_s / m.dt))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        m.step(n, 0)
        times.append(time.perf_counter() - t0)
    return min(times) / (n * n_envs)


def _states(m, k: int, every: int) -> tuple[np.ndarray, np.ndarray]:
    """``k`` (X, V) states of the run, ``every`` steps apart."""
    SX, SV = np.empty((k, m.n_dof)), np.empty((k, m.n_dof))
    for j in range(k):
        m.step(every, 0)
        SX[j], SV[j] = m.X[0], m.V[0]
    return SX, SV


def _kernel_args(m) -> dict:
    """The arguments the model passes to its compiled force routine, by parameter name
    (captured from one ``m.accelerations`` call), so the parts can be called alike."""
    from vtgym.physics.spatial import kernels as K

    orig = K.accelerations
    captured = {}

    def spy(*args):
        captured["args"] = args
        return orig(*args)

    K.accelerations = spy
    try:
        m.accelerations(m.X[0].copy(), m.V[0].copy(), float(m.x_lead[0]))
    finally:
        K.accelerations = orig
    names = list(inspect.signature(orig.py_func).parameters)
    args = dict(zip(names, captured["args"], strict=True))
    args["pose"] = np.zeros((K.N_BODIES, 3))  # tangent track: the frames coincide
    args["pose_rate"] = np.zeros((K.N_BODIES, 3))
    args["x_centre"] = float(args["x_lead"] - args["veh"].body_x[K.WHEELSET1])
    args["frame_step_m"] = float(args["speed"] * m.dt)  # the integrator's (advance_run)
    args["qf"] = np.zeros(K.N_VEHICLE_DOF)  # the suspension's scratch vectors
    args["vf"] = np.zeros(K.N_VEHICLE_DOF)
    args["relax_dt"] = 0.0  # the creep laws' steady forces, as accelerations() asks
    return args


def _parts_loop():
    from numba import njit

    @njit(cache=False)
    def loop(reps, SX, SV, X, V, f, args, g, gargs):
        """Cycle through the states: copy one into X, V (the arrays the argument tuples
        hold), call ``g`` (e.g. the rails under the wheels; may be a no-op), then ``f``,
        each with its own argument tuple."""
        k = SX.shape[0]
        for r in range(reps):
            s = r % k
            for i in range(SX.shape[1]):
                X[i] = SX[s, i]
                V[i] = SV[s, i]
            g(*gargs)
            f(*args)
        return X[0]

    @njit(cache=False)
    def noop():
        return 0

    return loop, noop


def time_parts(m, reps: int, rounds: int = 7) -> dict:
    """s per call of the force routine and of its parts over states of the run, and per
    physics step (no recording), measured round-robin (each round times every part once;
    the best round per part is kept), so that a busy machine skews them alike."""
    from vtgym.physics.spatial import kernels as K

    loop, noop = _parts_loop()
    args = _kernel_args(m)
    X, V = args["X"], args["V"]
    SX, SV = _states(m, 32, 97)

    def tup(fn):
        names = list(inspect.signature(fn.py_func).parameters)
        return tuple(args[n] for n in names) if all(n in args for n in names) else None

    rails = getattr(K, "_rails_under_wheels", None) or K._rigid_rails
    parts = {"copy states (overhead)": (noop, (), noop, ()),
             "force routine (accelerations)": (K.accelerations, tup(K.accelerations), noop, ()),
             "suspension K, C matvecs": (K._suspension, tup(K._suspension), noop, ()),
             "frame poses": (K.frame_pose, tup(K.frame_pose), noop, ()),
             "yaw dampers, bump stops, actuators": (K._nonlinear_elements,
                                                    tup(K._nonlinear_elements), noop, ()),
             "gravity and curve loads": (K._body_loads, tup(K._body_loads), noop, ()),
             "rails under the wheels": (rails, tup(rails), noop, ()),
             "rails + 8 wheel contacts": (K._wheel_contacts, tup(K._wheel_contacts), rails,
                                          tup(rails))}
    if hasattr(K, "_track_forces"):
        parts["track: modes, fasteners, substructure"] = (K._track_forces, tup(K._track_forces),
                                                          noop, ())
    # a part whose arguments the force routine's call does not hold by name (the track
    # routine takes the compiled bundle, which Python cannot build): left out, said so
    left_out = [k for k, (f, fa, g, ga) in parts.items() if fa is None or ga is None]
    for k in left_out:
        print(f"  (breakdown: {k} not timed alone: its arguments are a compiled bundle)")
        del parts[k]
    for f, fa, g, ga in parts.values():
        loop(10, SX, SV, X, V, f, fa, g, ga)  # compile
    best = dict.fromkeys([*parts, "step"], math.inf)
    n_step = min(reps, int(0.5 / m.dt))
    for _ in range(rounds):
        for name, (f, fa, g, ga) in parts.items():
            t0 = time.perf_counter()
            loop(reps, SX, SV, X, V, f, fa, g, ga)
            best[name] = min(best[name], (time.perf_counter() - t0) / reps)
        m.reset()
        t0 = time.perf_counter()
        m.step(n_step, 0)
        best["step"] = min(best["step"], (time.perf_counter() - t0) / n_step)
    base = best.pop("copy states (overhead)")
    return {k: (v if k == "step" else max(v - base, 0.0)) for k, v in best.items()}


def one_contact_isolated(m) -> float | None:
    """s per wheel of ``bench_contact.py``'s loop (table look-up, Hertz, creepages and the
    scenario's creep law, one main contact), on the model's own tables."""
    sys.path.insert(0, HERE)
    try:
        import bench_contact as bc
    except ImportError:
        return None
    finally:
        sys.path.pop(0)
    from vtgym.contact import geometry as G

    con = m._contact
    r0 = con.r0
    zc = -r0 + float(con.values[con.values.shape[0] // 2, con.values.shape[1] // 2, G.MAIN,
                                G.F_GAP]) + 1e-4
    V = float(m.speed[0])
    args = (con.y0, con.dy, con.phi0, con.dphi, con.values, r0, con.y_ref, con.hertz_table,
            zc, V, V / r0, con.law, max(con.n_strips, 2), max(con.n_cells, 2),
            con.plane_modulus, con.shear_modulus, con.poisson, con.friction)
    bc._loop(10, *args)
    n = 200_000
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        bc._loop(n, *args)
        best = min(best, time.perf_counter() - t0)
    return best / n


# ----------------------------------------------------------------------------- main
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, no cold compile")
    ap.add_argument("--scenario", default=SCENARIO)
    args = ap.parse_args()
    import numba

    dur = 0.5 if args.quick else 2.0
    if not args.quick:
        ct = _compile_times(args.scenario)
        print(f"compile: first call in a fresh process {ct['cold']:.2f} s (cold numba cache), "
              f"{ct['warm']:.2f} s (warm cache; model assembly, contact tables and the static "
              f"solve included)")
    m = _make(args.scenario, duration_s=dur)
    md = m.describe()
    sc = m.scenario
    print(f"scenario {args.scenario}: {sc.vehicle.name} on {md.get('track')} track at "
          f"{sc.speed_kmh:g} km/h, spectrum {sc.excitation.spectrum} "
          f"({', '.join(sc.excitation.spatial_components)}); {m.n_dof} DOF, wheel "
          f"{md.get('wheel')} on rail {md.get('rail')}, creep law {md.get('creep_law')}, "
          f"dt = {m.dt:g} s")
    single = bench_single(m, dur)
    ar = step_arithmetic(m)
    for label, t in single.items():
        print(f"  one core, {label:22s}: {t * 1e6:6.2f} us/step, real-time factor "
              f"{m.dt / t:6.1f}x, {ar['flops'] / t / 1e9:5.2f} GFLOP/s, "
              f"{ar['bytes'] / t / 1e9:5.1f} GB/s touched")
    print(f"  arithmetic per step (by hand): {ar['flops'] / 1e3:.1f} kflop, "
          f"{ar['bytes'] / 1e3:.1f} kB touched"
          + (f" (vehicle and contacts only; {m.n_dof - ar['n_vehicle_dof']} track DOF not "
             f"counted)" if m.n_dof > ar["n_vehicle_dof"] else "")
          + f"; recording a row adds {ar['record'][0] / 1e3:.1f} kflop, "
            f"{ar['record'][1] / 1e3:.1f} kB")
    for name, (f, b) in ar["terms"].items():
        print(f"    {name:26s} {f:7d} flop {100 * f / ar['flops']:4.0f} %  {b / 1e3:6.1f} kB")
    print(f"  the contact table is {ar['table_bytes'] / 1e6:.1f} MB (L2-resident at best; "
          f"each wheel reads 4 nodes x 2 slots, {8 * 4 * 2 * m._contact.values.shape[-1]} B)")

    t_step = single["no recording"]
    try:
        parts = time_parts(m, 5_000 if args.quick else 20_000)
    except Exception as exc:  # the kernels' internals changed: report, do not fail
        parts = None
        print(f"  (breakdown unavailable: {type(exc).__name__}: {exc})")
    t_one = one_contact_isolated(m)
    if parts is not None:
        t_step = parts["step"]  # measured in the same rounds as the parts
        t_acc = parts["force routine (accelerations)"]
        t_con = parts["rails + 8 wheel contacts"] - parts["rails under the wheels"]
        t_rails = parts["rails under the wheels"]
        t_susp = parts["suspension K, C matvecs"]
        t_frames = parts["frame poses"]
        t_nl = parts["yaw dampers, bump stops, actuators"]
        t_body = parts["gravity and curve loads"]
        t_rest = max(t_acc - t_con - t_rails - t_susp - t_frames - t_nl - t_body, 0.0)
        t_upd = max(t_step - t_acc, 0.0)
        print(f"  where the time goes, per step of {t_step * 1e6:.2f} us (compiled loops over "
              f"32 states of the run, timed round-robin with the step):")
        for name, t in (("8 wheel contacts", t_con), ("suspension K, C matvecs", t_susp),
                        ("rails under the wheels", t_rails), ("frame poses", t_frames),
                        ("yaw dampers, bump stops, actuators", t_nl),
                        ("gravity and curve loads", t_body),
                        ("rest of the force routine (by difference)", t_rest),
                        ("Zhai update, loop, bookkeeping", t_upd)):
            print(f"    {name:52s} {t * 1e9:7.0f} ns  {100 * t / t_step:4.0f} %")
        if t_one is not None:
            print(f"  one wheel's contact in isolation (bench_contact.py loop, main contact, "
                  f"same tables and creep law): {t_one * 1e9:.0f} ns; x 8 = "
                  f"{8 * t_one * 1e9:.0f} ns = {100 * 8 * t_one / t_step:.0f} % of the step")
        print(f"where the time goes: the 8 wheel contacts take {100 * t_con / t_step:.0f} % "
              f"of a {t_step * 1e6:.2f} us step ({t_con / 8 * 1e9:.0f} ns per wheel: table "
              f"look-up, Hertz, creepages, {md.get('creep_law')} creep law), the 35x35 K and "
              f"C matvecs {100 * t_susp / t_step:.0f} %, the rest "
              f"{100 * (t_step - t_con - t_susp) / t_step:.0f} %")

    cores = numba.config.NUMBA_NUM_THREADS
    base = t_step
    # the batches first: the threading layer is chosen at the first parallel launch
    times = {n: bench_batch(args.scenario, n, dur / max(1, n // max(cores, 1)))
             for n in (1, 2, 4, 16)}
    print(f"batch over {cores} threads ({threading_layer()} layer; the parallel kernel "
          f"runs from n_envs >= {max(2, cores)}):")
    for n_envs, t in times.items():
        print(f"  n_envs = {n_envs:3d}: {t * 1e6:6.2f} us per env-step, "
              f"{m.dt / t:7.1f}x real time summed over runs, throughput {base / t:4.2f}x "
              f"one env's")


def threading_layer() -> str:
    """numba's threading layer, or why there is none (no parallel kernel ran: one thread)."""
    import numba

    try:
        return numba.threading_layer()
    except ValueError:
        return "no"


if __name__ == "__main__":
    main()
