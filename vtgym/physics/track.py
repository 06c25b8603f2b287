"""Track models assembled into one generic linear structure the kernel integrates.

Every track type here is the same thing to the integrator:

* a modal Euler-Bernoulli rail (mass-normalised modes, modal stiffness ``omega_k^2``,
  no internal damping), on a ring (periodic Fourier modes, the tracking window) or a
  simply supported span (sine modes, a long fixed track);
* discrete rail supports ("pads": rail pads, fasteners) at positions ``pad_x``, each a
  spring-damper between the rail at ``pad_x`` and a linear combination of substructure
  DOFs (a sleeper, or the modes of a slab evaluated under the fastener);
* a linear substructure with diagonal mass and sparse (CSR) stiffness and damping
  (sleepers, shear-coupled ballast blocks, subgrade springs; or slab modes on CA mortar).

So a new track type is a new builder function, not a new kernel. Track gravity is left out:
track displacements are measured from the track's own static position under its own weight.
Internal sign convention: displacements positive DOWN (Zhai's book).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import BallastedTrackConfig, ConfigError, RigidTrackConfig, SlabTrackConfig
from ..runtime import ProcessCache

ELEM_OTHER, ELEM_UNDER_SLEEPER, ELEM_FOUNDATION = 0, 1, 2

RAIL_BASIS_RING = 0  # periodic: Y_0 = 1/sqrt(mL), then cos/sin pairs (2 pi k x / L)
RAIL_BASIS_SPAN = 1  # simply supported: Y_k = sqrt(2/(mL)) sin(k pi x / L)


@dataclass
class TrackSystem:
    """Arrays describing a track for the kernel (all float64/int64, contiguous)."""

    kind: str
    length_m: float  # modelled rail length (ring circumference or span)
    basis: int  # RAIL_BASIS_RING or RAIL_BASIS_SPAN
    rail_mass_per_m: float
    n_harmonics: int  # ring: number of cos/sin pairs K; span: number of sine modes
    mode_omega2: np.ndarray  # (n_modes,) modal stiffness per unit modal mass
    pad_x: np.ndarray  # (n_pads,) support positions along the modelled rail
    pad_k: np.ndarray  # (n_pads,) N/m
    pad_c: np.ndarray  # (n_pads,) N s/m
    pad_phi: np.ndarray  # (n_pads, n_modes) rail mode shapes at the pads
    pad_sub_ptr: np.ndarray  # CSR rows: which substructure DOFs each pad rests on
    pad_sub_idx: np.ndarray
    pad_sub_coef: np.ndarray
    sub_mass: np.ndarray  # (n_sub,) kg, or 1 for mass-normalised slab modes
    # substructure elements: spring-dampers between DOFs elem_i and elem_j (-1: ground)
    elem_i: np.ndarray
    elem_j: np.ndarray
    elem_k: np.ndarray  # N/m (per unit modal mass for slab modes)
    elem_c: np.ndarray  # N s/m
    elem_owner: np.ndarray  # support (pad) index the element sits under, -1: none
    elem_kind: np.ndarray  # ELEM_OTHER, ELEM_UNDER_SLEEPER (may open a gap), ELEM_FOUNDATION
    sub_labels: list  # human-readable name of each substructure DOF
    support_spacing_m: float
    rail_ei: float
    period_m: float = 0.0  # structural period along the track (bay or slab length)

    @property
    def n_modes(self) -> int:
        return int(self.mode_omega2.shape[0])

    @property
    def n_pads(self) -> int:
        return int(self.pad_x.shape[0])

    @property
    def n_sub(self) -> int:
        return int(self.sub_mass.shape[0])

    def mode_shapes(self, x) -> np.ndarray:
        """Rail mode shapes at positions ``x`` (any shape) -> (..., n_modes)."""
        return rail_mode_shapes(np.asarray(x, float), self.basis, self.n_harmonics,
                                self.length_m, self.rail_mass_per_m)


# --------------------------------------------------------------------------- rail basis
def rail_mode_shapes(x, basis, n_harmonics, length, mass_per_m):
    x = np.asarray(x, float)
    if basis == RAIL_BASIS_RING:
        k = np.arange(1, n_harmonics + 1)
        th = 2 * np.pi * np.multiply.outer(x, k) / length
        out = np.empty(x.shape + (2 * n_harmonics + 1,))
        out[..., 0] = 1.0 / math.sqrt(mass_per_m * length)
        a = math.sqrt(2.0 / (mass_per_m * length))
        out[..., 1::2] = a * np.cos(th)
        out[..., 2::2] = a * np.sin(th)
        return out
    k = np.arange(1, n_harmonics + 1)
    return math.sqrt(2.0 / (mass_per_m * length)) * np.sin(np.pi * np.multiply.outer(x, k) / length)


def _rail_modes(basis, n_harmonics, length, ei, m):
    if basis == RAIL_BASIS_RING:
        k = np.arange(1, n_harmonics + 1)
        kappa = 2 * np.pi * k / length
        w2 = np.zeros(2 * n_harmonics + 1)
        w2[1::2] = ei / m * kappa**4
        w2[2::2] = ei / m * kappa**4
        return w2
    kappa = np.pi * np.arange(1, n_harmonics + 1) / length
    return ei / m * kappa**4


def n_harmonics_for(length: float, basis: int, half_wavelength: float) -> int:
    """Mode count so that the shortest modal half-wavelength is at most ``half_wavelength``.

    Ring: harmonic K has wavelength L/K, so K = ceil(L / (2 h)) (2K + 1 modes).
    Span: sine mode k has half-wavelength L/k, so k = ceil(L / h).
    """
    if basis == RAIL_BASIS_RING:
        return int(math.ceil(length / (2 * half_wavelength) - 1e-9))
    return int(math.ceil(length / half_wavelength - 1e-9))


# --------------------------------------------------------------------------- CSR helper
class _Elements:
    """Substructure element list (the kernel loops it once per step)."""

    def __init__(self):
        self.rows = []

    def spring(self, i, j, k, c, owner=-1, kind=ELEM_OTHER):
        """Spring-damper (k, c) between DOFs i and j (j = -1: to ground)."""
        self.rows.append((i, j, k, c, owner, kind))

    def arrays(self) -> dict:
        cols = list(zip(*self.rows, strict=True)) if self.rows else [()] * 6
        return {"elem_i": np.array(cols[0], np.int64), "elem_j": np.array(cols[1], np.int64),
                "elem_k": np.array(cols[2], float), "elem_c": np.array(cols[3], float),
                "elem_owner": np.array(cols[4], np.int64),
                "elem_kind": np.array(cols[5], np.int64)}


# --------------------------------------------------------------------------- builders
def build_track(cfg, length_target_m: float, basis: int, half_wavelength: float | None,
                ) -> TrackSystem:
    """Assemble ``cfg`` over at least ``length_target_m`` of rail."""
    if isinstance(cfg, BallastedTrackConfig):
        return _build_ballasted(cfg, length_target_m, basis, half_wavelength)
    if isinstance(cfg, SlabTrackConfig):
        return _build_slab(cfg, length_target_m, basis, half_wavelength)
    if isinstance(cfg, RigidTrackConfig):
        return _build_rigid(length_target_m)
    raise ConfigError(f"unsupported track config {type(cfg).__name__}")


def _rail_part(cfg, n_supports, spacing, basis, half_wavelength):
    length = n_supports * spacing
    h = spacing if half_wavelength is None else half_wavelength
    nh = n_harmonics_for(length, basis, h)
    ei = cfg.rail_youngs_modulus_Pa * cfg.rail_second_moment_m4
    m = cfg.rail_mass_per_m_kg
    w2 = _rail_modes(basis, nh, length, ei, m)
    # supports sit at mid-positions of their spacing; on a span they avoid the pinned ends
    pad_x = (np.arange(n_supports) + 0.5) * spacing
    phi = np.ascontiguousarray(rail_mode_shapes(pad_x, basis, nh, length, m))
    return length, nh, ei, m, w2, pad_x, phi


def _build_ballasted(cfg: BallastedTrackConfig, length_target, basis, half_wavelength):
    ls = cfg.sleeper_spacing_m
    ns = int(math.ceil(length_target / ls - 1e-9))
    length, nh, ei, m, w2, pad_x, phi = _rail_part(cfg, ns, ls, basis, half_wavelength)
    # substructure DOFs: sleeper i -> i, ballast block i -> ns + i
    el = _Elements()
    for i in range(ns):
        s, b = i, ns + i
        el.spring(s, b, cfg.ballast_stiffness_N_per_m, cfg.ballast_damping_Ns_per_m, i,
                  ELEM_UNDER_SLEEPER)
        el.spring(b, -1, cfg.subgrade_stiffness_N_per_m, cfg.subgrade_damping_Ns_per_m, i,
                  ELEM_FOUNDATION)
        # shear coupling to the next block; on a ring the last block meets the first
        nxt = i + 1 if i + 1 < ns else (0 if basis == RAIL_BASIS_RING else -2)
        if nxt >= 0:
            el.spring(b, ns + nxt, cfg.ballast_shear_stiffness_N_per_m,
                      cfg.ballast_shear_damping_Ns_per_m)
    mass = np.concatenate([np.full(ns, cfg.sleeper_mass_kg), np.full(ns, cfg.ballast_mass_kg)])
    pad_ptr = np.arange(ns + 1, dtype=np.int64)
    labels = [f"sleeper[{i}]" for i in range(ns)] + [f"ballast[{i}]" for i in range(ns)]
    return TrackSystem(
        kind="ballasted", length_m=length, basis=basis, rail_mass_per_m=m, n_harmonics=nh,
        mode_omega2=w2, pad_x=pad_x, pad_k=np.full(ns, cfg.pad_stiffness_N_per_m),
        pad_c=np.full(ns, cfg.pad_damping_Ns_per_m), pad_phi=phi, pad_sub_ptr=pad_ptr,
        pad_sub_idx=np.arange(ns, dtype=np.int64), pad_sub_coef=np.ones(ns), sub_mass=mass,
        **el.arrays(),
        sub_labels=labels, support_spacing_m=ls, rail_ei=ei, period_m=ls)


# free-free beam roots beta_n L (n = 1, 2, ...)
_FREE_FREE_BETA_L = [4.730040745, 7.853204624, 10.99560784, 14.13716549, 17.27875966,
                     20.42035225, 23.56194490, 26.70353756, 29.84513021, 32.98672286]


def free_free_modes(x, length, mass_per_m, n_flexural):
    """Mass-normalised free-free beam modes at x in [0, L]: bounce, pitch, flexural...

    Returns (shapes (len(x), 2 + n_flexural), beta_L (n_flexural,)).
    """
    x = np.asarray(x, float)
    shapes = [np.full_like(x, 1.0 / math.sqrt(mass_per_m * length)),
              math.sqrt(12.0 / (mass_per_m * length**3)) * (x - length / 2)]
    # normalise each flexural mode numerically on a fine grid (Simpson)
    grid = np.linspace(0.0, length, 2001)
    for bl in _FREE_FREE_BETA_L[:n_flexural]:
        beta = bl / length
        sigma = (math.cosh(bl) - math.cos(bl)) / (math.sinh(bl) - math.sin(bl))

        def shape(s, beta=beta, sigma=sigma):
            return (np.cosh(beta * s) + np.cos(beta * s)
                    - sigma * (np.sinh(beta * s) + np.sin(beta * s)))

        g = shape(grid) ** 2
        h = grid[1] - grid[0]
        integral = h / 3 * (g[0] + g[-1] + 4 * g[1:-1:2].sum() + 2 * g[2:-1:2].sum())
        shapes.append(shape(x) / math.sqrt(mass_per_m * integral))
    return np.stack(shapes, axis=-1), np.array(_FREE_FREE_BETA_L[:n_flexural])


def _build_slab(cfg: SlabTrackConfig, length_target, basis, half_wavelength):
    ls = cfg.fastener_spacing_m
    nf = int(cfg.fasteners_per_slab)
    n_slabs = int(math.ceil(length_target / (nf * ls) - 1e-9))
    n_pads = n_slabs * nf
    length, nh, ei, m, w2, pad_x, phi = _rail_part(cfg, n_pads, ls, basis, half_wavelength)
    slab_len = nf * ls
    width = cfg.slab_width_m / 2.0  # per rail
    m_slab = cfg.slab_density_kg_per_m3 * width * cfg.slab_thickness_m  # kg per m
    ei_slab = cfg.slab_youngs_modulus_Pa * width * cfg.slab_thickness_m**3 / 12.0
    k_ca = cfg.ca_mortar_stiffness_N_per_m3 * width  # N/m per m of slab
    c_ca = cfg.ca_mortar_damping_Ns_per_m3 * width
    nfl = int(cfg.slab_flexural_modes)
    n_sm = 2 + nfl
    local_x = (np.arange(nf) + 0.5) * ls
    shapes, beta_l = free_free_modes(local_x, slab_len, m_slab, nfl)
    # Mass-normalised modes of a uniform beam on a uniform elastic layer stay uncoupled:
    # int k_ca phi_m phi_n dx = (k_ca / m_slab) delta_mn. So the slab's modal stiffness is
    # diagonal: EI beta^4 / m (flexural) + k_ca / m, and damping c_ca / m.
    flex_w2 = np.concatenate([[0.0, 0.0], ei_slab * (beta_l / slab_len) ** 4 / m_slab])
    n_sub = n_slabs * n_sm
    el = _Elements()
    pad_ptr, pad_idx, pad_coef = [0], [], []
    labels = []
    for s in range(n_slabs):
        for j in range(n_sm):
            d = s * n_sm + j
            el.spring(d, -1, flex_w2[j] + k_ca / m_slab, c_ca / m_slab)
            labels.append(f"slab[{s}].mode[{j}]")
        for f in range(nf):
            for j in range(n_sm):
                pad_idx.append(s * n_sm + j)
                pad_coef.append(shapes[f, j])
            pad_ptr.append(len(pad_idx))
    return TrackSystem(
        kind="slab", length_m=length, basis=basis, rail_mass_per_m=m, n_harmonics=nh,
        mode_omega2=w2, pad_x=pad_x, pad_k=np.full(n_pads, cfg.fastener_stiffness_N_per_m),
        pad_c=np.full(n_pads, cfg.fastener_damping_Ns_per_m), pad_phi=phi,
        pad_sub_ptr=np.array(pad_ptr, np.int64), pad_sub_idx=np.array(pad_idx, np.int64),
        pad_sub_coef=np.array(pad_coef, float), sub_mass=np.ones(n_sub),
        **el.arrays(),
        sub_labels=labels, support_spacing_m=ls, rail_ei=ei, period_m=slab_len)


def _build_rigid(length_target):
    z_i = np.zeros(0, np.int64)
    z_f = np.zeros(0)
    return TrackSystem(
        kind="rigid", length_m=max(length_target, 1.0), basis=RAIL_BASIS_RING,
        rail_mass_per_m=1.0, n_harmonics=0, mode_omega2=np.zeros(0), pad_x=z_f, pad_k=z_f,
        pad_c=z_f, pad_phi=np.zeros((0, 0)), pad_sub_ptr=np.zeros(1, np.int64),
        pad_sub_idx=z_i, pad_sub_coef=z_f, sub_mass=z_f, **_Elements().arrays(),
        sub_labels=[], support_spacing_m=0.6,
        rail_ei=0.0, period_m=0.6)


# --------------------------------------------------------------------------- statics
def track_matrices(tr: TrackSystem):
    """Mass (diagonal, as a vector), stiffness and damping of the track alone.

    DOFs [rail modes, substructure]; assembled here from the element lists (numpy),
    independently of the compiled kernel.
    """
    nm, ns = tr.n_modes, tr.n_sub
    B = np.zeros((tr.n_pads, ns))  # substructure displacement under pad p
    for p in range(tr.n_pads):
        for e in range(tr.pad_sub_ptr[p], tr.pad_sub_ptr[p + 1]):
            B[p, tr.pad_sub_idx[e]] += tr.pad_sub_coef[e]
    D = np.hstack([tr.pad_phi, -B])  # pad compression per DOF
    mats = []
    for pad_vals, val, modal in ((tr.pad_k, tr.elem_k, tr.mode_omega2),
                                 (tr.pad_c, tr.elem_c, np.zeros(nm))):
        Mx = np.zeros((nm + ns, nm + ns))
        Mx[:nm, :nm] = np.diag(modal)
        Mx += D.T @ (pad_vals[:, None] * D)
        # slab modes have unit modal mass, so their omega^2 "springs" are stiffnesses
        for i, j, v in zip(tr.elem_i, tr.elem_j, val, strict=True):
            Mx[nm + i, nm + i] += v
            if j >= 0:
                Mx[nm + j, nm + j] += v
                Mx[nm + i, nm + j] -= v
                Mx[nm + j, nm + i] -= v
        mats.append(Mx)
    mass = np.concatenate([np.ones(nm), tr.sub_mass])
    return mass, mats[0], mats[1]


def stiffness_matrix(tr: TrackSystem) -> np.ndarray:
    """Static stiffness of the track alone (see :func:`track_matrices`)."""
    return track_matrices(tr)[1]


def point_receptance(tr: TrackSystem, s: float, freq_hz) -> np.ndarray:
    """Rail receptance (m/N, complex) at s for a harmonic force at s, per frequency."""
    mass, Kt, Ct = track_matrices(tr)
    Y = np.zeros(Kt.shape[0])
    Y[: tr.n_modes] = tr.mode_shapes(np.array([s]))[0]
    out = []
    for f in np.atleast_1d(freq_hz):
        w = 2 * np.pi * f
        out.append(Y @ np.linalg.solve(Kt - w * w * np.diag(mass) + 1j * w * Ct, Y))
    return np.array(out)


def point_flexibility(tr: TrackSystem, s) -> np.ndarray:
    """Static rail deflection at s under a unit load at s (m/N), for each s."""
    s = np.atleast_1d(np.asarray(s, float))
    Kt = stiffness_matrix(tr)
    Y = tr.mode_shapes(s)  # (n, nm)
    rhs = np.zeros((Kt.shape[0], s.size))
    rhs[: tr.n_modes] = Y.T
    sol = np.linalg.solve(Kt, rhs)
    return np.einsum("ij,ji->i", Y, sol[: tr.n_modes])


def residual_flexibility_table(cfg, tr: TrackSystem, points_per_bay: int = 32,
                               fine_half_wavelength: float | None = None) -> np.ndarray:
    """Static flexibility of the rail modes that ``tr`` truncates, over one structural period.

    The truncated modal rail is too stiff between supports (it cannot bend there), which
    removes most of the sleeper-passing response unless the shortest half-wavelength is well
    below the support spacing, and such modes need a much smaller time step. Those short
    modes respond quasi-statically in the frequency range of interest, so their effect is
    put back as a residual flexibility r(s) = a_fine(s) - a_model(s) in series with the Hertz
    spring (static correction of modal truncation). ``table[j]`` is r at
    s = s0 + j * period / (n - 1), s0 a multiple of ``tr.period_m`` (a sleeper bay, or a
    whole slab, whose bays differ) near the middle of the modelled length.
    """
    if tr.kind == "rigid" or tr.n_pads == 0:
        return np.zeros(0)
    # a pure function of the track's config and its modal truncation: kept per process (a
    # fine track's statics, ~12 ms of a default model's construction)
    key = (repr(cfg), float(tr.length_m), int(tr.basis), int(tr.n_modes),
           int(points_per_bay), fine_half_wavelength)
    return RESIDUAL_TABLES.get(key, lambda: _residual_flexibility_table(
        cfg, tr, points_per_bay, fine_half_wavelength)).copy()


RESIDUAL_TABLES = ProcessCache(32)


def _residual_flexibility_table(cfg, tr, points_per_bay, fine_half_wavelength):
    ls = tr.support_spacing_m
    h_fine = fine_half_wavelength or min(0.1, ls / 6.0)
    fine = build_track(cfg, tr.length_m - 1e-9, tr.basis, h_fine)
    if fine.n_modes <= tr.n_modes:
        return np.zeros(0)
    period = tr.period_m
    n_bays = max(1, int(round(period / ls)))
    s0 = period * math.floor(0.5 * tr.length_m / period)
    s = s0 + period * np.linspace(0.0, 1.0, n_bays * points_per_bay + 1)
    r = point_flexibility(fine, s) - point_flexibility(tr, s)
    return np.maximum(r, 0.0)


# --------------------------------------------------------------------------- substructure
MAX_DIAGONALS = 16


def substructure_diagonals(n_sub: int, i, j, k, c, max_diagonals: int = MAX_DIAGONALS):
    """The substructure's spring-dampers (element e between DOFs i[e] and j[e], j = -1:
    ground) as diagonals of their assembled stiffness and damping matrices: (offsets (D,),
    K (D, n_sub), C (D, n_sub)) with ``K[d, r]`` the entry (r, r + offsets[d]), so the
    elastic forces are ``-sum_d K[d, r] X[r + offsets[d]]`` (+ the same of C and V).

    A track's substructure couples each DOF to a few neighbours at fixed index distances
    (sleeper - ballast block, ballast - ballast shear, the ring's wrap), so a handful of
    contiguous multiply-adds replace the element loop's gathers and scatters. Empty
    (D = 0) when the couplings spread over more than ``max_diagonals`` distances: the
    kernels then loop over the elements."""
    i, j = np.asarray(i, np.int64), np.asarray(j, np.int64)
    pair = j >= 0
    n_el = i.size
    ptr = np.zeros(n_el + 1, np.int64)
    ptr[1:] = np.cumsum(1 + pair)
    idx = np.empty(ptr[-1], np.int64)
    coef = np.empty(ptr[-1])
    idx[ptr[:-1]] = i
    coef[ptr[:-1]] = 1.0
    idx[ptr[:-1][pair] + 1] = j[pair]
    coef[ptr[:-1][pair] + 1] = -1.0
    return element_diagonals(n_sub, ptr, idx, coef, k, c, max_diagonals)


def diagonal_spans(offsets: np.ndarray, K: np.ndarray, C: np.ndarray) -> np.ndarray:
    """(n_diagonals, 2): the rows [lo, hi) that hold diagonal d's nonzero entries (of K or
    C), inside the rows its offset leaves (lo = hi: none). The kernels' banded product
    runs over these alone: on the ballasted ring the sleepers' shear (offset +-1) couples
    half the DOFs and the ring's closure (+-67) one pair, 57 % of the full diagonals'
    length."""
    n_sub = K.shape[1] if K.ndim == 2 else 0
    spans = np.zeros((len(offsets), 2), np.int64)
    for d, o in enumerate(offsets):
        rows = np.flatnonzero((K[d] != 0.0) | (C[d] != 0.0))
        rows = rows[(rows >= max(0, -o)) & (rows < min(n_sub, n_sub - o))]
        if rows.size:
            spans[d] = rows[0], rows[-1] + 1
    return spans


def element_diagonals(n_sub: int, ptr, idx, coef, k, c, max_diagonals: int = MAX_DIAGONALS):
    """:func:`substructure_diagonals` of elements whose deformation is a combination of
    DOFs (CSR: element e's deformation ``sum coef[q] X[idx[q]]`` over q in
    ``ptr[e]:ptr[e+1]``; its force k_e d + c_e d' acts back through the same coefficients):
    the assembled K = sum_e k_e c_e c_e^T, and C likewise."""
    ptr, idx = np.asarray(ptr, np.int64), np.asarray(idx, np.int64)
    coef, k, c = np.asarray(coef, float), np.asarray(k, float), np.asarray(c, float)
    empty = np.zeros(0, np.int64), np.zeros((0, n_sub)), np.zeros((0, n_sub))
    if k.size == 0 or n_sub == 0:
        return empty
    # every element's m x m entry pairs (a, b), element by element and row-major within
    # one (one set of array operations, not a loop over the elements)
    m = np.diff(ptr[:k.size + 1])
    element = np.repeat(np.arange(k.size), m * m)
    first_pair = np.concatenate([[0], np.cumsum(m * m)[:-1]])
    pair = np.arange(element.size) - first_pair[element]
    a = ptr[element] + pair // m[element]
    b = ptr[element] + pair % m[element]
    rows, cols = idx[a], idx[b]
    outer = coef[a] * coef[b]
    kv, cv = k[element] * outer, c[element] * outer
    offsets = np.unique(cols - rows)
    if offsets.size > max_diagonals:
        return empty
    d = np.searchsorted(offsets, cols - rows)
    K = np.zeros((offsets.size, n_sub))
    C = np.zeros((offsets.size, n_sub))
    np.add.at(K, (d, rows), kv)
    np.add.at(C, (d, rows), cv)
    return offsets.astype(np.int64), K, C


# --------------------------------------------------------------------------- pad <-> mode
@dataclass(frozen=True)
class PadModeFolding:
    """The pad <-> rail-mode projections with the symmetry of uniformly spaced supports.

    The supports sit at s_p = (p + 1/2) L / N, so the rail's mode shapes at the pads are
    cos/sin (ring) or sin (span) harmonics sampled on a symmetric grid. On the ring the
    reflection p -> N-1-p (theta -> 2 pi - theta) keeps every cosine and flips every sine, and
    p -> N/2-1-p (theta -> pi - theta) multiplies harmonic j by +-(-1)^j; on the span
    p -> N-1-p multiplies sin mode j by (-1)^(j+1). These are the first radix-2 stages of a
    real discrete Fourier transform: a group of ``K`` mirror-image pads shares one row of
    ``block`` up to the signs of ``K`` mode classes, so each projection costs N M / K
    multiply-adds instead of N M (K = 4 on a ring with N divisible by 4, 2 on a span or a
    ring with N even, 1 otherwise: the dense product). What remains is a dense DFT on the
    odd part of N, which no FFT makes cheaper at these sizes (the default ring's 68 = 4 x 17
    supports): the dense form vectorises, a radix-17 butterfly does not. Measured on the
    default ring (one core, the Xeon): the dense pad loop 1.54 us, the 4-class fold with
    short per-class loops 2.6 us, the fold with the classes as SIMD lanes (:meth:`lanes`,
    what the kernels use) 0.99 us, which became vector instructions only with
    :mod:`vtgym.physics.lanes` (numba leaves LLVM's SLP vectoriser off). Whatever the pads'
    individual stiffness, damping or defects: only their positions enter.

    ``rows[g, m]``: the pad of image m of group g; ``sign[m, c]``: the sign of class c there;
    ``perm[i]``: the mode index of class-ordered column i; class c spans columns
    ``class_ptr[c]:class_ptr[c + 1]``; ``block`` (G, M): the mode shapes at image 0.
    """

    rows: np.ndarray
    sign: np.ndarray
    perm: np.ndarray
    class_ptr: np.ndarray
    block: np.ndarray

    @property
    def level(self) -> int:
        return int(self.sign.shape[0]).bit_length() - 1

    def lanes(self) -> tuple[np.ndarray, np.ndarray]:
        """The compiled kernels' layout of a 4-class fold: (idx4 (L, 4), block4 (G, L, 4))
        with the classes side by side in the last axis (one SIMD lane each, padded to the
        longest class L with index -1 and zero shapes), so each group's four class sums
        are L four-wide multiply-adds with no reduction across lanes. Empty (L = 0, G = 0)
        unless the fold has exactly 4 classes: the kernels then use the dense product,
        which vectorises over the modes and is faster than a 1- or 2-class fold."""
        if self.sign.shape[1] != 4:
            return np.full((0, 4), -1, np.int64), np.zeros((0, 0, 4))
        n_per = np.diff(self.class_ptr)
        L = int(n_per.max())
        idx4 = np.full((L, 4), -1, np.int64)
        block4 = np.zeros((self.rows.shape[0], L, 4))
        for c in range(4):
            lo, hi = self.class_ptr[c], self.class_ptr[c + 1]
            idx4[:hi - lo, c] = self.perm[lo:hi]
            block4[:, :hi - lo, c] = self.block[:, lo:hi]
        return idx4, block4

    def dense(self) -> np.ndarray:
        """The full (N, M) pad mode-shape matrix it stands for."""
        G, Kc = self.rows.shape
        out = np.zeros((G * Kc, self.perm.shape[0]))
        for c in range(Kc):
            cols = self.perm[self.class_ptr[c]:self.class_ptr[c + 1]]
            blk = self.block[:, self.class_ptr[c]:self.class_ptr[c + 1]]
            for m in range(Kc):
                out[np.ix_(self.rows[:, m], cols)] = self.sign[m, c] * blk
        return out


def _dense_folding(phi) -> PadModeFolding:
    n, m = phi.shape
    return PadModeFolding(np.arange(n, dtype=np.int64)[:, None], np.ones((1, 1)),
                          np.arange(m, dtype=np.int64), np.array([0, m], np.int64),
                          np.ascontiguousarray(phi))


def fold_pad_modes(phi, basis: int, max_level: int = 2) -> PadModeFolding:
    """The deepest valid :class:`PadModeFolding` of the (N, M) pad mode-shape matrix
    ``phi`` (level <= ``max_level``; 0 = dense). Each candidate is checked against ``phi``
    itself and a lower level taken if it does not reproduce it (e.g. supports that are not
    on the symmetric grid)."""
    phi = np.asarray(phi, float)
    n, m = phi.shape
    if basis == RAIL_BASIS_RING:
        # mode 0: the constant (cos, j = 0); 1 + 2k: cos j = k + 1; 2 + 2k: sin j = k + 1
        idx = np.arange(m)
        is_sin = (idx % 2 == 0) & (idx > 0)
        j = (idx + 1) // 2
    else:
        is_sin = np.ones(m, dtype=bool)
        j = np.arange(1, m + 1)
    candidates = []
    if basis == RAIL_BASIS_RING and n % 4 == 0 and n > 0:
        q, h = n // 4, n // 2
        p = np.arange(q)
        rows = np.stack([p, n - 1 - p, h - 1 - p, h + p], axis=1)
        # classes: cos even j, cos odd j, sin even j, sin odd j; images at theta,
        # 2 pi - theta, pi - theta, pi + theta
        cls = 2 * is_sin + (j % 2)
        sign = np.array([[1, 1, 1, 1], [1, 1, -1, -1], [1, -1, -1, 1], [1, -1, 1, -1]], float)
        candidates.append((2, rows, cls, sign))
    if n % 2 == 0 and n > 0:
        p = np.arange(n // 2)
        rows = np.stack([p, n - 1 - p], axis=1)
        if basis == RAIL_BASIS_RING:
            cls = is_sin.astype(int)  # cos symmetric, sin antisymmetric
        else:
            cls = (j % 2 == 0).astype(int)  # sin j: (-1)^(j + 1)
        candidates.append((1, rows, cls, np.array([[1, 1], [1, -1]], float)))
    for level, rows, cls, sign in candidates:
        if level > max_level:
            continue
        perm = np.argsort(cls, kind="stable").astype(np.int64)
        ptr = np.searchsorted(cls[perm], np.arange(sign.shape[1] + 1)).astype(np.int64)
        fold = PadModeFolding(rows.astype(np.int64), sign, perm, ptr,
                              np.ascontiguousarray(phi[rows[:, 0]][:, perm]))
        scale = max(float(np.max(np.abs(phi))), 1e-300)
        if np.max(np.abs(fold.dense() - phi)) <= 1e-9 * scale:
            return fold
    return _dense_folding(phi)
