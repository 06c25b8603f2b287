"""Ride and safety indices against formulas and hand-built signals."""

import numpy as np
import pytest

import vtgym
from vtgym import metrics as M
from vtgym.cli import main

FS = 1000.0


def _sine(A, f, seconds=60.0, fs=FS):
    t = np.arange(0, seconds, 1 / fs)
    return A * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize("f", [1.0, 4.0, 10.0])
@pytest.mark.parametrize("direction", ["vertical", "lateral"])
def test_sperling_of_a_sinusoid_is_the_harmonic_formula(f, direction):
    """Spectral summation: within 3 % (a Hann window spreads a line over three bins, which
    Sperling's 10th-power sum reads as +2.3 %); continuous weighting: within 2 %."""
    A = 0.3
    ref = M.sperling_harmonic(A, f, direction)
    assert M.sperling(_sine(A, f), FS, direction) == pytest.approx(ref, rel=0.03)
    assert M.sperling(_sine(A, f), FS, direction, method="continuous") == pytest.approx(
        ref, rel=0.02
    )


def test_harmonic_formula_values():
    # GB/T 5599 form: W = 3.57 (A^3 F / f)^0.1, the same as 0.896 (a^3 F / f)^0.1 in cm/s^2
    assert M.sperling_harmonic(0.3, 4.0) == pytest.approx(
        0.896 * ((30.0) ** 3 * 0.325 * 16 / 4.0) ** 0.1, rel=2e-3
    )
    assert M.sperling_weight(10.0) == pytest.approx(4.0)
    assert M.sperling_weight(30.0, "lateral") == 1.0


def test_spectral_and_continuous_sperling_on_broadband_input():
    """Band-limited random acceleration: the two forms agree within 15 %. They are
    different functionals (a sum of line amplitudes cubed vs a power integral): with 5 s
    windows the spectral sum reads about 10 % low on white noise; on a narrow band they
    coincide."""
    rng = np.random.default_rng(0)
    x = rng.standard_normal(int(120 * FS)) * 0.1
    w_s = M.sperling(x, FS, statistic="mean")
    w_c = M.sperling(x, FS, method="continuous", statistic="mean")
    assert w_s == pytest.approx(w_c, rel=0.15)


@pytest.mark.parametrize("weighting", ["Wk", "Wd", "Wb"])
@pytest.mark.parametrize("f", [0.8, 2.0, 6.3, 16.0])
def test_weighted_rms_of_a_sinusoid(weighting, f):
    A = 0.5
    x = _sine(A, f, seconds=40.0)
    aw = M.weighted(x, FS, weighting)[int(20 * FS) :]  # after the filter's transient
    expected = np.abs(M.weighting_response(weighting, f)) * A / np.sqrt(2)
    assert np.sqrt(np.mean(aw**2)) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("fs", [500.0, 1000.0, 10000.0])
def test_digital_filters_follow_the_analogue_weighting(fs):
    """Within 3 % up to fs/10 (bilinear with pre-warped corners; at 500 Hz the 100 Hz
    low-pass corner, 0.4 of Nyquist, still reads 6 % low)."""
    f = np.geomspace(0.3, min(80.0, 0.1 * fs), 40)
    for w in ("Wk", "Wd", "Wb"):
        dig = np.abs(M.weighting_response(w, f, fs=fs))
        ana = np.abs(M.weighting_response(w, f))
        assert np.allclose(dig, ana, rtol=0.03, atol=2e-3), w


def test_streaming_filter_equals_the_offline_one():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((5000, 3))
    off = M.weighted(x, FS, "Wb")
    st = M.StreamingWeighting("Wb", FS, n_channels=3)
    pieces, i = [], 0
    for n in (1, 7, 500, 1, 2491, 1000, 1000):  # blocks of every size, single samples too
        pieces.append(st.process(x[i : i + n]))
        i += n
    assert np.allclose(np.vstack(pieces), off, atol=1e-12)
    st.reset()
    per_sample = np.array([st.step(x[k]) for k in range(300)])
    assert np.allclose(per_sample, off[:300], atol=1e-12)


def test_wheel_load_reduction_definition():
    P0 = np.array([50e3, 50e3])
    force = np.array([[50e3, 50e3], [20e3, 45e3], [80e3, 60e3], [50e3, 10e3]])
    assert np.allclose(M.wheel_load_reduction(force, P0), [0.6, 0.8])
    # not |P_L - P_R| / mean (which would give 1.4 / 1.14 here)
    assert M.wheel_load_reduction(force[:, 0], 50e3)[0] == pytest.approx(0.6)


