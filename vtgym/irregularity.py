"""Seeded random irregularity profiles from a one-sided PSD (harmonic superposition).

z(x) = sum_k a_k cos(2 pi n_k x + phi_k),  a_k = sqrt(2 G(n_k) dn_k),  phi_k ~ U(0, 2 pi)

with the frequencies n_k log-spaced over the wavelength band and jittered uniformly inside
their bins (no exact period, however long the track), so E[z^2] = sum G(n_k) dn_k, the
integral of G over the band. The profile is a function of absolute position: it is evaluated
on the absolute grid x_j = j dx, with the phasors recomputed exactly every ``BLOCK`` grid
points (and within a block as row phasors times within-row phasors, two points per pair of
multiply-adds, see :func:`_evaluate`), so any chunking of the grid gives bit-identical
values and kilometres cost only memory for the part asked for. Every draw comes from
``numpy.random.SeedSequence(seed)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .spectra import COMPONENTS, Spectrum, get_spectrum

__all__ = ["RandomProfile", "random_profile", "random_rails", "compose_rails", "BLOCK"]

BLOCK = 512
# points per row of the block's product (a divisor of BLOCK; a multiple of 8): each row is
# evaluated about its centre, HALF points either side
SUB = 32
HALF = SUB // 2
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True)
def _sub_phasors(freq, dx):
    """The within-row phasors of each harmonic: ``(cos, sin)(2 pi f_k dx r)`` for
    r = 0 .. HALF as (HALF + 1, n_k) arrays (rows contiguous in k), and
    ``(cos, sin)(2 pi f_k dx SUB)``, the step from one row to the next."""
    nk = freq.shape[0]
    half_c = np.empty((HALF + 1, nk))
    half_s = np.empty((HALF + 1, nk))
    step_c = np.empty(nk)
    step_s = np.empty(nk)
    for k in range(nk):
        d = 2.0 * math.pi * freq[k] * dx
        cd = math.cos(d)
        sd = math.sin(d)
        c = 1.0
        s = 0.0
        for r in range(HALF + 1):  # a recurrence of HALF rotations (~1e-15)
            half_c[r, k] = c
            half_s[r, k] = s
            c, s = c * cd - s * sd, s * cd + c * sd
        step_c[k] = math.cos(d * SUB)
        step_s[k] = math.sin(d * SUB)
    return half_c, half_s, step_c, step_s


@njit(cache=True, fastmath=_FASTMATH)
def _evaluate(amp, freq, phase, dx, half_c, half_s, step_c, step_s, i0, n, out):
    """z_j = sum_k a_k cos(2 pi f_k j dx + phi_k) at j = i0 .. i0 + n - 1 into ``out``.

    Within an absolute block of BLOCK points, row m holds the points j = c_m + r,
    r = -HALF .. HALF - 1, about its centre c_m = block + SUB m + HALF. With the row's
    phasors B_k = a_k e^{i theta_k(c_m)} (exact at the block's first row, then advanced a
    row at a time) and w_k = 2 pi f_k dx,

        z(c_m +- r) = P_r -+ Q_r,   P_r = sum_k Re B_k cos(r w_k),  Q_r = sum_k Im B_k sin(r w_k),

    so one pair of dot products over the harmonics gives two points: one multiply-add per
    harmonic and point, half the complex product's two (and the dense lower bound for
    harmonics at arbitrary frequencies). Four r at a time (eight sums, vectorised over the
    harmonics). Values depend only on the absolute index, never on where a chunk starts."""
    nk = amp.shape[0]
    rows = BLOCK // SUB
    bc = np.empty(nk)
    bs = np.empty(nk)
    z = np.empty(SUB)
    end = i0 + n
    block = (i0 // BLOCK) * BLOCK
    while block < end:
        for k in range(nk):  # the first row's phasors, at its centre
            th = 2.0 * math.pi * freq[k] * ((block + HALF) * dx) + phase[k]
            bc[k] = amp[k] * math.cos(th)
            bs[k] = amp[k] * math.sin(th)
        for m in range(rows):
            j0 = block + m * SUB
            if j0 >= end:
                break
            if j0 + SUB > i0:
                for r in range(0, HALF, 4):
                    c0, c1, c2, c3 = half_c[r], half_c[r + 1], half_c[r + 2], half_c[r + 3]
                    s0, s1, s2, s3 = half_s[r], half_s[r + 1], half_s[r + 2], half_s[r + 3]
                    p0 = 0.0
                    p1 = 0.0
                    p2 = 0.0
                    p3 = 0.0
                    q0 = 0.0
                    q1 = 0.0
                    q2 = 0.0
                    q3 = 0.0
                    for k in range(nk):
                        a = bc[k]
                        b = bs[k]
                        p0 += a * c0[k]
                        p1 += a * c1[k]
                        p2 += a * c2[k]
                        p3 += a * c3[k]
                        q0 += b * s0[k]
                        q1 += b * s1[k]
                        q2 += b * s2[k]
                        q3 += b * s3[k]
                    z[HALF + r] = p0 - q0
                    z[HALF - r] = p0 + q0  # r = 0: q0 = 0, the same point
                    z[HALF + r + 1] = p1 - q1
                    z[HALF - r - 1] = p1 + q1
                    z[HALF + r + 2] = p2 - q2
                    z[HALF - r - 2] = p2 + q2
                    z[HALF + r + 3] = p3 - q3
                    z[HALF - r - 3] = p3 + q3
                # the row's first point, c_m - HALF (its mirror belongs to the next row)
                c_half = half_c[HALF]
                s_half = half_s[HALF]
                p = 0.0
                q = 0.0
                for k in range(nk):
                    p += bc[k] * c_half[k]
                    q += bs[k] * s_half[k]
                z[0] = p + q
                for r in range(SUB):
                    j = j0 + r
                    if i0 <= j < end:
                        out[j - i0] = z[r]
            for k in range(nk):
                c = bc[k]
                bc[k] = c * step_c[k] - bs[k] * step_s[k]
                bs[k] = bs[k] * step_c[k] + c * step_s[k]
        block += BLOCK


class RandomProfile:
    """A seeded random profile of one spectrum component, evaluable anywhere.

    Parameters
    ----------
    spectrum : Spectrum
    band_m : (min, max) wavelengths in m (default: the spectrum's ``band_m``)
    seed : int | numpy.random.SeedSequence
    n_harmonics : number of harmonics (log-spaced, jittered)
    dx_m : grid step (default: shortest wavelength / 40, at most 5 cm)
    scale : amplitude multiplier (1 = the spectrum as published)
    """

    def __init__(self, spectrum: Spectrum, band_m=None, seed=0, n_harmonics: int = 1000,
                 dx_m: float | None = None, scale: float = 1.0):
        wl_min, wl_max = band_m or spectrum.band_m
        if not 0 < wl_min < wl_max:
            raise ValueError(f"band_m must satisfy 0 < min < max, got {band_m}")
        if n_harmonics < 10:
            raise ValueError(f"n_harmonics = {n_harmonics} must be >= 10")
        if scale < 0:
            raise ValueError(f"scale = {scale} must be >= 0")
        if dx_m is not None and not (math.isfinite(dx_m) and 0 < dx_m <= wl_min / 2):
            raise ValueError(f"dx_m = {dx_m} must be > 0 and at most half the shortest "
                             f"wavelength ({wl_min:g} m)")
        self.spectrum = spectrum
        self.band_m = (float(wl_min), float(wl_max))
        self.dx = float(dx_m if dx_m is not None else min(0.05, wl_min / 40.0))
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        rng = np.random.default_rng(ss)
        edges = np.exp(np.linspace(math.log(1 / wl_max), math.log(1 / wl_min), n_harmonics + 1))
        u = rng.random(n_harmonics)
        self.freq = edges[:-1] + u * np.diff(edges)
        self.amp = scale * np.sqrt(2.0 * spectrum.density(self.freq) * np.diff(edges))
        self.phase = rng.uniform(0.0, 2 * math.pi, n_harmonics)
        self._sub = None

    @property
    def target_rms(self) -> float:
        """sqrt(sum a_k^2 / 2): the expected RMS of this draw's harmonic set (m)."""
        return float(np.sqrt(0.5 * np.sum(self.amp**2)))

    def on_grid(self, i0: int, n: int) -> np.ndarray:
        """Elevation (m) at absolute grid points x_j = j dx, j = i0 .. i0 + n - 1."""
        out = np.empty(int(n))
        if self._sub is None:  # the within-row phasors, once per profile
            self._sub = _sub_phasors(self.freq, self.dx)
        _evaluate(self.amp, self.freq, self.phase, self.dx, *self._sub, int(i0), int(n), out)
        return out

    def sample(self, x_start_m: float, length_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(x, z) on the absolute grid covering [x_start, x_start + length]."""
        if not (math.isfinite(x_start_m) and math.isfinite(length_m) and length_m >= 0):
            raise ValueError(f"sample({x_start_m}, {length_m}): needs a finite start and a "
                             f"length >= 0 m")
        i0 = int(math.floor(x_start_m / self.dx))
        n = int(math.ceil((x_start_m + length_m) / self.dx)) - i0 + 1
        return (i0 + np.arange(n)) * self.dx, self.on_grid(i0, n)


def random_profile(spectrum: str | Spectrum, length_m: float, seed=0, component="vertical",
                   cls: int | None = None, band_m=None, **kw) -> tuple[np.ndarray, np.ndarray]:
    """(distance m, elevation m) of one component over [0, length_m]."""
    spec = spectrum if isinstance(spectrum, Spectrum) else get_spectrum(spectrum, component, cls)
    return RandomProfile(spec, band_m=band_m, seed=seed, **kw).sample(0.0, length_m)


def random_rails(spectrum: str, length_m: float, seed=0, cls: int | None = None, band_m=None,
                 **kw) -> dict:
    """Left/right rail geometry from the spectrum's components, drawn with independent phases.

    z_L = z_v + z_c / 2, z_R = z_v - z_c / 2 (vertical, c = cross-level height difference);
    y_L = y_a + y_g / 2, y_R = y_a - y_g / 2 (lateral, g = gauge). The Chinese trunk-line
    spectrum defines left and right vertical and alignment directly (gauge: none).
    Returns a dict of arrays on one grid: ``x`` and the components and rails.
    Each component's phases come from its own child of ``SeedSequence(seed)``, in a fixed
    order, so a component's samples do not depend on which others are drawn.
    """
    root = np.random.SeedSequence(seed)
    if spectrum == "china_trunk":
        names = ("vertical_left", "vertical_right", "alignment_left", "alignment_right",
                 "cross_level")
    else:
        names = COMPONENTS
    children = root.spawn(len(names))
    comps = {}
    x = None
    for name, child in zip(names, children, strict=True):
        spec = get_spectrum(spectrum, name, cls)
        dx_m = kw.pop("dx_m", None)
        gen = RandomProfile(spec, band_m=band_m, seed=child,
                            dx_m=dx_m if dx_m is not None else min(
                                0.05, (band_m or spec.band_m)[0] / 40), **kw)
        kw["dx_m"] = gen.dx
        x, comps[name] = gen.sample(0.0, length_m)
    out = {"x": x, **comps}
    if spectrum == "china_trunk":
        out["vertical_left_rail"] = comps["vertical_left"]
        out["vertical_right_rail"] = comps["vertical_right"]
        out["lateral_left_rail"] = comps["alignment_left"]
        out["lateral_right_rail"] = comps["alignment_right"]
    else:
        out["vertical_left_rail"] = comps["vertical"] + 0.5 * comps["cross_level"]
        out["vertical_right_rail"] = comps["vertical"] - 0.5 * comps["cross_level"]
        out["lateral_left_rail"] = comps["alignment"] + 0.5 * comps["gauge"]
        out["lateral_right_rail"] = comps["alignment"] - 0.5 * comps["gauge"]
    return out


def compose_rails(vertical, alignment, cross_level, gauge) -> dict:
    """Left/right rail geometry (user convention) from the four track-geometry components.

    Axes: x forward, y lateral positive towards the RIGHT rail, vertical positive UP (the
    models' internal frame is Zhai's right-handed x forward, y right, z down; only the sign
    of the vertical quantities differs). Components (m): ``vertical`` profile z_v,
    ``alignment`` y_a, ``cross_level`` c = z_L - z_R (positive: left rail higher, the sense
    of a positive roll about +x in Zhai's frame), ``gauge`` g (positive: widening, the rails
    move apart). Rails::

        z_L = z_v + c/2,   z_R = z_v - c/2,   y_L = y_a - g/2,   y_R = y_a + g/2

    so that z_L - z_R = c and y_R - y_L = g. (:func:`random_rails` predates this and writes
    y_L = y_a + g/2, i.e. lateral positive towards the left rail; for random components with
    independent phases the two agree in distribution.) Returns a dict with
    ``left_vertical_m``, ``right_vertical_m``, ``left_lateral_m``, ``right_lateral_m``.
    """
    zv, ya, c, g = (np.asarray(a, float) for a in (vertical, alignment, cross_level, gauge))
    return {"left_vertical_m": zv + 0.5 * c, "right_vertical_m": zv - 0.5 * c,
            "left_lateral_m": ya - 0.5 * g, "right_lateral_m": ya + 0.5 * g}
