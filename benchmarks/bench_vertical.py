"""Speed of the vertical model's compiled kernel.

Reports, for the default scenario at dt = 1e-4 s: first-call compile time (cold cache and
warm cache), microseconds per physics step and real-time factor on one core, the
arithmetic one step needs (flops, bytes touched) and the rate achieved; and a batch of
runs over all cores. Run: ``python benchmarks/bench_vertical.py [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def _compile_times() -> dict:
    """Time the first kernel call in a fresh process, with numba's cache cold and warm."""
    code = ("import time, vtgym; t=time.perf_counter(); sc=vtgym.load_scenario('default');"
            "m=vtgym.VerticalModel(sc); m.reset(); m.step(10, 1); "
            "print(time.perf_counter()-t)")
    out = {}
    env = dict(os.environ)
    for label, extra in (("cold", {"NUMBA_CACHE_DIR": os.path.join(HERE, ".cold_cache_" +
                                                                 str(os.getpid()))}),
                         ("warm", {})):
        e = dict(env, **extra)
        if label == "warm":  # make sure the default cache is populated first
            subprocess.run([sys.executable, "-c", code], env=e, capture_output=True)
        r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True)
        out[label] = float(r.stdout.strip().splitlines()[-1])
        if label == "cold":
            import shutil
            shutil.rmtree(extra["NUMBA_CACHE_DIR"], ignore_errors=True)
    return out