def test_other_safety_indices_on_hand_built_signals():
    Q = np.array([[10e3], [30e3], [-45e3]])
    P = np.array([[60e3], [60e3], [50e3]])
    assert M.derailment_coefficient(Q, P)[0] == pytest.approx(0.9)
    assert M.wheelset_lateral_force(np.array([[20e3], [5e3]]), np.array([[-5e3], [8e3]]))[
        0
    ] == pytest.approx(25e3)
    assert M.overturning_coefficient(np.array([[70e3]]), np.array([[30e3]]))[0] == pytest.approx(
        0.4
    )


def test_carbody_statistic_in_2m_windows():
    """A 2 m/s^2, 5 Hz sinusoid at 30 m/s: every 2 m window (1/15 s, a third of a period)
    holds a peak between |a| at its ends and 2 m/s^2; the 99.85 % percentile is ~2."""
    fs = 2000.0
    t = np.arange(0, 20, 1 / fs)
    st = M.carbody_acceleration_statistic(2.0 * np.sin(2 * np.pi * 5 * t), fs, 30.0 * t)
    assert st["n_windows"] == 299
    assert st["percentile"] == pytest.approx(2.0, rel=0.02)
    assert st["peak"] == pytest.approx(2.0, rel=0.02)


def test_metrics_limits_and_utilisation():
    m = M.Metric("wheel_load_reduction", 0.52, "-", 0.65)
    assert m.utilisation == pytest.approx(0.8) and m.passed
    assert not M.Metric("x", 3.0, "-", 2.5).passed
    assert M.LIMITS["wheel_rail_force_max"][0] == 170e3
    assert M.LIMITS["sperling_vertical"][0] == 2.5


def test_result_metrics_and_report(tmp_path):
    r = vtgym.simulate("default", duration=6.0, record_hz="physics")
    ms = r.metrics()
    for name in (
        "sperling_vertical",
        "weighted_rms_Wb",
        "carbody_acc_9985",
        "wheel_load_reduction",
        "wheel_rail_force_max",
    ):
        assert name in ms and np.isfinite(ms[name].value)
    assert ms["wheel_rail_force_max"].value == pytest.approx(r.wheel_rail_force.max())
    assert 0.5 < ms["sperling_vertical"].value < 2.5  # China HSR track at 300 km/h: good ride
    path = r.save(tmp_path / "run.npz")
    assert main(["report", str(path), "--out", str(tmp_path / "rep.md")]) == 0
    text = (tmp_path / "rep.md").read_text()
    assert "sperling_vertical" in text and "| pass |" in text
    assert (tmp_path / "rep_psd.png").exists() and (tmp_path / "rep_traces.png").exists()
    assert main(["report", str(path), "--html", "--out", str(tmp_path / "rep.html")]) == 0
    assert "data:image/png;base64" in (tmp_path / "rep.html").read_text()


# ISO 8041-1:2017 Annex B design-goal factors at the exact band centres 10^(n/10), as
# transcribed in the open test data of jmrplens/phonometry (tests/reference_data/
# vibration.py); they agree with ISO 2631-1:1997 Table 3 (at its nominal frequencies)
# except its misprint Wd(10 Hz) = 212 (the formula and ISO 8041 give 201.7).
N = np.arange(-10, 27)
ISO8041 = {
    "Wk": [
        31.21,
        49.31,
        77.56,
        120.7,
        183.2,
        264.4,
        350.4,
        418.8,
        458.8,
        476.7,
        482.5,
        484.6,
        493.5,
        530.8,
        633.5,
        807.1,
        964.8,
        1039,
        1054,
        1037,
        988.4,
        898.9,
        774.3,
        637.3,
        510.3,
        403.1,
        316,
        245.1,
        185.7,
        133.9,
        88.73,
        53.11,
        29.22,
        15.28,
        7.795,
        3.935,
        1.978,
    ],
    "Wd": [
        62.42,
        98.67,
        155.3,
        242,
        368.2,
        533,
        709.7,
        854,
        944.3,
        991.4,
        1011,
        1007,
        970.7,
        891.3,
        773.3,
        639.8,
        514.3,
        408.1,
        322.6,
        255,
        201.7,
        159.7,
        126.6,
        100.4,
        79.58,
        62.99,
        49.65,
        38.72,
        29.46,
        21.3,
        14.14,
        8.478,
        4.668,
        2.442,
        1.246,
        0.6293,
        0.3164,
    ],
    "Wb_iso": [
        24.94,
        39.41,
        61.98,
        96.45,
        146.4,
        211.3,
        280,
        334.7,
        366.6,
        380.8,
        385.3,
        386.4,
        391.6,
        416.8,
        496,
        665.3,
        885,
        1026,
        1054,
        1026,
        974.5,
        904.2,
        814.4,
        708.8,
        597.3,
        490.6,
        395,
        311.8,
        238.9,
        173.4,
        115.4,
        69.29,
        38.18,
        19.99,
        10.2,
        5.154,
        2.591,
    ],
}


