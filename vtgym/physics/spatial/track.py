"""The track of Zhai's spatial model: two modal rails (vertical, lateral, torsion) on
fasteners, on rigid sleepers over shear-coupled ballast blocks, or on slabs on CA mortar.

Everything the kernel needs is flat arrays in :class:`SpatialTrackSystem`, so one compiled
loop over the fastener springs (O(springs * modes)) and one over the substructure elements
evaluate the track's forces. Track gravity is left out (displacements from the track's own
static position), as in the vertical model (:mod:`vtgym.physics.track`, whose helpers this
module reuses).

Axes and signs (internal, as in the kernels)
--------------------------------------------
x along the track in the running direction, y lateral positive towards the RIGHT rail,
z vertical positive DOWN; rotations about x (rail torsion theta, sleeper/slab roll phi) by
the right-hand rule with (x, y, z) = (forward, right, down): a positive rotation moves the
+y side DOWN and a point ABOVE the axis towards +y. So a point of a body at lateral offset
e (towards +y) and height H above its axis moves by (dy, dz) = (y + H phi, z + e phi).
Rail 0 is the LEFT rail (centre at y = -a), rail 1 the RIGHT one (y = +a), a =
``rail_half_spacing_m``. A force (F_y, F_z) acting on a rail at lateral offset e from the
rail centre and height H above its shear centre has the generalised forces
(F_z, F_y, e F_z + H F_y) on the (vertical, lateral, torsion) families (a wheel on the rail
top: H = ``rail_head_above_shear_centre_m``).

Rail modes
----------
Each rail carries three families f (0 vertical bending E I_y, 1 lateral bending E I_z,
2 torsion G K) on one unnormalised basis b_k(s), the same for every family:

* ring (``basis`` 0, the tracking window): b_0 = 1/sqrt(2), b_{2j-1} = cos(2 pi j s/L),
  b_{2j} = sin(2 pi j s/L), j = 1..K (n_modes = 2K + 1);
* span (``basis`` 1, simply supported): b_{j-1} = sin(j pi s / L), j = 1..K (n_modes = K).

The mass-normalised shape of mode k of family f is ``family_norm[f] * b_k(s)`` with
family_norm = sqrt(2 / (mu_f L)), mu = (m, m, rho I_0) (kg/m, kg/m, kg m); so the vertical
family is exactly the vertical model's rail. Modal stiffness per unit modal mass
``mode_omega2[f, k]``: E I / m kappa^4 (bending), G K / (rho I_0) kappa^2 (torsion), kappa =
2 pi j / L (ring) or j pi / L (span); the ring's b_0 modes are rigid (omega^2 = 0).
Rail DOF index of (rail r, family f, mode k): ``(r * 3 + f) * n_modes + k``; the 6 n_modes
rail DOFs come first, then the ``n_sub`` substructure DOFs.

Fastener springs
----------------
At support p (position s_p = (p + 1/2) * ``support_spacing_m``) each rail has three
springs, spring index i = (p * 2 + r) * 3 + j: j = 0, 1 the two vertical pad springs at
e = -b, +b from the rail centre (b = ``pad_half_width_m``; each half the vertical set's pad
stiffness and damping), j = 2 the lateral spring at the rail foot, h =
``rail_shear_centre_above_pad_m`` below the shear centre. The rail side of spring i is

    u_rail_i = sum_f spring_coef[i, f] * family_norm[f] * sum_k pad_basis[p, k] q[r, f, k]

(coef (1, 0, e) vertical, (0, 1, -h) lateral), the substructure side
u_sub_i = sum_{e in ptr[i]..ptr[i+1]} spring_sub_coef[e] X_sub[spring_sub_idx[e]], the
spring's compression d_i = u_rail_i - u_sub_i (positive: the rail moves
down/right relative to its support), its force f_i = k_i d_i + c_i d_i'. It acts with
-f_i spring_coef[i, f] family_norm[f] pad_basis[p, k] on rail DOF (r, f, k) and with
+f_i spring_sub_coef[e] on substructure DOF spring_sub_idx[e]. ``spring_direction`` (0
vertical, 1 lateral) tells support defects which springs to scale.

Substructure
------------
``sub_mass`` (kg, kg m^2, or the modal masses of slab modes) and linear elements
e: d_e = sum_{m in ptr[e]..ptr[e+1]} elem_coef[m] X_sub[elem_idx[m]], force
f_e = elem_k[e] d_e + elem_c[e] d_e', acting with -elem_coef[m] f_e on each DOF it touches
(a spring to the ground has one term). ``elem_owner``: the support the element sits under
(-1: none); ``elem_kind``: 0 shear/other, 1 ballast under a sleeper (a hanging sleeper's gap
applies: d -> max(d - gap, 0)), 2 subgrade/mortar (foundation factor), 3 lateral ballast
resistance of a sleeper (scale it with the foundation factor too; never a gap).

* Ballasted: per support p five DOFs, index 5 p + (0 sleeper z, 1 sleeper y, 2 sleeper
  roll, 3 left block z, 4 right block z). One rigid sleeper (mass 2 x the vertical set's
  per-rail sleeper mass, roll inertia from the spatial set) under both rails; the fastener
  springs act at their own y on it (rail-seat y -+ a, plus the pad offset), the lateral ones
  at its axis (heights on the sleeper are left out). Under each rail seat (y = -+a) a block:
  ballast spring k_b between sleeper and block (kind 1), subgrade k_f under it (kind 2),
  shear k_w to the same rail's neighbouring blocks (kind 0; the ring closes) and to the other
  rail's block (kind 0; Zhai, Wang & Lin 2004, as in VTCM_simulation); lateral ballast
  resistance on the sleeper (kind 3).
* Slab: per slab n_per = 2 n_s + 2 DOFs (n_s = 2 + flexural modes): a_j (j < n_s, the
  vertical free-free modes of the WHOLE-width slab: bounce, pitch, flexural, unit modal
  mass), b_j (the roll/twist amplitudes of the same longitudinal shapes: the slab's
  cross-section stays straight, w(x, y) = sum_j phi_j(x) (a_j + y b_j); modal mass
  (W^2 + t^2)/12), then the rigid lateral y and yaw psi (mass, yaw inertia). Stiffness: the
  vertical model's slab per unit width (bending + CA mortar per area), for b_j times W^2/12,
  plus the St Venant twist G J int(theta'^2) (J = W t^3/3 (1 - 0.63 t / W), as rank-one
  elements); lateral/yaw on the CA layer's shear stiffness per area. Under symmetric loading
  the a_j reproduce the vertical model's half-width slab exactly.
* Rigid: no rail or substructure DOFs.

Residual flexibility
--------------------
``residual_flexibility`` (3, 3, n) (filled by :func:`build_spatial_track` with
``residual_flexibility=True``): entry [f, g, j] is the static rail displacement of family f
(vertical m, lateral m, twist rad; at the rail centre / shear centre) per unit generalised
force of family g (N, N, N m) at the same point s_j = s0 + j * period / (n - 1) of rail 0,
that the truncated short modes would add (fine minus modelled; see
:func:`residual_flexibility_table`). Put it in series with the wheel-rail springs as the
vertical kernel does (its [0, 0] row is the spatial analogue of the vertical table; for
rail 1 flip the sign of the [0, 1], [0, 2] entries and their transposes, the mirror). The
torsion entry is NOT negligible: the rail's torsional decay length on its fasteners
(about 0.3-0.5 m) is below a sleeper spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ...config import BallastedTrackConfig, ConfigError, RigidTrackConfig, SlabTrackConfig
from ...runtime import ProcessCache
from ..track import (
    _FREE_FREE_BETA_L,
    ELEM_FOUNDATION,
    ELEM_OTHER,
    ELEM_UNDER_SLEEPER,
    RAIL_BASIS_RING,
    RAIL_BASIS_SPAN,
    _rail_modes,
    free_free_modes,
    n_harmonics_for,
    rail_mode_shapes,
)
from ..vertical.kernels import _fill_mode_shapes

__all__ = [
    "SpatialTrackSystem", "build_spatial_track", "basis_values", "basis_matrix",
    "static_linear_system", "point_flexibility", "residual_flexibility_table",
    "FAMILY_VERTICAL", "FAMILY_LATERAL", "FAMILY_TORSION", "N_FAMILIES",
    "DIR_VERTICAL", "DIR_LATERAL", "ELEM_OTHER", "ELEM_UNDER_SLEEPER", "ELEM_FOUNDATION",
    "ELEM_LATERAL_BALLAST", "RAIL_BASIS_RING", "RAIL_BASIS_SPAN", "SPRINGS_PER_RAIL_SEAT",
    "BALLASTED_DOFS_PER_SUPPORT",
]

FAMILY_VERTICAL, FAMILY_LATERAL, FAMILY_TORSION = 0, 1, 2
N_FAMILIES = 3
DIR_VERTICAL, DIR_LATERAL = 0, 1
ELEM_LATERAL_BALLAST = 3
SPRINGS_PER_RAIL_SEAT = 3  # vertical at -b, vertical at +b, lateral
BALLASTED_DOFS_PER_SUPPORT = 5  # sleeper z, y, roll; left block z; right block z
SLEEPER_Z, SLEEPER_Y, SLEEPER_ROLL, BLOCK_LEFT, BLOCK_RIGHT = range(5)


@dataclass
class SpatialTrackSystem:
    """Flat arrays of the spatial track (all float64 / int64, C-contiguous); see the module
    doc for every index and sign convention."""

    kind: str  # "ballasted", "slab" or "rigid"
    length_m: float  # modelled rail length L (ring circumference or span)
    period_m: float  # structural period along the track (a sleeper bay or a whole slab)
    basis: int  # RAIL_BASIS_RING (0) or RAIL_BASIS_SPAN (1)
    n_harmonics: int  # ring: cos/sin pairs K (n_modes = 2K + 1); span: sine modes K
    support_spacing_m: float
    rail_half_spacing_m: float  # a: rail centres at y = -a (rail 0, left), +a (rail 1)
    pad_half_width_m: float  # b: vertical pad springs at -b, +b from the rail centre
    shear_centre_above_pad_m: float  # h: lateral pad spring h below the shear centre
    rail_head_above_shear_centre_m: float  # lever of a lateral wheel force on the torsion
    rail_mass_per_m: float  # kg/m
    rail_polar_inertia_kgm: float  # rho I_0, kg m
    mode_omega2: np.ndarray  # (3, n_modes) [vertical, lateral, torsion], per unit modal mass
    family_norm: np.ndarray  # (3,) physical mode shape = family_norm[f] * basis_k(s)
    pad_s: np.ndarray  # (n_pads,) support positions (p + 1/2) * spacing
    pad_basis: np.ndarray  # (n_pads, n_modes) unnormalised basis at the supports
    spring_rail: np.ndarray  # (n_springs,) 0 left, 1 right
    spring_pad: np.ndarray  # (n_springs,) support index p
    spring_direction: np.ndarray  # (n_springs,) 0 vertical, 1 lateral
    spring_coef: np.ndarray  # (n_springs, 3) rail-side coefficients per family
    spring_k: np.ndarray  # (n_springs,) N/m
    spring_c: np.ndarray  # (n_springs,) N s/m
    spring_sub_ptr: np.ndarray  # (n_springs + 1,) CSR rows: support side of each spring
    spring_sub_idx: np.ndarray
    spring_sub_coef: np.ndarray
    sub_mass: np.ndarray  # (n_sub,) kg, kg m^2, or modal masses
    sub_dof_names: list
    elem_ptr: np.ndarray  # (n_elem + 1,) CSR rows of the substructure elements
    elem_idx: np.ndarray
    elem_coef: np.ndarray
    elem_k: np.ndarray  # (n_elem,)
    elem_c: np.ndarray
    elem_owner: np.ndarray  # support index, -1: none
    elem_kind: np.ndarray  # 0 other/shear, 1 ballast under sleeper, 2 subgrade/mortar,
    #                        3 lateral ballast resistance
    residual_flexibility: np.ndarray = field(
        default_factory=lambda: np.zeros((3, 3, 0)))  # (3, 3, n), see the module doc

    @property
    def n_modes(self) -> int:
        return int(self.mode_omega2.shape[1])

    @property
    def n_rail_dof(self) -> int:
        return 2 * N_FAMILIES * self.n_modes

    @property
    def n_pads(self) -> int:
        return int(self.pad_s.shape[0])

    @property
    def n_springs(self) -> int:
        return int(self.spring_k.shape[0])

    @property
    def n_sub(self) -> int:
        return int(self.sub_mass.shape[0])

    @property
    def n_elem(self) -> int:
        return int(self.elem_k.shape[0])

    @property
    def n_dof(self) -> int:
        return self.n_rail_dof + self.n_sub

    def rail_dof(self, rail: int, family: int, mode: int = 0) -> int:
        """Index of rail DOF (rail, family, mode) in the track's DOF vector."""
        return (rail * N_FAMILIES + family) * self.n_modes + mode

    def mode_shapes(self, s, family: int) -> np.ndarray:
        """Mass-normalised shapes of ``family`` at positions ``s`` -> (..., n_modes)."""
        return self.family_norm[family] * basis_matrix(s, self.basis, self.n_harmonics,
                                                       self.length_m)