def step_arithmetic(model) -> tuple[float, float]:
    """Flops and bytes one physics step needs (dominant terms, counted by hand)."""
    tr = model.track
    nm, npd = tr.n_modes, tr.n_pads
    nnz = 3 * len(tr.elem_k)
    coef = len(tr.pad_sub_coef)
    # the folded products (vtgym.physics.folding) cost a quarter when the kernel uses the
    # 4-class lanes (older commits: no folding, the dense products)
    fold = getattr(model, "pad_folding", None)
    lanes = fold is not None and fold.sign.shape[1] == 4
    trk = model._track_arrays
    # alike, intact pads fold k q + c q' (one class sum, not two: 4 flops per pad and mode
    # instead of 6); the substructure as diagonals of its assembled matrices (2 FMAs each)
    uniform = getattr(trk, "pad_uniform", np.zeros(0)).size > 0
    per_entry = 4 if uniform else 6
    pad_flops = npd * nm * per_entry // 4 if lanes else npd * nm * 6
    n_diag = getattr(trk, "dia_offset", np.zeros(0)).size
    n_sub = trk.sub_inv_mass.size
    sub_flops = 4 * n_diag * n_sub if n_diag else nnz * 2
    sub_bytes = 8 * 4 * n_diag * n_sub if n_diag else 8 * 3 * nnz
    flops = (
        pad_flops               # pads: the rail's motion at them, their forces back (axpy)
        + coef * 8              # pad <-> substructure gathers/scatters
        + sub_flops             # substructure stiffness and damping
        + 4 * nm * 10           # wheels: mode shapes by recurrence, rail deflection, projection
        + model.n_dof * 12      # Zhai update (X, V) and the division by the mass
        + 200                   # vehicle elements, Hertz with residual flexibility
    )
    bytes_touched = (8 * ((npd * nm) // (4 if lanes else 1) + 6 * model.n_dof + 4 * nm)
                     + sub_bytes)
    return flops, bytes_touched


def machine_capability() -> dict:
    """What one core can do: dense dgemm (BLAS, one thread), the pad loop's own shape in
    isolation (two dot products and an axpy per row of an in-cache matrix), and streaming
    memory bandwidth."""
    code = ("import numpy as np, time; n=1024; a=np.random.rand(n,n); b=np.random.rand(n,n);"
            "a@b; t=time.perf_counter(); [a@b for _ in range(5)];"
            "print(5*2*n**3/(time.perf_counter()-t)/1e9)")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    gemm = float(r.stdout.strip())
    from numba import njit

    @njit(fastmath={"reassoc", "contract", "nsz", "arcp"})
    def pad_loop(phi, q, qd, out, reps):
        for _ in range(reps):
            for p in range(phi.shape[0]):
                a = 0.0
                b = 0.0
                for k in range(phi.shape[1]):
                    a += phi[p, k] * q[k]
                    b += phi[p, k] * qd[k]
                f = 1e-3 * a + 1e-6 * b
                for k in range(phi.shape[1]):
                    out[k] -= f * phi[p, k]

    phi = np.random.rand(68, 69)
    q, qd, out = np.random.rand(69), np.random.rand(69), np.zeros(69)
    pad_loop(phi, q, qd, out, 1)
    reps = 20000
    t0 = time.perf_counter()
    pad_loop(phi, q, qd, out, reps)
    loop = reps * phi.size * 6 / (time.perf_counter() - t0) / 1e9
    big = np.random.rand(32 * 1024 * 1024 // 8 * 8)
    dst = np.empty_like(big)
    np.copyto(dst, big)
    t0 = time.perf_counter()
    for _ in range(5):
        np.copyto(dst, big)
    bw = 5 * 2 * big.nbytes / (time.perf_counter() - t0) / 1e9
    return {"dgemm_gflops": gemm, "pad_loop_gflops": loop, "stream_gb_s": bw}


def bench_single(duration_s: float) -> dict:
    import vtgym

    sc = vtgym.load_scenario("default")
    m = vtgym.VerticalModel(sc)
    m.reset()
    m.step(100, 1)
    n = int(duration_s / m.dt)
    rec = np.zeros((1, n, m.last.shape[1]))
    best = {}
    for dec, label in ((1, "recording every step"), (0, "no recording")):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            m.step(n, dec, rec if dec else None)
            times.append(time.perf_counter() - t0)
        best[label] = min(times) / n
    flops, nbytes = step_arithmetic(m)
    return {"model": m.describe(), "per_step_s": best, "flops": flops, "bytes": nbytes}


def bench_batch(n_envs: int, duration_s: float) -> float:
    import vtgym

    sc = vtgym.load_scenario("default")
    m = vtgym.VerticalModel(sc, n_envs=n_envs)
    m.reset()
    m.step(100, 0)
    n = int(duration_s / m.dt)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        m.step(n, 0)
        times.append(time.perf_counter() - t0)
    return min(times) / (n * n_envs)


SIMULATE_RECORDINGS = {
    # the scenario's own rate (its numerics.record_hz: 2 kHz; before that commit, every
    # step), every physics step, and 2 kHz asked for
    "at the scenario's default rate": None,
    "recording every physics step": 10000.0,
    "record_hz 2000": 2000.0,
}


def bench_simulate(duration_s: float = 10.0, repeats: int = 3) -> dict:
    """``vtgym.simulate`` of the default scenario end to end: the stepping rate its wall-time
    line reports, and the whole call plus ``metrics()`` (model, profile, statics, indices),
    at each of :data:`SIMULATE_RECORDINGS`; best of ``repeats``."""
    import vtgym

    vtgym.simulate("default", duration=0.2)  # compile / load
    out = {}
    for label, hz in SIMULATE_RECORDINGS.items():
        stepping, whole = 0.0, 0.0
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = vtgym.simulate("default", duration=duration_s, seed=1, record_hz=hz)
            r.metrics()
            whole = max(whole, duration_s / (time.perf_counter() - t0))
            stepping = max(stepping, r.metadata["real_time_factor"])
        out[label] = (stepping, whole, r.metadata["sample_rate_hz"])
    return out


def bench_cli(repeats: int = 3) -> tuple[float, float]:
    """``vtgym simulate --quiet`` on the embedded default scenario (10 s): the command's
    own work in this process (parsing, the run, its summary and indices printed) as a
    real-time factor, best of ``repeats``; and a fresh process's wall time (interpreter,
    imports and numba's cache load included: the warm "compile" time on top)."""
    import contextlib
    import io

    from vtgym.cli import main as cli_main

    duration = 10.0
    best = 0.0
    for _ in range(repeats + 1):  # the first loads the kernels
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            cli_main(["simulate", "--quiet"])
        best = max(best, duration / (time.perf_counter() - t0))
    t0 = time.perf_counter()
    code = "import sys; from vtgym.cli import main; sys.exit(main(['simulate', '--quiet']))"
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    return best, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--simulate-only", action="store_true",
                    help="only the vtgym.simulate end-to-end figures")
    args = ap.parse_args()
    import numba

    sim = bench_simulate(repeats=2 if args.quick else 3)
    for what, (stepping, whole, rate) in sim.items():
        print(f"vtgym.simulate, default scenario, 10 s, {what} ({rate:g} Hz): stepping "
              f"{stepping:.1f}x real time (its wall-time line); the whole call + metrics() "
              f"{whole:.1f}x")
    cli_rtf, cli_wall = bench_cli(repeats=2 if args.quick else 3)
    print(f"vtgym simulate --quiet (default scenario, 10 s): the command {cli_rtf:.1f}x real "
          f"time; a fresh process {cli_wall:.2f} s wall (with interpreter, imports and the "
          f"kernels' cache load)")
    if args.simulate_only:
        return

    dur = 0.5 if args.quick else 2.0
    ct = _compile_times()
    print(f"compile: first call in a fresh process {ct['cold']:.2f} s (cold numba cache), "
          f"{ct['warm']:.2f} s (warm cache; model assembly and static solve included)")
    single = bench_single(dur)
    md = single["model"]
    print(f"default scenario: {md['n_dof']} DOF ({md['n_rail_modes']} rail modes, "
          f"{md['n_supports']} supports, {md['n_substructure_dof']} substructure DOF), "
          f"ring {md['track_length_m']:.1f} m, dt = {md['dt_s']:g} s")
    for label, t in single["per_step_s"].items():
        print(f"  one core, {label:22s}: {t * 1e6:6.2f} us/step, real-time factor "
              f"{md['dt_s'] / t:6.1f}x, {single['flops'] / t / 1e9:5.2f} GFLOP/s, "
              f"{single['bytes'] / t / 1e9:5.1f} GB/s touched")
    print(f"  arithmetic per step: {single['flops'] / 1e3:.1f} kflop, "
          f"{single['bytes'] / 1e3:.1f} kB touched (the pad-mode matrix, "
          f"{md['n_supports'] * md['n_rail_modes'] * 8 / 1e3:.0f} kB, fits in a 48 kB L1)")
    cap = machine_capability()
    t_best = min(single["per_step_s"].values())
    print(f"machine, one core: dgemm {cap['dgemm_gflops']:.1f} GFLOP/s; the pad loop's "
          f"shape alone (68x69, in L1) {cap['pad_loop_gflops']:.1f} GFLOP/s; streaming "
          f"memory {cap['stream_gb_s']:.1f} GB/s")
    print(f"  the step reaches {single['flops'] / t_best / 1e9 / cap['dgemm_gflops']:.0%} of "
          f"dgemm and {single['flops'] / t_best / 1e9 / cap['pad_loop_gflops']:.0%} of its own "
          f"loop shape; it is compute/latency-bound in L1/L2, not memory-bound")
    cores = numba.config.NUMBA_NUM_THREADS
    base = min(single["per_step_s"]["no recording"], bench_batch(1, dur))
    # the batches first: the threading layer is chosen at the first parallel launch
    times = {n: bench_batch(n, dur / max(1, n // cores))
             for n in sorted({1, cores, 2 * cores, 8 * cores})}
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel ran (one thread)
        layer = "no"
    print(f"batch over {cores} threads ({layer} layer):")
    for n_envs, t in times.items():
        print(f"  n_envs = {n_envs:3d}: {t * 1e6:6.2f} us per env-step, "
              f"{n_envs * 1e-4 / (t * n_envs):7.1f}x real time summed over runs, "
              f"throughput {base / t:4.2f}x one env's")


if __name__ == "__main__":
    main()
