"""Ride-comfort and running-safety indices (SI units throughout).

Frequency weightings (ISO 2631-1:1997 Annex A form; Wb of EN 12299 / ISO 2631-4): products
of analogue sections, s = j omega, omega_i = 2 pi f_i,

  high-pass   H_h = s^2 / (s^2 + omega1 s / Q1 + omega1^2),   Q1 = 1/sqrt(2)
  low-pass    H_l = omega2^2 / (s^2 + omega2 s / Q1 + omega2^2)
  transition  H_t = (1 + s/omega3) / (1 + s/(Q4 omega4) + s^2/omega4^2)
  step        H_s = (omega5/omega6)^2 (1 + s/(Q5 omega5) + s^2/omega5^2)
                                      / (1 + s/(Q6 omega6) + s^2/omega6^2)

digitised by the bilinear transform with every corner frequency pre-warped, as second-order
sections (offline: :func:`weighted`; streaming, sample by sample or block by block:
:class:`StreamingWeighting`, the same filter with carried state).

Sperling's index (GB/T 5599-2019 Annex E form, A in m/s^2, f in Hz):
W = 3.57 (A^3 F(f) / f)^(1/10); spectral summation over 5 s windows, or the continuous
weighting B(f) of UIC/ERRI. Limits marked (unverified) come from secondary sources.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit
from scipy import signal

__all__ = ["WEIGHTINGS", "weighting_response", "weighting_sos", "weighted", "weighted_rms",
           "StreamingWeighting", "sos_sample", "sos_step", "sperling", "sperling_weight",
           "sperling_harmonic",
           "carbody_acceleration_statistic", "wheel_load_reduction", "derailment_coefficient",
           "wheelset_lateral_force", "overturning_coefficient", "comfort_nmv", "Metric",
           "LIMITS", "WHEEL_LOAD_REDUCTION_LIMITS", "wheel_load_reduction_limit", "evaluate_run",
           "lateral_safety_metrics", "lateral_ride_metrics", "evaluate_spatial_run",
           "outward_lateral_forces", "bogie_lateral_acceleration_peak", "metric_group",
           "METRIC_GROUPS", "WheelLift", "wheel_lift", "spans_at_least", "spans_more_than",
           "CONTACT_SAFETY_INDICES"]

Q1 = 1 / math.sqrt(2)
WEIGHTINGS = {
    # ISO 2631-1:1997 Table A.2 (Wk, Wd); ISO 8041-1 Table 3 / ISO 2631-4 (Wb_iso);
    # EN 12299 (Wb: its Q values as two open implementations have them; EN writes the step
    # normalised to 1 at DC with K = 0.4, the same as K = 1.024 in the ISO form used here)
    "Wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91,
           "f6": 3.35, "Q6": 0.91, "K": 1.0},
    "Wd": {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63, "K": 1.0},
    "Wb": {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "Q4": 0.63, "f5": 2.5, "Q5": 0.8,
           "f6": 4.0, "Q6": 0.8, "K": 1.024},
    "Wb_iso": {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "Q4": 0.55, "f5": 2.5,
               "Q5": 0.90, "f6": 4.0, "Q6": 0.95, "K": 1.024},
}


def _params(weighting: str) -> dict:
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting = {weighting!r}; allowed: {', '.join(WEIGHTINGS)}")
    return WEIGHTINGS[weighting]


def _analog_sections(weighting: str, warp=None):
    """(b, a) polynomial pairs in s of each analogue section; ``warp(f)`` maps corners."""
    p = _params(weighting)
    w = {k: 2 * math.pi * (warp(v) if warp else v) for k, v in p.items() if k[0] == "f"}
    secs = [
        ([1.0, 0.0, 0.0], [1.0, w["f1"] / Q1, w["f1"] ** 2]),
        ([w["f2"] ** 2], [1.0, w["f2"] / Q1, w["f2"] ** 2]),
        ([p["K"] / w["f3"], p["K"]], [1.0 / w["f4"] ** 2, 1.0 / (p["Q4"] * w["f4"]), 1.0]),
    ]
    if "f5" in p:
        k = (w["f5"] / w["f6"]) ** 2
        secs.append(([k / w["f5"] ** 2, k / (p["Q5"] * w["f5"]), k],
                     [1.0 / w["f6"] ** 2, 1.0 / (p["Q6"] * w["f6"]), 1.0]))
    return secs


def weighting_sos(weighting: str, fs: float) -> np.ndarray:
    """Second-order sections of the digital weighting filter at sample rate ``fs`` (Hz)."""
    if not fs > 2 * 100.0:
        raise ValueError(f"fs = {fs} Hz must exceed 200 Hz (the weightings reach 100 Hz)")
    return _weighting_sos(str(weighting), float(fs)).copy()


# a run's indices design the same few filters again and again (the design, through
# numpy's polynomial classes, took a fifth of a default run's metrics())
@functools.lru_cache(maxsize=64)
def _weighting_sos(weighting: str, fs: float) -> np.ndarray:

    def warp(f):  # pre-warp: the digital filter's corners land on the analogue ones
        return fs / math.pi * math.tan(math.pi * f / fs)

    sos = []
    for b, a in _analog_sections(weighting, warp):
        bz, az = signal.bilinear(b, a, fs)
        bz = np.pad(bz, (0, 3 - len(bz)))
        az = np.pad(az, (0, 3 - len(az)))
        sos.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.array(sos)


def weighting_response(weighting: str, f, fs: float | None = None) -> np.ndarray:
    """Complex response at frequencies ``f`` (Hz): of the analogue weighting (``fs=None``)
    or of the digital filter at sample rate ``fs``. ``np.abs`` gives the weighting factor."""
    f = np.asarray(f, float)
    if fs is None:
        s = 2j * math.pi * f
        h = np.ones_like(s)
        for b, a in _analog_sections(weighting):
            h = h * np.polyval(b, s) / np.polyval(a, s)
        return h
    _, h = signal.sosfreqz(weighting_sos(weighting, fs), worN=f, fs=fs)
    return h


def weighted(acc, fs: float, weighting: str) -> np.ndarray:
    """Frequency-weighted acceleration (causal filter, along axis 0)."""
    return signal.sosfilt(weighting_sos(weighting, fs), np.asarray(acc, float), axis=0)


def weighted_rms(acc, fs: float, weighting: str = "Wb") -> float:
    """a_w = sqrt(mean(a_weighted^2)) of an acceleration record (m/s^2)."""
    aw = weighted(acc, fs, weighting)
    return float(np.sqrt(np.mean(aw**2)))


@njit(cache=True, inline="always")
def sos_sample(sos, state, c, x):
    """Sample ``x`` of channel ``c`` through the second-order sections ``sos`` (direct form
    II transposed: scipy's sosfilt recursion term by term); ``state`` (n_sections,
    n_channels, 2) updated in place; returns the output. Inlined into the loops that feed
    it sample by sample (the env's reward, the on-the-fly ride record)."""
    for k in range(sos.shape[0]):
        y = sos[k, 0] * x + state[k, c, 0]
        state[k, c, 0] = sos[k, 1] * x - sos[k, 4] * y + state[k, c, 1]
        state[k, c, 1] = sos[k, 2] * x - sos[k, 5] * y
        x = y
    return x


@njit(cache=True)
def sos_step(sos, state, x):
    """One sample through second-order sections (direct form II transposed).

    ``state`` (n_sections, n_channels, 2) is updated in place; ``x`` (n_channels,) is the
    input; returns the output (n_channels,). The same recursion as scipy's sosfilt.
    """
    y = np.empty(x.shape[0])
    for c in range(x.shape[0]):
        y[c] = sos_sample(sos, state, c, x[c])
    return y


class StreamingWeighting:
    """A weighting filter with state, fed sample by sample (``step``) or block by block
    (``process``): for running the ride weighting inside an environment step."""

    def __init__(self, weighting: str, fs: float, n_channels: int = 1):
        self.weighting = weighting
        self.fs = float(fs)
        self.sos = weighting_sos(weighting, fs)
        self.state = np.zeros((self.sos.shape[0], int(n_channels), 2))

    def reset(self) -> None:
        self.state[:] = 0.0

    def step(self, x) -> np.ndarray:
        return sos_step(self.sos, self.state, np.atleast_1d(np.asarray(x, float)))

    def process(self, block) -> np.ndarray:
        """Filter a block (n_samples, n_channels), continuing from the current state."""
        block = np.asarray(block, float).reshape(len(block), -1)
        zi = np.transpose(self.state, (0, 2, 1))  # scipy's layout: (sections, 2, channels)
        y, zf = signal.sosfilt(self.sos, block, axis=0, zi=zi)
        self.state[:] = np.transpose(zf, (0, 2, 1))
        return y


@functools.lru_cache(maxsize=64)
def _butter_bandpass(lo: float, hi: float, fs: float) -> np.ndarray:
    return signal.butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")


def _bandpass(x, fs, lo=0.4, hi=40.0):
    """Zero-phase 4th-order Butterworth band-pass (second-order sections: at 10 kHz a
    0.4 Hz corner is 4e-5 of Nyquist, where transfer-function coefficients lose precision)."""
    x = np.asarray(x, float)
    sos = _butter_bandpass(float(lo), float(hi), float(fs)).copy()  # the cache's own
    # pad by three periods of the low corner (odd extension) so the ends carry no
    # filter transient
    return signal.sosfiltfilt(sos, x, padlen=min(x.size - 1, int(round(3 * fs / lo))))


# ----------------------------------------------------------------------------- run length
# A record's length is its samples over its rate, and the rate comes from time stamps that
# were summed step by step: a run of exactly 5 s measured 4.99999... s, and a ">= 5.0" test
# dropped Sperling's index at --duration 5 (issue 26). Every test of a record's length
# against a duration therefore allows half a sample either way.
def spans_at_least(n_samples: int, fs: float, seconds: float) -> bool:
    """Whether ``n_samples`` at ``fs`` Hz last ``seconds`` or more, to half a sample (the
    test of :func:`sperling`'s windows: ``round(seconds * fs)`` samples)."""
    return n_samples >= seconds * fs - 0.5


def spans_more_than(n_samples: int, fs: float, seconds: float) -> bool:
    """Whether ``n_samples`` at ``fs`` Hz last more than ``seconds`` by over half a sample
    (a record of exactly ``seconds`` does not, whatever its time stamps' rounding)."""
    return n_samples > seconds * fs + 0.5


# ----------------------------------------------------------------------------- Sperling
def sperling_weight(f, direction: str = "vertical") -> np.ndarray:
    """F(f) of Sperling's formula (GB/T 5599): vertical 0.325 f^2 / 400 / f^2 / 1 (breaks
    5.9, 20 Hz); lateral 0.8 f^2 / 650 / f^2 / 1 (breaks 5.4, 26 Hz)."""
    f = np.asarray(f, float)
    if direction == "vertical":
        return np.where(f < 5.9, 0.325 * f**2, np.where(f < 20.0, 400.0 / f**2, 1.0))
    if direction == "lateral":
        return np.where(f < 5.4, 0.8 * f**2, np.where(f < 26.0, 650.0 / f**2, 1.0))
    raise ValueError(f"direction = {direction!r}; allowed: 'vertical', 'lateral'")


def sperling_harmonic(amplitude_m_s2, f, direction: str = "vertical"):
    """Sperling index of a harmonic acceleration of amplitude A (m/s^2) at f (Hz)."""
    return 3.57 * (np.asarray(amplitude_m_s2) ** 3 * sperling_weight(f, direction) / f) ** 0.1


def _sperling_b(f, direction):
    f = np.asarray(f, float)
    bz = 0.588 * np.sqrt((1.911 * f**2 + (0.25 * f**2) ** 2)
                         / ((1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2))
    return bz if direction == "vertical" else 1.25 * bz


def sperling(acc, fs: float, direction: str = "vertical", method: str = "spectral",
             window_s: float = 5.0, statistic: str = "max", bandpassed=None):
    """Sperling's ride index W from an acceleration record (m/s^2, sample rate fs Hz).

    The record is band-passed 0.4-40 Hz (zero phase) and cut into ``window_s`` windows.
    ``spectral``: per window, mean removed, Hann window, FFT amplitudes A_i (amplitude-
    corrected), W = (sum over 0.5 <= f_i <= 40 Hz of W_i^10)^(1/10) with W_i the harmonic
    formula. ``continuous``: W = [int 2 G_a(f) B^2(f) df]^(1/6.67) with G_a the window's
    one-sided PSD in (cm/s^2)^2/Hz. ``statistic``: ``max`` or ``mean`` over windows, or
    ``all`` (the array). ``bandpassed``: the record's band-pass when the caller has it.
    """
    acc = np.asarray(acc, float)
    n_win = int(round(window_s * fs))
    if acc.size < n_win:
        raise ValueError(f"record of {acc.size / fs:.2f} s is shorter than one {window_s} s "
                         f"Sperling window")
    x = _bandpass(acc, fs) if bandpassed is None else bandpassed
    w = np.hanning(n_win)
    f = np.fft.rfftfreq(n_win, 1 / fs)
    keep = (f >= 0.5) & (f <= 40.0)
    values = []
    for k in range(acc.size // n_win):
        seg = x[k * n_win:(k + 1) * n_win]
        seg = seg - seg.mean()
        X = np.fft.rfft(seg * w)
        if method == "spectral":
            A = 2 * np.abs(X) / w.sum()
            Wi10 = 3.57**10 * A[keep] ** 3 * sperling_weight(f[keep], direction) / f[keep]
            values.append(np.sum(Wi10) ** 0.1)
        elif method == "continuous":
            G = 2 * np.abs(X) ** 2 / (fs * np.sum(w**2)) * 1e4  # one-sided, (cm/s^2)^2/Hz
            df = f[1] - f[0]
            integral = np.sum(2 * G[keep] * _sperling_b(f[keep], direction) ** 2) * df
            values.append(integral ** (1 / 6.67))
        else:
            raise ValueError(f"method = {method!r}; allowed: 'spectral', 'continuous'")
    values = np.array(values)
    if statistic == "all":
        return values
    if statistic == "max":
        return float(values.max())
    if statistic == "mean":
        return float(values.mean())
    raise ValueError(f"statistic = {statistic!r}; allowed: 'max', 'mean', 'all'")


# ----------------------------------------------------------------------------- statistics
def carbody_acceleration_statistic(acc, fs: float, x_m, window_m: float = 2.0,
                                   percentile: float = 99.85, bandpassed=None) -> dict:
    """GB/T 5599 practice: band-pass 0.4-40 Hz, the peak |a| of every ``window_m`` stretch
    of track, then the ``percentile`` of those peaks, mean + 2.2 sigma, and the raw peak.
    ``bandpassed``: the record's band-pass when the caller has it."""
    acc = np.asarray(acc, float)
    x_m = np.asarray(x_m, float)
    y = np.abs(_bandpass(acc, fs) if bandpassed is None else bandpassed)
    idx = np.floor((x_m - x_m[0]) / window_m).astype(int)
    peaks = np.zeros(idx.max() + 1)
    np.maximum.at(peaks, idx, y)
    if idx.max() >= 1:
        peaks = peaks[:-1]  # the last stretch is incomplete
    return {"percentile": float(np.percentile(peaks, percentile)),
            "mean_plus_2p2_sigma": float(peaks.mean() + 2.2 * peaks.std()),
            "peak": float(y.max()), "n_windows": int(peaks.size)}


def wheel_load_reduction(force, static_force) -> np.ndarray:
    """Delta P / P = (P_static - P_min) / P_static per wheel (columns of ``force``).

    P_static is the wheel's static load (not the mean of a pair's difference: computing
    |P_L - P_R| / mean instead doubles it, a known bug in open code)."""
    force = np.atleast_2d(np.asarray(force, float).T).T
    P0 = np.broadcast_to(np.asarray(static_force, float), force.shape[1:])
    if np.any(P0 <= 0):
        raise ValueError("static_force must be > 0")
    return (P0 - force.min(axis=0)) / P0


def derailment_coefficient(lateral_force, vertical_force) -> np.ndarray:
    """Q / P of the same wheel (max over time per column); limit 0.8."""
    Q = np.asarray(lateral_force, float)
    P = np.asarray(vertical_force, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(P > 0, np.abs(Q) / P, np.inf)
    return r.max(axis=0)


def wheelset_lateral_force(q_left, q_right) -> np.ndarray:
    """H = Q_L - Q_R (signed sum of the wheelset's lateral forces); max |H| per column."""
    return np.abs(np.asarray(q_left, float) - np.asarray(q_right, float)).max(axis=0)


def overturning_coefficient(p_left, p_right) -> np.ndarray:
    """(P1 - P2) / (P1 + P2) of a wheelset (max |.| per column); limit 0.8. NaN for a
    column where both wheels of the wheelset are off the rail at once (P1 + P2 = 0: the
    ratio has no value), computed without dividing by zero."""
    pl, pr = np.asarray(p_left, float), np.asarray(p_right, float)
    total = pl + pr
    ratio = np.divide(np.abs(pl - pr), total, out=np.full(np.broadcast(pl, pr).shape, np.nan),
                      where=total > 0)
    return ratio.max(axis=0)


def comfort_nmv(ax, ay, az, fs: float) -> float | None:
    """EN 12299 standard-method mean comfort N_MV = 6 sqrt(aXP95^2 + aYP95^2 + aZP95^2)
    (Wd, Wd, Wb weighted; 95th percentiles of 5 s RMS values over 5 min). None when the
    record is shorter than 5 minutes. Pass zeros for directions a model does not have."""
    n5 = int(round(5 * fs))
    n = min(len(ax), len(ay), len(az))
    if n < 60 * n5:
        return None
    total = 0.0
    for a, wgt in ((ax, "Wd"), (ay, "Wd"), (az, "Wb")):
        aw = weighted(np.asarray(a, float)[:n], fs, wgt)
        rms = np.sqrt(np.mean(aw[: (n // n5) * n5].reshape(-1, n5) ** 2, axis=1))
        total += np.percentile(rms, 95) ** 2
    return 6 * math.sqrt(total)


# ----------------------------------------------------------------------------- reports
LIMITS = {
    # name: (limit, unit, source)
    "sperling_vertical": (2.5, "-", "GB/T 5599: < 2.5 excellent for passenger cars"),
    "weighted_rms_Wb": (0.315, "m/s^2", "ISO 2631-1: < 0.315 not uncomfortable (unverified)"),
    "weighted_rms_Wk": (0.315, "m/s^2", "ISO 2631-1: < 0.315 not uncomfortable (unverified)"),
    "carbody_acc_9985": (2.5, "m/s^2", "GB/T 5599-2019 car-body vertical acceleration"),
    # the limit at <= 160 km/h; the limit at a run's speed: wheel_load_reduction_limit()
    "wheel_load_reduction": (0.65, "-", "GB/T 5599: 0.65 at <= 160 km/h"),
    "wheel_rail_force_max": (170e3, "N", "TB/T 2360 / GB/T 5599: 170 kN (high speed)"),
    "nmv": (2.0, "-", "EN 12299: N < 1 very comfortable, 1-2 comfortable"),
    "derailment_coefficient": (0.8, "-", "GB/T 5599: Q/P <= 0.8"),
    # lateral ride (spatial model): metrics.md sections 1-3
    "sperling_lateral": (2.5, "-", "GB/T 5599: < 2.5 excellent for passenger cars (lateral "
                                   "F(f): 0.8 f^2 / 650/f^2 / 1, breaks 5.4, 26 Hz)"),
    "weighted_rms_Wd": (0.315, "m/s^2", "ISO 2631-1 (Wd, horizontal): < 0.315 not "
                                        "uncomfortable (unverified)"),
    "carbody_lateral_acc_9985": (2.5, "m/s^2", "GB/T 5599-2019 car-body lateral acceleration "
                                               "(99.85 % of 2 m peaks, 0.4-40 Hz)"),
    "overturning_coefficient": (0.8, "-", "GB/T 5599: (P1 - P2)/(P1 + P2) <= 0.8"),
}


# Wheel-load reduction rate Delta P / P by speed band: (upper speed km/h, limit, source).
# The limit is read off at the run's speed, so a 200-350 km/h run is judged by the
# high-speed value of the same source, not by the <= 160 km/h one (issue 9).
# Provenance (checked for issue 9): this table restates what vtgym already cited, the
# project reference (shared/reference/metrics.md, section 3: "0.65 (<= 160 km/h), 0.60
# quasi-static; 0.80 dynamic (unverified)") and the previous LIMITS entry ("GB/T 5599: 0.65
# at <= 160 km/h; 0.80 dynamic at high speed (unverified)"). A search of the stored public
# pages and documentation for the primary text (GB/T 5599-2019 section 9 "Assessment
# index", TB 10761, TB/T 2360, TB 10621; English and Chinese queries) found only the
# standard's table of contents (chinesestandard.net, GB/T 5599-2019: "9 Assessment Index
# ... 14"), not the values, so the high-speed 0.80 stays marked unverified.
WHEEL_LOAD_REDUCTION_LIMITS = (
    (160.0, 0.65, "GB/T 5599: 0.65 at <= 160 km/h"),
    (math.inf, 0.80, "GB/T 5599: 0.80 dynamic at > 160 km/h (unverified)"),
)


def wheel_load_reduction_limit(speed_kmh: float | None) -> tuple[float, str]:
    """(limit, source) of the wheel-load reduction rate at ``speed_kmh``; for an unknown
    speed the lowest (strictest) band's."""
    if speed_kmh is None or not math.isfinite(speed_kmh):
        lim, src = WHEEL_LOAD_REDUCTION_LIMITS[0][1:]
        return lim, src + " (speed unknown)"
    if speed_kmh < 0:
        raise ValueError(f"speed_kmh = {speed_kmh} must be >= 0")
    for upper, lim, src in WHEEL_LOAD_REDUCTION_LIMITS:
        if speed_kmh <= upper + 1e-6:  # a speed measured from x(t) rounds off at the edge
            return lim, src
    raise AssertionError("unreachable: the last band is open-ended")


def lateral_safety_metrics(q_left, q_right, p_left, p_right, static_wheel_force,
                           wheel_off_rail: str = "") -> dict:
    """Q/P, wheelset lateral force and overturning coefficient with their limits, for a
    model that has lateral wheel forces (columns: wheelsets). The wheelset lateral-force
    limit is Prud'homme's 10 + P0/3 kN with P0 the static axle load in kN (GB/T 5599 uses
    0.85 of it for bogie vehicles, unverified).

    A wheel off the rail (a vertical force of zero) leaves Q/P without a value (and the
    overturning coefficient, where both wheels of a wheelset are off at once): their
    ``value`` is None and ``undefined`` says why; the three take the verdict
    ``wheel_off_rail`` (the lift's description; found here, without its time, if not
    given)."""
    out = {}
    pl, pr = np.asarray(p_left, float), np.asarray(p_right, float)
    if not wheel_off_rail and (np.any(pl <= 0) or np.any(pr <= 0)):
        wheel_off_rail = "wheel off the rail (a vertical wheel-rail force of zero)"
    qp = max(derailment_coefficient(q_left, p_left).max(),
             derailment_coefficient(q_right, p_right).max())
    # |Q| / P with P = 0 (inf from derailment_coefficient) has no value
    out["derailment_coefficient"] = _metric(
        "derailment_coefficient", qp if np.isfinite(qp) else None,
        undefined="" if np.isfinite(qp) else "Q/P of a wheel off the rail (P = 0) has no value")
    axle_kN = 2 * float(np.mean(static_wheel_force)) / 1e3
    h = wheelset_lateral_force(q_left, q_right).max()
    out["wheelset_lateral_force"] = Metric("wheelset_lateral_force", float(h), "N",
                                           (10.0 + axle_kN / 3) * 1e3,
                                           f"Prud'homme: 10 + P0/3 kN (P0 axle load, here "
                                           f"{axle_kN:.1f} kN; GB/T 5599 0.85 of it, "
                                           f"unverified)")
    # (P1 - P2) / (P1 + P2) with P1 = P2 = 0 (NaN from overturning_coefficient) neither
    overturning = overturning_coefficient(pl, pr).max()
    out["overturning_coefficient"] = _metric(
        "overturning_coefficient", overturning if np.isfinite(overturning) else None,
        undefined="" if np.isfinite(overturning) else
        "(P1 - P2)/(P1 + P2) of a wheelset with both wheels off the rail has no value")
    if wheel_off_rail:
        for m in out.values():
            m.wheel_off_rail = wheel_off_rail
    return out


@dataclass
class Metric:
    """One index with its limit: utilisation = value / limit, passed = value <= limit.

    ``value`` is None where the index has no value, ``undefined`` saying why (Q/P of a wheel
    whose vertical force is zero). ``wheel_off_rail`` describes a loss of wheel-rail contact
    during the run (:meth:`WheelLift.describe`) on the running-safety indices built on the
    contact forces (:data:`CONTACT_SAFETY_INDICES`): their verdict is then ``wheel off
    rail`` and ``passed`` False whatever the value, since their limits presume the wheels
    on the rails."""

    name: str
    value: float | None
    unit: str
    limit: float | None = None
    source: str = ""
    wheel_off_rail: str = ""
    undefined: str = ""

    @property
    def utilisation(self) -> float | None:
        return None if self.limit is None or self.value is None else self.value / self.limit

    @property
    def passed(self) -> bool | None:
        """value <= limit; False with a wheel off the rail or no value; None without a
        limit (and no lift)."""
        if self.wheel_off_rail:
            return False
        if self.limit is None:
            return None
        if self.value is None:
            return False
        return bool(self.value <= self.limit)

    @property
    def verdict(self) -> str:
        """``pass``, ``FAIL``, ``wheel off rail``, ``undefined`` (no value, no lift known),
        or ``""`` for an index without a limit on a run that kept its wheels on the rails."""
        if self.wheel_off_rail:
            return "wheel off rail"
        if self.limit is None:
            return ""
        if self.value is None:
            return "undefined"
        return "pass" if self.passed else "FAIL"

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(utilisation=self.utilisation, passed=self.passed, verdict=self.verdict)
        return d


def _metric(name, value, unit=None, with_limit=True, undefined: str = ""):
    """A Metric with the limit of LIMITS; ``value`` None with the reason ``undefined``."""
    value = None if value is None else float(value)
    lim = LIMITS.get(name)
    if lim is None or not with_limit:
        return Metric(name, value, unit or "-", undefined=undefined)
    return Metric(name, value, lim[1] if unit is None else unit, lim[0], lim[2],
                  undefined=undefined)


# ----------------------------------------------------------------------------- wheel lift
# the running-safety indices computed from the wheel-rail contact forces: their limits
# presume every wheel on its rail, so a run in which one left it is judged 'wheel off rail'
CONTACT_SAFETY_INDICES = ("wheel_load_reduction", "wheel_rail_force_max",
                          "wheel_rail_force_min", "derailment_coefficient",
                          "wheelset_lateral_force", "overturning_coefficient")


@dataclass(frozen=True)
class WheelLift:
    """The first loss of wheel-rail contact in a run: a sample at which a wheel's vertical
    contact force is zero (the Hertz spring open, the wheel off its rail).

    ``t_s``: the time of that sample; ``wheels``: the wheels off the rail then (``"1"`` ...
    ``"4"`` on the vertical model, wheel 1 leading; ``"1L"`` ... ``"4R"`` on the spatial
    one: wheelset and side); ``lifted``: every wheel whose force reached zero during the
    run, in that order."""

    t_s: float
    wheels: tuple[str, ...]
    lifted: tuple[str, ...]

    def describe(self) -> str:
        """``wheel off the rail at t = 0.1487 s (wheels 1L, 1R)`` (and the later ones)."""
        text = (f"wheel off the rail at t = {self.t_s:.4f} s "
                f"(wheel{'s' if len(self.wheels) > 1 else ''} {', '.join(self.wheels)})")
        later = [w for w in self.lifted if w not in self.wheels]
        if later:
            text += f"; later also {', '.join(later)}"
        return text


def _wheel_labels(wheel_shape: tuple) -> list[str]:
    """Labels of the wheels of a force array's trailing shape: (n_wheels,) -> "1", "2",
    ...; (n_wheelsets, 2) -> "1L", "1R", "2L", ... (the flattened order)."""
    if len(wheel_shape) == 2 and wheel_shape[1] == 2:
        return [f"{i + 1}{side}" for i in range(wheel_shape[0]) for side in "LR"]
    return [str(j + 1) for j in range(int(np.prod(wheel_shape, dtype=int)))]


def wheel_lift(t, wheel_rail_force) -> WheelLift | None:
    """The first sample at which a wheel's vertical force ``wheel_rail_force`` ((n,
    n_wheels) or (n, n_wheelsets, 2), N, compression +) is zero or less, at the times ``t``
    (n,) of its rows; None when every wheel stays on its rail. The contact laws give
    exactly zero off the rail (no adhesion), so no threshold is needed."""
    t = np.asarray(t, float)
    P = np.asarray(wheel_rail_force, float)
    if P.ndim < 1 or P.shape[:1] != t.shape:
        raise ValueError(f"wheel_rail_force {P.shape} must have one row per time of t "
                         f"{t.shape}")
    off = P.reshape(len(P), -1) <= 0.0
    if not off.any():
        return None
    labels = _wheel_labels(P.shape[1:])
    # each wheel's first time off the rail (rows need not be in time order)
    first_t = np.where(off, t[:, None], np.inf).min(axis=0)
    lifted = np.flatnonzero(np.isfinite(first_t))
    lifted = lifted[np.argsort(first_t[lifted], kind="stable")]
    t0 = float(first_t[lifted[0]])
    return WheelLift(t_s=t0,
                     wheels=tuple(labels[j] for j in lifted if first_t[j] == t0),
                     lifted=tuple(labels[j] for j in lifted))


def _mark_wheel_off_rail(metrics: dict, lift: WheelLift | None) -> None:
    """Give the contact-based safety indices of ``metrics`` the verdict of a lift."""
    if lift is None:
        return
    for name in CONTACT_SAFETY_INDICES:
        if name in metrics:
            metrics[name].wheel_off_rail = lift.describe()


def _mean_speed_kmh(t, x_lead) -> float | None:
    t = np.asarray(t, float)
    x = np.asarray(x_lead, float)
    if t.size < 2 or x.shape[:1] != t.shape or not t[-1] > t[0]:
        return None
    return float(3.6 * (x[-1] - x[0]) / (t[-1] - t[0]))


def _force_selection(t, skip_s, force_t):
    """The rows of the force arrays after ``skip_s``: on ``t``, or on their own sample
    times ``force_t`` (vtgym.streaming_indices: the samples at the force extremes)."""
    t = np.asarray(t, float)
    if force_t is None:
        return t >= t[0] + skip_s
    return np.asarray(force_t, float) >= t[0] + skip_s


def _force_times(t, skip_s, force_t) -> np.ndarray:
    """The times of the force rows that :func:`_force_selection` keeps."""
    times = np.asarray(t if force_t is None else force_t, float)
    return times[_force_selection(t, skip_s, force_t)]


def evaluate_run(t, carbody_acc, wheel_rail_force, static_wheel_force, x_lead,
                 skip_s: float = 0.0, carbody_acc_ends=None,
                 speed_kmh: float | None = None, force_t=None) -> dict:
    """The vertical indices of one run, as ``{name: Metric}``.

    ``carbody_acc``: the car-body acceleration the indices are computed on (centre);
    ``carbody_acc_ends``: optional (n, 2) above the bogies, whose worst Sperling is added.
    ``skip_s``: leading time left out (a start transient; vtgym's runs have none).
    ``speed_kmh``: the run's speed, which selects speed-dependent limits (default: the
    mean speed of ``x_lead`` over ``t``). ``force_t``: the times of the rows of
    ``wheel_rail_force`` where they are not ``t`` (the force indices are extremes of
    single samples: any set of samples that holds the extremes gives them exactly).
    A wheel off the rail (:func:`wheel_lift`) gives the force indices the verdict ``wheel
    off rail`` (:class:`Metric`). Sperling's index needs 5 s of record (to half a sample:
    :func:`spans_at_least`).
    """
    t = np.asarray(t, float)
    sel = t >= t[0] + skip_s
    fs = 1.0 / float(np.median(np.diff(t)))
    acc = np.asarray(carbody_acc, float)[sel]
    P = np.asarray(wheel_rail_force, float)[_force_selection(t, skip_s, force_t)]
    out = {}
    # the 0.4 Hz band-pass needs a few of its periods (1.2 s of record, more than)
    long_enough_to_bandpass = spans_more_than(acc.size, fs, 3 * 0.4)
    # the centre's band-pass, shared by Sperling's index and the GB/T 5599 statistic
    acc_bp = _bandpass(acc, fs) if long_enough_to_bandpass else None
    if spans_at_least(acc.size, fs, 5.0):
        out["sperling_vertical"] = _metric("sperling_vertical",
                                           sperling(acc, fs, bandpassed=acc_bp))
        if carbody_acc_ends is not None:
            ends = np.asarray(carbody_acc_ends, float)[sel]
            w = max(sperling(ends[:, j], fs) for j in range(ends.shape[1]))
            out["sperling_vertical_ends"] = _metric("sperling_vertical", w)
            out["sperling_vertical_ends"].name = "sperling_vertical_ends"
    if fs > 200.0:
        out["weighted_rms_Wb"] = _metric("weighted_rms_Wb", weighted_rms(acc, fs, "Wb"))
        out["weighted_rms_Wk"] = _metric("weighted_rms_Wk", weighted_rms(acc, fs, "Wk"))
        if carbody_acc_ends is not None:  # the benchmarks' headline: three points
            ends = np.asarray(carbody_acc_ends, float)[sel]
            points = [acc] + [ends[:, j] for j in range(ends.shape[1])]
            out["weighted_rms_Wb_3pt"] = _limit_metric(
                "weighted_rms_Wb_3pt", "weighted_rms_Wb", quadratic_mean(
                    [weighted_rms(p, fs, "Wb") for p in points]),
                "; quadratic mean of the centre and above the bogies")
    if long_enough_to_bandpass:
        st = carbody_acceleration_statistic(acc, fs, np.asarray(x_lead, float)[sel],
                                            bandpassed=acc_bp)
        out["carbody_acc_9985"] = _metric("carbody_acc_9985", st["percentile"], "m/s^2")
        out["carbody_acc_peak"] = Metric("carbody_acc_peak", st["peak"], "m/s^2")
    dpp = wheel_load_reduction(P, static_wheel_force)
    if speed_kmh is None:
        speed_kmh = _mean_speed_kmh(t, x_lead)
    lim, src = wheel_load_reduction_limit(speed_kmh)
    out["wheel_load_reduction"] = Metric("wheel_load_reduction", float(dpp.max()), "-", lim, src)
    out["wheel_rail_force_max"] = _metric("wheel_rail_force_max", P.max(), "N")
    out["wheel_rail_force_min"] = Metric("wheel_rail_force_min", float(P.min()), "N")
    _mark_wheel_off_rail(out, wheel_lift(_force_times(t, skip_s, force_t), P))
    nmv = comfort_nmv(np.zeros_like(acc), np.zeros_like(acc), acc, fs) if fs > 200 else None
    if nmv is not None:
        out["nmv_vertical_only"] = _metric("nmv", nmv)
        out["nmv_vertical_only"].name = "nmv_vertical_only"
    return out


# ----------------------------------------------------------------------------- spatial runs
def outward_lateral_forces(lateral_force) -> tuple[np.ndarray, np.ndarray]:
    """(q_left, q_right) from per-wheel lateral forces ``(..., 2)`` (side 0 left, 1 right)
    given towards the right rail + (the spatial model's ``lateral_wheel_rail_force``):
    each made positive when the wheel pushes its rail outwards (the flange side), the
    convention of :func:`lateral_safety_metrics`, so that ``q_left - q_right`` is the
    wheelset lateral force H (= -(Q_L + Q_R) in the right + convention; same magnitude)."""
    Q = np.asarray(lateral_force, float)
    if Q.shape[-1:] != (2,):
        raise ValueError(f"lateral_force must end in a (left, right) axis of 2, got {Q.shape}")
    return -Q[..., 0], Q[..., 1]


def bogie_lateral_acceleration_peak(acc, fs: float, band_hz=(0.5, 10.0)) -> float:
    """Peak |a| of bogie-frame lateral acceleration(s) after a zero-phase band-pass (the
    hunting check's filter, metrics.md section 3: >= 8 m/s^2 for 6 consecutive peaks flags
    instability; this is the raw peak, not that count)."""
    acc = np.asarray(acc, float)
    acc = acc.reshape(len(acc), -1)
    return float(max(np.max(np.abs(_bandpass(acc[:, j], fs, *band_hz)))
                     for j in range(acc.shape[1])))


def quadratic_mean(values) -> float:
    """sqrt(mean(v^2)): several points' RMS values as one (the benchmarks' "3 pts")."""
    v = np.asarray(values, float)
    return float(np.sqrt(np.mean(v * v)))


def _limit_metric(name: str, key: str, value: float, note: str = "") -> Metric:
    lim, unit, src = LIMITS[key]
    return Metric(name, float(value), unit, lim, src + note)


def lateral_ride_metrics(t, carbody_lateral_acc, x_lead, skip_s: float = 0.0) -> dict:
    """Lateral ride indices of the car body, ``{name: Metric}``.

    ``carbody_lateral_acc``: (n,) or (n, k) m/s^2, column 0 the centre, further columns
    the points above the bogies (the spatial model's (n, 3): centre, front, rear).
    Reports the Wd-weighted RMS (ISO 2631-1 horizontal weighting) at each point, Sperling's
    lateral index (lateral F(f); records of 5 s or more) at the centre and the worst of
    the other points, and the GB/T 5599 car-body acceleration statistic (99.85 % of the
    2 m peaks after 0.4-40 Hz, and the raw peak), the worst over the points. Names:
    ``weighted_rms_Wd_lateral`` (centre), ``weighted_rms_Wd_lat_front``/``_rear``,
    ``sperling_lateral``, ``sperling_lateral_ends``, ``carbody_lateral_acc_9985``,
    ``carbody_lateral_acc_peak``.
    """
    t = np.asarray(t, float)
    sel = t >= t[0] + skip_s
    fs = 1.0 / float(np.median(np.diff(t)))
    acc = np.asarray(carbody_lateral_acc, float)
    acc = acc.reshape(len(acc), -1)[sel]
    k = acc.shape[1]
    labels = ["", "_front", "_rear"][:k] if k <= 3 else [""] + [f"_{j}" for j in range(1, k)]
    out = {}
    if spans_at_least(acc.shape[0], fs, 5.0):
        out["sperling_lateral"] = _limit_metric("sperling_lateral", "sperling_lateral",
                                                sperling(acc[:, 0], fs, "lateral"))
        if k > 1:
            w = max(sperling(acc[:, j], fs, "lateral") for j in range(1, k))
            out["sperling_lateral_ends"] = _limit_metric(
                "sperling_lateral_ends", "sperling_lateral", w, " (worst above the bogies)")
    if fs > 200.0:
        where = {"": "; at the centre", "_front": "; above the front bogie",
                 "_rear": "; above the rear bogie"}
        for j, lab in enumerate(labels):  # names of <= 28 characters (the text table)
            name = f"weighted_rms_Wd_lat{lab}" if lab else "weighted_rms_Wd_lateral"
            out[name] = _limit_metric(name, "weighted_rms_Wd", weighted_rms(acc[:, j], fs, "Wd"),
                                      where.get(lab, ""))
        if k == 3:  # the benchmarks' headline: the quadratic mean of the three points
            out["weighted_rms_Wd_lateral_3pt"] = _limit_metric(
                "weighted_rms_Wd_lateral_3pt", "weighted_rms_Wd", quadratic_mean(
                    [out[f"weighted_rms_Wd_lat{lab}" if lab else "weighted_rms_Wd_lateral"].value
                     for lab in labels]), "; quadratic mean of the centre and above the bogies")
    if spans_more_than(acc.shape[0], fs, 3 * 0.4):  # as evaluate_run's band-pass
        x = np.asarray(x_lead, float)[sel]
        st = [carbody_acceleration_statistic(acc[:, j], fs, x) for j in range(k)]
        note = " (worst of the centre and above the bogies)" if k > 1 else ""
        out["carbody_lateral_acc_9985"] = _limit_metric(
            "carbody_lateral_acc_9985", "carbody_lateral_acc_9985",
            max(s["percentile"] for s in st), note)
        out["carbody_lateral_acc_peak"] = Metric("carbody_lateral_acc_peak",
                                                 max(s["peak"] for s in st), "m/s^2",
                                                 source="0.4-40 Hz band-passed" + note)
    return out


def evaluate_spatial_run(t, carbody_acc, carbody_lateral_acc, wheel_rail_force,
                         lateral_wheel_rail_force, static_wheel_force, x_lead,
                         skip_s: float = 0.0, carbody_acc_ends=None,
                         speed_kmh: float | None = None, bogie_lateral_acc=None,
                         force_t=None) -> dict:
    """The indices of a spatial run, ``{name: Metric}``: the vertical ones of
    :func:`evaluate_run` (on the vertical car-body acceleration and the eight wheels'
    vertical forces), the lateral ride (:func:`lateral_ride_metrics`), the EN 12299 mean
    comfort from lateral and vertical (no longitudinal; 5 min or more), and the lateral
    safety indices (:func:`lateral_safety_metrics`: Q/P of each wheel, limit 0.8; wheelset
    lateral force H against Prud'homme's 10 + P0/3 kN with P0 the static axle load;
    overturning coefficient), and the bogie-frame lateral acceleration peak (0.5-10 Hz).

    ``wheel_rail_force`` and ``lateral_wheel_rail_force``: (n, n_wheelsets, 2), side 0
    left, 1 right; the lateral force towards the right rail + (the model's convention);
    ``static_wheel_force``: (n_wheelsets, 2) or a scalar; ``force_t``: as in
    :func:`evaluate_run`, for both force arrays.
    """
    vert = evaluate_run(t, carbody_acc, wheel_rail_force, static_wheel_force, x_lead,
                        skip_s=skip_s, carbody_acc_ends=carbody_acc_ends,
                        speed_kmh=speed_kmh, force_t=force_t)
    vert.pop("nmv_vertical_only", None)
    lat = lateral_ride_metrics(t, carbody_lateral_acc, x_lead, skip_s=skip_s)
    t = np.asarray(t, float)
    sel = t >= t[0] + skip_s
    fs = 1.0 / float(np.median(np.diff(t)))
    sel_f = _force_selection(t, skip_s, force_t)
    P = np.asarray(wheel_rail_force, float)[sel_f]
    Q = np.asarray(lateral_wheel_rail_force, float)[sel_f]
    if P.ndim != 3 or P.shape[-1] != 2 or Q.shape != P.shape:
        raise ValueError(f"wheel_rail_force {P.shape} and lateral_wheel_rail_force {Q.shape} "
                         f"must both be (n, n_wheelsets, 2)")
    ql, qr = outward_lateral_forces(Q)
    lift = wheel_lift(_force_times(t, skip_s, force_t), P)
    safety = lateral_safety_metrics(ql, qr, P[..., 0], P[..., 1], static_wheel_force,
                                    wheel_off_rail=lift.describe() if lift else "")
    out = {k: m for k, m in vert.items() if metric_group(k) != "safety"}
    out.update(lat)
    if fs > 200.0:
        ay = np.asarray(carbody_lateral_acc, float).reshape(len(t), -1)[sel, 0]
        az = np.asarray(carbody_acc, float)[sel]
        nmv = comfort_nmv(np.zeros_like(az), ay, az, fs)
        if nmv is not None:
            out["nmv_no_longitudinal"] = _limit_metric(
                "nmv_no_longitudinal", "nmv", nmv, " (lateral and vertical; no longitudinal)")
    out.update({k: m for k, m in vert.items() if metric_group(k) == "safety"})
    out.update(safety)
    if bogie_lateral_acc is not None:
        b = np.asarray(bogie_lateral_acc, float)[sel]
        if spans_more_than(b.shape[0], fs, 1 / 0.5):  # a period of the 0.5 Hz corner
            out["bogie_lateral_acc_peak"] = Metric(
                "bogie_lateral_acc_peak", bogie_lateral_acceleration_peak(b, fs), "m/s^2",
                source="0.5-10 Hz band-passed; hunting: >= 8 m/s^2 for 6 consecutive peaks")
    return out


METRIC_GROUPS = {"ride_vertical": "Ride comfort: vertical",
                 "ride_lateral": "Ride comfort: lateral",
                 "safety": "Running safety"}


def metric_group(name: str) -> str:
    """The report section of an index: ``ride_vertical``, ``ride_lateral`` or ``safety``
    (keys of :data:`METRIC_GROUPS`)."""
    if name.startswith(("sperling_lateral", "weighted_rms_Wd", "carbody_lateral_acc",
                        "nmv_no_longitudinal")):
        return "ride_lateral"
    if name.startswith(("wheel_load_reduction", "wheel_rail_force", "derailment_coefficient",
                        "wheelset_lateral_force", "overturning_coefficient",
                        "bogie_lateral_acc")):
        return "safety"
    return "ride_vertical"