# --------------------------------------------------------------------------- basis
@njit(cache=True)
def basis_values(s, basis, n_harmonics, length, out):
    """The unnormalised rail basis b_k(s) into ``out`` (n_modes,) (see the module doc): the
    vertical kernel's recurrence with its normalisation sqrt(2 / (m L)) set to 1."""
    _fill_mode_shapes(s, basis, n_harmonics, length, 2.0 / length, out)


def basis_matrix(s, basis: int, n_harmonics: int, length: float) -> np.ndarray:
    """Numpy twin of :func:`basis_values`: b_k at positions ``s`` (any shape) ->
    (..., n_modes)."""
    return rail_mode_shapes(np.asarray(s, float), basis, n_harmonics, length, 2.0 / length)


def _torsion_omega2(basis, nh, length, gk, rho_i0):
    if basis == RAIL_BASIS_RING:
        kappa = 2 * np.pi * np.arange(1, nh + 1) / length
        w2 = np.zeros(2 * nh + 1)
        w2[1::2] = gk / rho_i0 * kappa**2
        w2[2::2] = gk / rho_i0 * kappa**2
        return w2
    kappa = np.pi * np.arange(1, nh + 1) / length
    return gk / rho_i0 * kappa**2


# --------------------------------------------------------------------------- assembly
class _Csr:
    """Rows of (index, coefficient) lists, for the springs' support side and the elements."""

    def __init__(self):
        self.ptr = [0]
        self.idx = []
        self.coef = []

    def row(self, terms):
        for i, c in terms:
            self.idx.append(int(i))
            self.coef.append(float(c))
        self.ptr.append(len(self.idx))

    def arrays(self):
        return (np.array(self.ptr, np.int64), np.array(self.idx, np.int64),
                np.array(self.coef, float))


