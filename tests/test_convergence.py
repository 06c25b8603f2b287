"""Mode count, tracking window and the sleeper-passing response."""

import numpy as np
import pytest
from conftest import random_profile
from scipy.signal import welch

import vtgym

SPEED = 300.0
LS = 0.6


def _perfect_track_force(duration=0.25, **over):
    r = vtgym.simulate(
        "default",
        duration=duration,
        speed_kmh=SPEED,
        record_hz="physics",
        overrides={"excitation.spectrum": None, "excitation.defects": [], **over},
    )
    sel = r.t > 0.05
    return r.t[sel], r.wheel_rail_force[sel, 0]


def _amplitude_at(t, y, f):
    y = y - y.mean()
    return 2 * np.abs(np.mean(y * np.exp(-2j * np.pi * f * t)))


@pytest.fixture(scope="module")
def sleeper_passing_reference():
    """Converged sleeper-passing amplitude: modes down to 0.2 m half-wavelength, dt = 2e-5."""
    t, P = _perfect_track_force(
        **{"numerics.rail_shortest_half_wavelength_m": 0.2, "numerics.dt_s": 2e-5}
    )
    return _amplitude_at(t, P, SPEED / 3.6 / LS)


def test_sleeper_passing_needs_the_short_modes_or_the_static_correction(sleeper_passing_reference):
    """The truncated modal rail is too stiff between sleepers: at the default mode count
    (shortest half-wavelength = one sleeper spacing) it keeps ~1 % of the sleeper-passing
    force, and at the spec's rule L/(2 ls) none. The residual-flexibility correction puts it
    back within 10 % at both mode counts, at the time step the book uses."""
    f_sp = SPEED / 3.6 / LS
    ref = sleeper_passing_reference
    assert 200.0 < ref < 600.0  # N at 300 km/h: about 0.7 % of the static load
    for h in (0.6, 1.2):
        t, P = _perfect_track_force(**{"numerics.rail_shortest_half_wavelength_m": h})
        assert _amplitude_at(t, P, f_sp) == pytest.approx(ref, rel=0.10), h
        t, P = _perfect_track_force(
            **{
                "numerics.rail_shortest_half_wavelength_m": h,
                "numerics.rail_static_correction": False,
            }
        )
        assert _amplitude_at(t, P, f_sp) < 0.05 * ref, h


def test_sleeper_passing_peak_in_the_force_spectrum():
    t, P = _perfect_track_force(duration=1.0)
    f, S = welch(P - P.mean(), fs=1 / (t[1] - t[0]), nperseg=4096)
    band = (f > 20) & (f < 1000)
    f_peak = f[band][np.argmax(S[band])]
    assert f_peak == pytest.approx(SPEED / 3.6 / LS, abs=2 * (f[1] - f[0]))  # 138.9 Hz


@pytest.fixture(scope="module")
def rough_profile():
    return random_profile(200.0, rms_m=0.5e-3, seed=3, wl_min=1.0, wl_max=40.0)


def _rough_run(profile, duration=0.6, track="ballasted", **over):
    r = vtgym.simulate(
        "default",
        duration=duration,
        speed_kmh=SPEED,
        profile=profile,
        record_hz="physics",
        overrides={"excitation.spectrum": None, "excitation.defects": [], "track": track, **over},
    )
    return r


def test_mode_count_convergence_on_a_rough_track(rough_profile):
    """Wheel-rail force and car-body acceleration under a random profile converge with the
    mode count; the default is within 2 % (force, of its dynamic range) of a model with
    three times the modes at a step small enough for them."""
    ref = _rough_run(
        rough_profile, **{"numerics.rail_shortest_half_wavelength_m": 0.2, "numerics.dt_s": 2e-5}
    )
    P_ref = ref.wheel_rail_force[4::5]  # same sample times as the 1e-4 runs
    errors = {}
    for h in (1.2, 0.6):
        r = _rough_run(rough_profile, **{"numerics.rail_shortest_half_wavelength_m": h})
        n = min(len(r.t), len(P_ref))
        errors[h] = np.max(np.abs(r.wheel_rail_force[:n] - P_ref[:n])) / np.ptp(P_ref)
        acc_err = np.max(np.abs(r.carbody_acc[:n] - ref.carbody_acc[4::5][:n]))
        assert acc_err < 0.01 * np.ptp(ref.carbody_acc)
    assert errors[0.6] < errors[1.2]
    assert errors[0.6] < 0.02, errors


@pytest.mark.parametrize("track", ["ballasted", "slab"])
def test_ring_window_matches_a_long_fixed_track(rough_profile, track):
    """The ring (cost independent of distance) against a simply supported track long enough
    for the whole run: wheel-rail forces within 2 % of their dynamic range at the default
    clearance (20 m; measured: ballasted 0.53 % (1.9 % at 10 m, 0.23 % at 60 m), slab
    0.18 %), converging as the ring grows."""
    fixed = _rough_run(rough_profile, track=track, **{"numerics.track_window": "fixed"})
    assert fixed.metadata["model"]["track_length_m"] > 120.0
    P_fixed = fixed.wheel_rail_force
    dyn = np.ptp(P_fixed)
    err = {}
    for clearance in (10.0, 20.0, 60.0):
        ring = _rough_run(rough_profile, track=track, **{"numerics.window_clearance_m": clearance})
        err[clearance] = np.max(np.abs(ring.wheel_rail_force - P_fixed)) / dyn
        acc_err = np.max(np.abs(ring.carbody_acc - fixed.carbody_acc))
        if clearance >= 20.0:
            assert acc_err < 0.01 * np.ptp(fixed.carbody_acc), clearance
    assert err[20.0] < 0.02, err  # the default
    assert err[60.0] < err[10.0], err
    # the support-passing line is in both
    spacing = {"ballasted": 0.6, "slab": 0.645}[track]
    f_sp = SPEED / 3.6 / spacing
    a_fixed = _amplitude_at(fixed.t, P_fixed[:, 0], f_sp)
    a_ring = _amplitude_at(ring.t, ring.wheel_rail_force[:, 0], f_sp)
    assert a_fixed > 100.0
    assert a_ring == pytest.approx(a_fixed, rel=0.1)
