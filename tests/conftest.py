"""Shared helpers for the physics tests."""

from __future__ import annotations

import numpy as np
import pytest

import vtgym


def random_profile(
    length_m: float,
    rms_m: float,
    seed: int,
    wl_min: float = 1.0,
    wl_max: float = 50.0,
    n: int = 400,
):
    """A smooth random rail profile by harmonic superposition (test input only).

    Amplitude spectrum ~ n^-1.5 between wavelengths wl_min..wl_max, scaled to ``rms_m``.
    Returns (distance_m, elevation_m) sampled every 5 cm.
    """
    rng = np.random.default_rng(seed)
    nu = np.linspace(1 / wl_max, 1 / wl_min, n)
    amp = nu**-1.5
    phase = rng.uniform(0, 2 * np.pi, n)
    x = np.arange(0.0, length_m + 1e-9, 0.05)
    z = (amp[None, :] * np.cos(2 * np.pi * x[:, None] * nu[None, :] + phase[None, :])).sum(1)
    z *= rms_m / np.sqrt(np.mean(z**2))
    return x, z


def boef_deflection(P, x_loads, x, k, EI):
    """Continuously supported (Winkler) beam under point loads P at x_loads (Hetenyi):
    w(x) = sum P beta / (2 k) exp(-beta |x - xl|) (cos + sin)(beta |x - xl|)."""
    beta = (k / (4 * EI)) ** 0.25
    w = np.zeros_like(np.asarray(x, float))
    for p, xl in zip(P, x_loads, strict=True):
        u = beta * np.abs(x - xl)
        w += p * beta / (2 * k) * np.exp(-u) * (np.cos(u) + np.sin(u))
    return w


def model_with_profile(scenario, profile=None, n_envs=1, **kw):
    """A VerticalModel with the scenario's excitation (plus ``profile``) loaded and reset."""
    from vtgym.excitation import build_profile

    m = vtgym.VerticalModel(scenario, n_envs=n_envs, **kw)
    m.set_profiles(
        build_profile(scenario.excitation, m.grid_x, scenario.vehicle.wheel_radius_m, profile)
    )
    m.reset()
    return m


@pytest.fixture(scope="session")
def default_scenario():
    return vtgym.load_scenario("default")


def assert_benchmark_tables_agree(serial, fanned, rel=1e-9):
    """Two benchmark tables (lists of row dicts) hold the same rows: the same keys, equal
    non-float values, floats to ``rel``. (Not bit for bit across processes: one that
    compiled the kernels fresh and one that loaded them from numba's cache differ at
    ~1e-12, fast-math reassociation; see benchmarks/RESULTS.md.)"""
    assert len(serial) == len(fanned)
    for a, b in zip(serial, fanned, strict=True):
        assert a.keys() == b.keys()
        for k, v in a.items():
            if isinstance(v, float):
                assert b[k] == pytest.approx(v, rel=rel, abs=1e-15), (a["controller"], k)
            else:
                assert b[k] == v, (a["controller"], k)