class _Elements:
    def __init__(self):
        self.csr = _Csr()
        self.k, self.c, self.owner, self.kind = [], [], [], []

    def add(self, terms, k, c, owner=-1, kind=ELEM_OTHER):
        self.csr.row(terms)
        self.k.append(float(k))
        self.c.append(float(c))
        self.owner.append(int(owner))
        self.kind.append(int(kind))

    def arrays(self) -> dict:
        ptr, idx, coef = self.csr.arrays()
        return {"elem_ptr": ptr, "elem_idx": idx, "elem_coef": coef,
                "elem_k": np.array(self.k, float), "elem_c": np.array(self.c, float),
                "elem_owner": np.array(self.owner, np.int64),
                "elem_kind": np.array(self.kind, np.int64)}


class _Springs:
    def __init__(self):
        self.sub = _Csr()
        self.rail, self.pad, self.direction, self.coef, self.k, self.c = [], [], [], [], [], []

    def add(self, rail, pad, direction, coef, k, c, sub_terms):
        self.rail.append(rail)
        self.pad.append(pad)
        self.direction.append(direction)
        self.coef.append(coef)
        self.k.append(float(k))
        self.c.append(float(c))
        self.sub.row(sub_terms)

    def arrays(self) -> dict:
        ptr, idx, coef = self.sub.arrays()
        return {"spring_rail": np.array(self.rail, np.int64),
                "spring_pad": np.array(self.pad, np.int64),
                "spring_direction": np.array(self.direction, np.int64),
                "spring_coef": np.array(self.coef, float).reshape(-1, 3),
                "spring_k": np.array(self.k, float), "spring_c": np.array(self.c, float),
                "spring_sub_ptr": ptr, "spring_sub_idx": idx, "spring_sub_coef": coef}


