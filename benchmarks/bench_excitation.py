"""Cost of drawing a new random irregularity (what an RL reset pays) and of the rest of
a run's set-up. Run: ``python benchmarks/bench_excitation.py``."""

from __future__ import annotations

import time

import vtgym
from vtgym.irregularity import RandomProfile
from vtgym.simulation import configure_excitation
from vtgym.spectra import get_spectrum


def best_of(fn, n=5):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    t0 = time.perf_counter()
    RandomProfile(get_spectrum("china_hsr"), seed=0).sample(0.0, 1.0)
    print(f"first call (compile or cache load): {time.perf_counter() - t0:.2f} s")
    for name, cls in (("china_hsr", None), ("german_low", None), ("fra", 5)):
        spec = get_spectrum(name, "vertical", cls)
        for length in (1000.0, 10000.0):
            gen = RandomProfile(spec, seed=1)
            t = best_of(lambda gen=gen, length=length: gen.sample(0.0, length), 3)
            n = int(length / gen.dx)
            print(f"{name:10s} {length / 1e3:4.0f} km ({n} points at {gen.dx * 100:.1f} cm, "
                  f"{gen.amp.size} harmonics): {t * 1e3:7.1f} ms, "
                  f"{n * gen.amp.size / t / 1e9:.2f} G terms/s (a term: one harmonic at "
                  f"one point: 1 multiply-add in the centred rows, 2 in the complex product "
                  f"of 93aa610, 4 in the recurrence before)")
    sc = vtgym.load_scenario("default", duration_s=10.0)
    m = vtgym.VerticalModel(sc)
    seed = iter(range(10**6))
    t_exc = best_of(lambda: configure_excitation(m, sc, next(seed)))
    t_reset = best_of(lambda: m.reset())
    print(f"default scenario, 10 s episode ({m.grid_x.size} grid points): new profile + "
          f"defect tables {t_exc * 1e3:.1f} ms; reset to the moving steady state "
          f"(static solve, pre-roll of {sc.numerics.preroll_s} s) {t_reset * 1e3:.1f} ms")
    # a study builds a model per run: the first in a process pays for its tables (and the
    # kernels' cache load), the later ones what the process has not kept
    for name in ("default", "spatial"):
        scn = vtgym.load_scenario(name)
        t0 = time.perf_counter()
        vtgym.make_model(scn, n_envs=1)
        t_first = time.perf_counter() - t0
        t_next = best_of(lambda scn=scn: vtgym.make_model(scn, n_envs=1), n=3)
        first = ("" if name == "default"  # (its first was built above)
                 else f"; the first in the process {t_first:.2f} s")
        print(f"{name} scenario's model built again in the process: {t_next * 1e3:.1f} ms"
              f"{first}")


if __name__ == "__main__":
    main()