@pytest.mark.parametrize("weighting", ["Wk", "Wd", "Wb_iso"])
def test_weighting_factors_at_the_tabulated_frequencies(weighting):
    f = 10.0 ** (N / 10)
    table = np.array(ISO8041[weighting]) / 1000
    assert np.allclose(np.abs(M.weighting_response(weighting, f)), table, rtol=2e-3)
    # and the digital filter at the physics rate, in the band that matters (<= 100 Hz)
    band = f <= 100
    dig = np.abs(M.weighting_response(weighting, f[band], fs=10000.0))
    assert np.allclose(dig, table[band], rtol=5e-3)


def test_en12299_wb_against_an_independent_implementation():
    # comfpy's analogue EN 12299 Wb evaluated with scipy (an independent implementation)
    f = np.array([1.0, 6.3, 16.0, 100.0])
    assert np.allclose(
        np.abs(M.weighting_response("Wb", f)), [0.3911, 1.0309, 0.9183, 0.1165], rtol=2e-3
    )


def test_lateral_safety_metrics_and_limits():
    P0 = 70e3  # wheel: axle load 140 kN -> Prud'homme 10 + 140/3 = 56.7 kN
    ql = np.array([[10e3], [40e3]])
    qr = np.array([[-5e3], [-20e3]])
    pl = np.array([[70e3], [60e3]])
    pr = np.array([[70e3], [80e3]])
    m = M.lateral_safety_metrics(ql, qr, pl, pr, P0)
    assert m["derailment_coefficient"].value == pytest.approx(40 / 60)
    assert m["derailment_coefficient"].passed
    assert m["wheelset_lateral_force"].value == pytest.approx(60e3)
    assert m["wheelset_lateral_force"].limit == pytest.approx((10 + 140 / 3) * 1e3)
    assert not m["wheelset_lateral_force"].passed
    assert m["overturning_coefficient"].value == pytest.approx(20 / 140)


# --------------------------------------------------------------- wheel-load reduction by speed
@pytest.mark.parametrize(
    "speed_kmh,limit",
    [(80.0, 0.65), (160.0, 0.65), (160.5, 0.80), (200.0, 0.80), (300.0, 0.80), (350.0, 0.80)],
)
def test_wheel_load_reduction_limit_follows_the_speed_band(speed_kmh, limit):
    lim, source = M.wheel_load_reduction_limit(speed_kmh)
    assert lim == limit
    assert ("<= 160 km/h" in source) == (limit == 0.65)


def _unloading_run(speed_kmh, dpp=0.70, seconds=1.0, fs=2000.0):
    """A synthetic run: one wheel unloads to (1 - dpp) of its static 55 kN once."""
    t = np.arange(0, seconds, 1 / fs)
    P0 = 55e3
    P = np.full((t.size, 4), P0)
    P[t.size // 2, 0] = (1 - dpp) * P0
    x = speed_kmh / 3.6 * t
    return t, np.zeros_like(t), P, np.full(4, P0), x


@pytest.mark.parametrize("speed_kmh,passed", [(120.0, False), (250.0, True), (300.0, True)])
def test_unloading_verdict_uses_the_limit_at_the_runs_speed(speed_kmh, passed):
    """dP/P = 0.70 fails the 0.65 limit at 120 km/h but passes 0.80 at 200-350 km/h; the
    speed comes from x_lead(t) unless given."""
    t, acc, P, P0, x = _unloading_run(speed_kmh)
    m = M.evaluate_run(t, acc, P, P0, x)["wheel_load_reduction"]
    assert m.value == pytest.approx(0.70)
    assert m.limit == (0.65 if speed_kmh <= 160 else 0.80)
    assert m.passed is passed
    # an explicit speed wins over the one measured from x_lead
    m = M.evaluate_run(t, acc, P, P0, x, speed_kmh=100.0)["wheel_load_reduction"]
    assert m.limit == 0.65 and not m.passed