def _require(sp, names, kind):
    for n in names:
        if getattr(sp, n) is None:
            raise ConfigError(f"track.spatial.{n} is required for a {kind} track in the "
                              f"spatial model")


def _spatial_cfg(cfg):
    sp = getattr(cfg, "spatial", None)
    if sp is None:
        raise ConfigError(f"track {getattr(cfg, 'name', '?')!r} ({cfg.type}) has no "
                          f"'spatial' section: the spatial model needs its rail lateral/"
                          f"torsion, fastener and sleeper/slab lateral values")
    if sp.pad_half_width_m >= sp.rail_half_spacing_m:
        raise ConfigError(f"track.spatial.pad_half_width_m ({sp.pad_half_width_m}) must be "
                          f"smaller than track.spatial.rail_half_spacing_m "
                          f"({sp.rail_half_spacing_m})")
    return sp


def _rail_part(cfg, sp, n_supports, spacing, basis, half_wavelength):
    if basis not in (RAIL_BASIS_RING, RAIL_BASIS_SPAN):
        raise ConfigError(f"rail basis = {basis!r}; allowed: 0 (ring), 1 (span)")
    length = n_supports * spacing
    h = spacing if half_wavelength is None else float(half_wavelength)
    if not h > 0:
        raise ConfigError(f"shortest_half_wavelength_m = {half_wavelength!r} must be > 0")
    nh = n_harmonics_for(length, basis, h)
    m = cfg.rail_mass_per_m_kg
    e = cfg.rail_youngs_modulus_Pa
    w2 = np.stack([_rail_modes(basis, nh, length, e * cfg.rail_second_moment_m4, m),
                   _rail_modes(basis, nh, length, e * sp.rail_lateral_second_moment_m4, m),
                   _torsion_omega2(basis, nh, length, sp.rail_torsion_stiffness_Nm2_per_rad,
                                   sp.rail_polar_inertia_kgm)])
    mu = np.array([m, m, sp.rail_polar_inertia_kgm])
    norm = np.sqrt(2.0 / (mu * length))
    pad_s = (np.arange(n_supports) + 0.5) * spacing
    pad_basis = np.ascontiguousarray(basis_matrix(pad_s, basis, nh, length))
    return dict(length_m=length, basis=basis, n_harmonics=nh, support_spacing_m=spacing,
                rail_half_spacing_m=sp.rail_half_spacing_m,
                pad_half_width_m=sp.pad_half_width_m,
                shear_centre_above_pad_m=sp.rail_shear_centre_above_pad_m,
                rail_head_above_shear_centre_m=sp.rail_head_above_shear_centre_m,
                rail_mass_per_m=m, rail_polar_inertia_kgm=sp.rail_polar_inertia_kgm,
                mode_omega2=np.ascontiguousarray(w2), family_norm=norm, pad_s=pad_s,
                pad_basis=pad_basis)


