"""Random profiles: RMS and PSD against the spectrum, seeding, chunking, rails."""

import time

import numpy as np
import pytest
from scipy.signal import welch

import vtgym
from vtgym.excitation import random_rail_profile
from vtgym.irregularity import RandomProfile, random_profile, random_rails
from vtgym.spectra import get_spectrum

CASES = [
    ("fra", 6, "vertical"),
    ("fra", 4, "alignment"),
    ("german_low", None, "vertical"),
    ("german_high", None, "cross_level"),
    ("china_hsr", None, "vertical"),
    ("china_hsr", None, "gauge"),
    ("china_trunk", None, "vertical_right"),
    ("china_trunk", None, "cross_level"),
]


@pytest.mark.parametrize("name,cls,comp", CASES)
def test_sample_rms_and_welch_psd_match_the_spectrum(name, cls, comp):
    spec = get_spectrum(name, comp, cls)
    wl_min, wl_max = spec.band_m
    length = 20 * wl_max
    rms, psds = [], []
    for seed in range(8):
        gen = RandomProfile(spec, seed=seed)
        x, z = gen.sample(0.0, length)
        rms.append(np.sqrt(np.mean(z**2)))
        n, S = welch(z, fs=1 / gen.dx, nperseg=int(4 * wl_max / gen.dx), window="hann")
        psds.append(S)
    # RMS averaged over seeds: sqrt(int G dn) within 4 %
    assert np.mean(rms) == pytest.approx(spec.rms(), rel=0.04)
    # Welch estimate (seed-averaged) overlays the target across the band: in log-spaced
    # bins inside the band (a few Welch resolutions away from its edges) within 15 %
    S = np.mean(psds, axis=0)
    edges = np.geomspace(4 / wl_max, 0.7 / wl_min, 9)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (n >= lo) & (n < hi)
        assert sel.sum() >= 2
        ratio = np.mean(S[sel]) / np.mean(spec.density(n[sel]))
        assert ratio == pytest.approx(1.0, abs=0.15), (lo, hi, ratio)


def test_seeds_reproduce_and_differ():
    a = random_profile("china_hsr", 500.0, seed=11)
    b = random_profile("china_hsr", 500.0, seed=11)
    c = random_profile("china_hsr", 500.0, seed=12)
    assert np.array_equal(a[1], b[1])
    assert np.corrcoef(a[1], c[1])[0, 1] < 0.2


def test_chunked_generation_equals_one_shot():
    gen = RandomProfile(get_spectrum("german_high"), seed=5)
    whole = gen.on_grid(-3000, 60_000)
    pieces = np.concatenate(
        [gen.on_grid(-3000, 777), gen.on_grid(-2223, 30_000), gen.on_grid(27_777, 29_223)]
    )
    assert np.array_equal(whole, pieces)
    # and a window in the middle, asked for on its own
    assert np.array_equal(whole[12_345:12_400], gen.on_grid(-3000 + 12_345, 55))


def test_the_blocked_evaluation_is_the_harmonic_sum():
    """The blocked product (row phasors at each row's centre, advanced by recurrence, times
    within-row phasors; the points either side of the centre from one pair of sums) equals
    the harmonic sum evaluated term by term with numpy's cos, to 1e-13 of the sum of the
    amplitudes, at every position in a row, across row and block boundaries, from windows
    that start and end inside a row, and at negative indices; far out (80 km)
    to the rounding of the phase itself (a few ulp of theta = 2 pi f x, in either form)."""
    gen = RandomProfile(get_spectrum("china_hsr"), seed=11)
    for i0, n in ((-700, 1500), (37, 9), (1_600_000, 1100)):
        j = np.arange(i0, i0 + n)
        theta = 2 * np.pi * gen.freq[None, :] * (j[:, None] * gen.dx) + gen.phase[None, :]
        direct = np.cos(theta) @ gen.amp
        tol = gen.amp.sum() * (1e-13 + 4 * np.finfo(float).eps * np.abs(theta).max())
        assert np.abs(gen.on_grid(i0, n) - direct).max() < tol


def test_a_kilometre_is_cheap_enough_for_every_reset():
    gen = RandomProfile(get_spectrum("china_hsr"), seed=0)
    gen.sample(0.0, 10.0)  # compile
    t0 = time.perf_counter()
    gen.sample(0.0, 1000.0)
    assert time.perf_counter() - t0 < 0.5  # measured ~7 ms; generous for a loaded CI box


def test_rails_from_components_with_independent_phases():
    r = random_rails("china_hsr", 2000.0, seed=4)
    assert np.allclose(r["vertical_left_rail"] - r["vertical_right_rail"], r["cross_level"])
    assert np.allclose(r["lateral_left_rail"] + r["lateral_right_rail"], 2 * r["alignment"])
    assert abs(np.corrcoef(r["vertical"], r["cross_level"])[0, 1]) < 0.2
    # a component does not depend on which others are drawn: the simulator's vertical
    # profile for a seed is random_rails' vertical component for it
    exc = vtgym.load_scenario("default").excitation
    x, z = random_rail_profile(exc, 0.0, 2000.0, seed=4)
    assert np.allclose(np.interp(r["x"], x, z), r["vertical"], atol=1e-12)


def test_every_reset_draws_from_the_seed_in_simulate():
    a = vtgym.simulate("default", duration=0.5, seed=1)
    b = vtgym.simulate("default", duration=0.5, seed=1)
    c = vtgym.simulate("default", duration=0.5, seed=2)
    assert np.array_equal(a.wheel_rail_force, b.wheel_rail_force)
    assert not np.allclose(a.wheel_rail_force, c.wheel_rail_force)
    assert a.metadata["seed"] == 1


@pytest.mark.parametrize("dx", [0.0, -1.0, float("nan"), 5.0])
def test_bad_sample_spacing_is_refused_not_replaced(dx):
    """dx 0 used to fall back to the default silently and dx < 0 to end in numpy's
    "negative dimensions"; a spacing above half the shortest wavelength aliases."""
    with pytest.raises(ValueError, match="dx_m"):
        RandomProfile(get_spectrum("china_hsr"), band_m=(2.0, 200.0), dx_m=dx)


def test_negative_sample_length_is_refused():
    with pytest.raises(ValueError, match="length >= 0"):
        RandomProfile(get_spectrum("china_hsr"), seed=0).sample(0.0, -1.0)