def _rail_y(rail, a):
    return -a if rail == 0 else a


def _add_fasteners(springs, p, sp, kv, cv, vertical_terms, lateral_terms):
    """The three springs of each rail at support p. ``vertical_terms(y)``: the support's
    (index, coef) terms for its vertical displacement at track y; ``lateral_terms(y)``:
    the same laterally."""
    a, b, h = sp.rail_half_spacing_m, sp.pad_half_width_m, sp.rail_shear_centre_above_pad_m
    for r in (0, 1):
        yr = _rail_y(r, a)
        for e in (-b, b):
            springs.add(r, p, DIR_VERTICAL, (1.0, 0.0, e), 0.5 * kv, 0.5 * cv,
                        vertical_terms(yr + e))
        springs.add(r, p, DIR_LATERAL, (0.0, 1.0, -h), sp.pad_lateral_stiffness_N_per_m,
                    sp.pad_lateral_damping_Ns_per_m, lateral_terms(yr))


def build_spatial_track(track_cfg, target_length_m: float, basis: int,
                        shortest_half_wavelength_m: float | None, *,
                        residual_flexibility: bool = False) -> SpatialTrackSystem:
    """Assemble the spatial track over at least ``target_length_m`` of rail.

    ``basis``: RAIL_BASIS_RING (0) or RAIL_BASIS_SPAN (1); ``shortest_half_wavelength_m``:
    the rail modes' shortest half-wavelength (None: one support spacing), the same mode count
    rule as the vertical model for all three families. ``residual_flexibility``: also fill
    the static-correction table (a fine-mode static solve; see
    :func:`residual_flexibility_table`).
    """
    if isinstance(track_cfg, RigidTrackConfig):
        return _build_rigid(target_length_m)
    if isinstance(track_cfg, BallastedTrackConfig):
        ts = _build_ballasted(track_cfg, target_length_m, basis, shortest_half_wavelength_m)
    elif isinstance(track_cfg, SlabTrackConfig):
        ts = _build_slab(track_cfg, target_length_m, basis, shortest_half_wavelength_m)
    else:
        raise ConfigError(f"unsupported track config {type(track_cfg).__name__}")
    if residual_flexibility:
        ts.residual_flexibility = residual_flexibility_table(track_cfg, ts)
    return ts


def _build_ballasted(cfg: BallastedTrackConfig, target, basis, half_wavelength):
    sp = _spatial_cfg(cfg)
    _require(sp, ("sleeper_roll_inertia_kgm2", "ballast_lateral_stiffness_N_per_m",
                  "ballast_lateral_damping_Ns_per_m"), "ballasted")
    ls = cfg.sleeper_spacing_m
    ns = int(math.ceil(target / ls - 1e-9))
    rail = _rail_part(cfg, sp, ns, ls, basis, half_wavelength)
    a = sp.rail_half_spacing_m
    kw_x = sp.ballast_cross_shear_stiffness_N_per_m
    cw_x = sp.ballast_cross_shear_damping_Ns_per_m
    kw_x = cfg.ballast_shear_stiffness_N_per_m if kw_x is None else kw_x
    cw_x = cfg.ballast_shear_damping_Ns_per_m if cw_x is None else cw_x
    nd = BALLASTED_DOFS_PER_SUPPORT
    springs, el = _Springs(), _Elements()
    mass, names = [], []
    for p in range(ns):
        o = nd * p
        zs, ys, rs = o + SLEEPER_Z, o + SLEEPER_Y, o + SLEEPER_ROLL
        _add_fasteners(springs, p, sp, cfg.pad_stiffness_N_per_m, cfg.pad_damping_Ns_per_m,
                       lambda y, zs=zs, rs=rs: ((zs, 1.0), (rs, y)),
                       lambda y, ys=ys: ((ys, 1.0),))
        for r in (0, 1):
            blk = o + BLOCK_LEFT + r
            el.add(((zs, 1.0), (rs, _rail_y(r, a)), (blk, -1.0)), cfg.ballast_stiffness_N_per_m,
                   cfg.ballast_damping_Ns_per_m, p, ELEM_UNDER_SLEEPER)
            el.add(((blk, 1.0),), cfg.subgrade_stiffness_N_per_m,
                   cfg.subgrade_damping_Ns_per_m, p, ELEM_FOUNDATION)
            nxt = p + 1 if p + 1 < ns else (0 if basis == RAIL_BASIS_RING else -1)
            if nxt >= 0 and nxt != p:
                el.add(((blk, 1.0), (nd * nxt + BLOCK_LEFT + r, -1.0)),
                       cfg.ballast_shear_stiffness_N_per_m, cfg.ballast_shear_damping_Ns_per_m)
        if kw_x > 0 or cw_x > 0:
            el.add(((o + BLOCK_LEFT, 1.0), (o + BLOCK_RIGHT, -1.0)), kw_x, cw_x, p, ELEM_OTHER)
        el.add(((ys, 1.0),), sp.ballast_lateral_stiffness_N_per_m,
               sp.ballast_lateral_damping_Ns_per_m, p, ELEM_LATERAL_BALLAST)
        ms = 2.0 * cfg.sleeper_mass_kg
        mass += [ms, ms, sp.sleeper_roll_inertia_kgm2, cfg.ballast_mass_kg, cfg.ballast_mass_kg]
        names += [f"sleeper[{p}].z", f"sleeper[{p}].y", f"sleeper[{p}].roll",
                  f"ballast[{p}].left.z", f"ballast[{p}].right.z"]
    return SpatialTrackSystem(kind="ballasted", period_m=ls, **rail, **springs.arrays(),
                              sub_mass=np.array(mass), sub_dof_names=names, **el.arrays())


def _slab_twist_matrix(slab_len, m_full, n_flexural, gj):
    """G J int phi_i' phi_j' dx over one slab (mass-normalised free-free shapes)."""
    grid = np.linspace(0.0, slab_len, 8001)
    shapes, _ = free_free_modes(grid, slab_len, m_full, n_flexural)
    d = np.gradient(shapes, grid, axis=0, edge_order=2)
    w = np.full(grid.size, grid[1] - grid[0])
    w[0] = w[-1] = 0.5 * w[1]
    return gj * (d * w[:, None]).T @ d


def _build_slab(cfg: SlabTrackConfig, target, basis, half_wavelength):
    sp = _spatial_cfg(cfg)
    _require(sp, ("ca_mortar_lateral_stiffness_N_per_m3", "ca_mortar_lateral_damping_Ns_per_m3"),
             "slab")
    ls = cfg.fastener_spacing_m
    nf = int(cfg.fasteners_per_slab)
    n_slabs = int(math.ceil(target / (nf * ls) - 1e-9))
    rail = _rail_part(cfg, sp, n_slabs * nf, ls, basis, half_wavelength)
    slab_len = nf * ls
    W, t = cfg.slab_width_m, cfg.slab_thickness_m
    m_full = cfg.slab_density_kg_per_m3 * W * t  # kg per m of slab
    ei_full = cfg.slab_youngs_modulus_Pa * W * t**3 / 12.0
    k_ca = cfg.ca_mortar_stiffness_N_per_m3 * W  # N/m per m of slab
    c_ca = cfg.ca_mortar_damping_Ns_per_m3 * W
    nfl = int(cfg.slab_flexural_modes)
    if nfl > len(_FREE_FREE_BETA_L):
        raise ConfigError(f"track.slab_flexural_modes = {nfl}: at most "
                          f"{len(_FREE_FREE_BETA_L)}")
    n_s = 2 + nfl
    n_per = 2 * n_s + 2
    local_x = (np.arange(nf) + 0.5) * ls
    shapes, beta_l = free_free_modes(local_x, slab_len, m_full, nfl)
    flex_w2 = np.concatenate([[0.0, 0.0], ei_full * (beta_l / slab_len) ** 4 / m_full])
    roll_mass = (W**2 + t**2) / 12.0  # modal mass of b_j (per unit modal mass of a_j)
    lever2 = W**2 / 12.0  # int y^2 dy / W
    g_slab = cfg.slab_youngs_modulus_Pa / (2.0 * (1.0 + sp.slab_poisson_ratio))
    j_twist = W * t**3 / 3.0 * (1.0 - 0.63 * t / W)
    twist = _slab_twist_matrix(slab_len, m_full, nfl, g_slab * j_twist)
    lam, vec = np.linalg.eigh(0.5 * (twist + twist.T))
    keep = lam > 1e-12 * max(lam.max(), 1e-300)
    slab_mass = m_full * slab_len
    k_lat = sp.ca_mortar_lateral_stiffness_N_per_m3 * W * slab_len
    c_lat = sp.ca_mortar_lateral_damping_Ns_per_m3 * W * slab_len
    polar = W * slab_len * (slab_len**2 + W**2) / 12.0  # int (x^2 + y^2) dA
    springs, el = _Springs(), _Elements()
    mass, names = [], []
    for s in range(n_slabs):
        o = s * n_per
        ia = [o + j for j in range(n_s)]
        ib = [o + n_s + j for j in range(n_s)]
        iy, ipsi = o + 2 * n_s, o + 2 * n_s + 1
        for j in range(n_s):
            if flex_w2[j] > 0:
                el.add(((ia[j], 1.0),), flex_w2[j], 0.0)
                el.add(((ib[j], 1.0),), lever2 * flex_w2[j], 0.0)
            el.add(((ia[j], 1.0),), k_ca / m_full, c_ca / m_full, -1, ELEM_FOUNDATION)
            el.add(((ib[j], 1.0),), lever2 * k_ca / m_full, lever2 * c_ca / m_full, -1,
                   ELEM_FOUNDATION)
        for lm, v in zip(lam[keep], vec[:, keep].T, strict=True):
            el.add([(ib[j], v[j]) for j in range(n_s) if v[j] != 0.0], lm, 0.0)
        el.add(((iy, 1.0),), k_lat, c_lat, -1, ELEM_FOUNDATION)
        el.add(((ipsi, 1.0),), sp.ca_mortar_lateral_stiffness_N_per_m3 * polar,
               sp.ca_mortar_lateral_damping_Ns_per_m3 * polar, -1, ELEM_FOUNDATION)
        for f in range(nf):
            p = s * nf + f
            phi = shapes[f]
            xl = local_x[f] - 0.5 * slab_len
            _add_fasteners(
                springs, p, sp, cfg.fastener_stiffness_N_per_m, cfg.fastener_damping_Ns_per_m,
                lambda y, phi=phi, ia=ia, ib=ib: tuple(
                    [(ia[j], phi[j]) for j in range(n_s)]
                    + [(ib[j], y * phi[j]) for j in range(n_s)]),
                lambda y, xl=xl, iy=iy, ipsi=ipsi: ((iy, 1.0), (ipsi, xl)))
        mass += [1.0] * n_s + [roll_mass] * n_s + [slab_mass,
                                                   slab_mass * (slab_len**2 + W**2) / 12.0]
        names += ([f"slab[{s}].mode[{j}]" for j in range(n_s)]
                  + [f"slab[{s}].roll_mode[{j}]" for j in range(n_s)]
                  + [f"slab[{s}].y", f"slab[{s}].yaw"])
    return SpatialTrackSystem(kind="slab", period_m=slab_len, **rail, **springs.arrays(),
                              sub_mass=np.array(mass), sub_dof_names=names, **el.arrays())


def _build_rigid(target):
    zi, zf = np.zeros(0, np.int64), np.zeros(0)
    return SpatialTrackSystem(
        kind="rigid", length_m=max(float(target), 1.0), period_m=0.6, basis=RAIL_BASIS_RING,
        n_harmonics=0, support_spacing_m=0.6, rail_half_spacing_m=0.7525,
        pad_half_width_m=0.0, shear_centre_above_pad_m=0.0, rail_head_above_shear_centre_m=0.0,
        rail_mass_per_m=1.0, rail_polar_inertia_kgm=1.0, mode_omega2=np.zeros((3, 0)),
        family_norm=np.zeros(3), pad_s=zf, pad_basis=np.zeros((0, 0)), spring_rail=zi,
        spring_pad=zi, spring_direction=zi, spring_coef=np.zeros((0, 3)), spring_k=zf,
        spring_c=zf, spring_sub_ptr=np.zeros(1, np.int64), spring_sub_idx=zi,
        spring_sub_coef=zf, sub_mass=zf, sub_dof_names=[], elem_ptr=np.zeros(1, np.int64),
        elem_idx=zi, elem_coef=zf, elem_k=zf, elem_c=zf, elem_owner=zi, elem_kind=zi)


# --------------------------------------------------------------------------- statics
def _spring_matrix(ts: SpatialTrackSystem) -> np.ndarray:
    """(n_springs, n_dof): each spring's compression per DOF."""
    nm, nr = ts.n_modes, ts.n_rail_dof
    D = np.zeros((ts.n_springs, ts.n_dof))
    for i in range(ts.n_springs):
        r, p = ts.spring_rail[i], ts.spring_pad[i]
        for f in range(N_FAMILIES):
            c = ts.spring_coef[i, f]
            if c != 0.0:
                j = ts.rail_dof(r, f)
                D[i, j:j + nm] += c * ts.family_norm[f] * ts.pad_basis[p]
        for e in range(ts.spring_sub_ptr[i], ts.spring_sub_ptr[i + 1]):
            D[i, nr + ts.spring_sub_idx[e]] -= ts.spring_sub_coef[e]
    return D


def _element_matrix(ts: SpatialTrackSystem) -> np.ndarray:
    E = np.zeros((ts.n_elem, ts.n_sub))
    for e in range(ts.n_elem):
        for m in range(ts.elem_ptr[e], ts.elem_ptr[e + 1]):
            E[e, ts.elem_idx[m]] += ts.elem_coef[m]
    return E


def static_linear_system(ts: SpatialTrackSystem):
    """(mass diagonal, K, C) of the track alone, dense, DOFs [6 n_modes rail, n_sub],
    assembled in numpy from the flat arrays (independently of any compiled kernel)."""
    nr, n = ts.n_rail_dof, ts.n_dof
    D = _spring_matrix(ts)
    E = _element_matrix(ts)
    mats = []
    for sk, ek, rail in ((ts.spring_k, ts.elem_k, ts.mode_omega2),
                         (ts.spring_c, ts.elem_c, None)):
        M = np.zeros((n, n))
        if rail is not None:
            M[:nr, :nr] = np.diag(np.tile(rail, (2, 1)).reshape(-1))
        M += D.T @ (sk[:, None] * D)
        M[nr:, nr:] += E.T @ (ek[:, None] * E)
        mats.append(0.5 * (M + M.T))
    mass = np.concatenate([np.ones(nr), ts.sub_mass])
    return mass, mats[0], mats[1]


def _load_vectors(ts, s, rail):
    """(n_dof, 3 * n_s) generalised force vectors of a unit load of each family at each s."""
    s = np.atleast_1d(np.asarray(s, float))
    B = basis_matrix(s, ts.basis, ts.n_harmonics, ts.length_m)  # (n_s, nm)
    F = np.zeros((ts.n_dof, N_FAMILIES, s.size))
    for f in range(N_FAMILIES):
        j = ts.rail_dof(rail, f)
        F[j:j + ts.n_modes, f, :] = ts.family_norm[f] * B.T
    return F.reshape(ts.n_dof, -1), B


def point_flexibility(ts: SpatialTrackSystem, s, rail: int = 0, K=None) -> np.ndarray:
    """Static point compliance of ``rail`` at positions s: (n_s, 3, 3), [j, f, g] = the
    displacement of family f (vertical m, lateral m, twist rad) at s_j under a unit
    generalised force of family g (N, N, N m) at s_j."""
    if K is None:
        K = static_linear_system(ts)[1]
    F, B = _load_vectors(ts, s, rail)
    X = np.linalg.solve(K, F).reshape(ts.n_dof, N_FAMILIES, -1)  # [dof, g, j]
    out = np.empty((B.shape[0], N_FAMILIES, N_FAMILIES))
    for f in range(N_FAMILIES):
        j0 = ts.rail_dof(rail, f)
        out[:, f, :] = ts.family_norm[f] * np.einsum("jk,kgj->jg", B,
                                                     X[j0:j0 + ts.n_modes])
    return out


def residual_flexibility_table(track_cfg, ts: SpatialTrackSystem, points_per_bay: int = 32,
                               fine_half_wavelength: float | None = None) -> np.ndarray:
    """Static compliance of the rail modes ``ts`` truncates, over one structural period:
    (3, 3, n), [f, g, j] at s_j = s0 + j * period / (n - 1), s0 a multiple of the period near
    the middle of the modelled length (as :func:`vtgym.physics.track.residual_flexibility_table`
    for the vertical model): the fine-mode (half-wavelength min(0.1, spacing / 6)) minus the
    modelled compliance of rail 0. Rail 1 is its mirror image: the same diagonal and
    lateral-torsion entries [1, 2], [2, 1]; the vertical-lateral and vertical-torsion entries
    [0, 1], [0, 2] (and transposes) change sign. Diagonal entries are clipped at 0."""
    if ts.kind == "rigid" or ts.n_pads == 0:
        return np.zeros((3, 3, 0))
    # a pure function of the track's config and its modal truncation: kept per process (a
    # fine track's statics, ~1.5 s of a spatial model's construction)
    key = (repr(track_cfg), float(ts.length_m), int(ts.basis), int(ts.n_modes),
           int(points_per_bay), fine_half_wavelength)
    return RESIDUAL_TABLES.get(key, lambda: _residual_flexibility_table(
        track_cfg, ts, points_per_bay, fine_half_wavelength)).copy()


RESIDUAL_TABLES = ProcessCache(32)


def _residual_flexibility_table(track_cfg, ts, points_per_bay, fine_half_wavelength):
    ls = ts.support_spacing_m
    h_fine = fine_half_wavelength or min(0.1, ls / 6.0)
    fine = build_spatial_track(track_cfg, ts.length_m - 1e-9, ts.basis, h_fine)
    if fine.n_modes <= ts.n_modes:
        return np.zeros((3, 3, 0))
    period = ts.period_m
    n_bays = max(1, int(round(period / ls)))
    s0 = period * math.floor(0.5 * ts.length_m / period)
    s = s0 + period * np.linspace(0.0, 1.0, n_bays * points_per_bay + 1)
    r = point_flexibility(fine, s) - point_flexibility(ts, s)  # (n, 3, 3)
    r = 0.5 * (r + r.transpose(0, 2, 1))
    for f in range(N_FAMILIES):
        r[:, f, f] = np.maximum(r[:, f, f], 0.0)
    return np.ascontiguousarray(r.transpose(1, 2, 0))
