"""Compiled pad <-> rail-mode projections folded by the supports' mirror symmetry.

The rail's displacement at every support, and the supports' forces on the rail modes, are
products with the (n_pads, n_modes) matrix of mode shapes at the pads. With the supports
uniformly spaced on a ring whose support count is divisible by 4, each group of four
mirror-image pads shares one row of that matrix up to the signs of four mode classes (cos
and sin of even and odd harmonics; :class:`vtgym.physics.track.PadModeFolding`, the first
two radix-2 stages of the real DFT the products are): a quarter of the multiply-adds. The
classes sit side by side as four SIMD lanes (``PadModeFolding.lanes``), so a group's four
class sums are one four-wide multiply-add per class slot, without reductions
(:mod:`vtgym.physics.lanes` writes those loops as vector instructions).

A kernel uses these per group g of its pads:

1. :func:`gather_lanes` once per step: the modal coordinates in lane order;
2. :func:`class_sums`: the group's four class sums of displacement and rate; image m's rail
   motion is ``sum_c sign[m, c] * sums[c]``;
3. the pad forces of the four images (the kernel's own springs);
4. :func:`add_class_forces`: the group's signed force sums times its shapes, into ``g4``;
5. :func:`scatter_lanes` once per step: ``g4`` back onto the modal accelerations.

A model's ``TrackArrays`` carry ``fold_rows`` (G, 4), ``fold_sign`` (4, 4), ``fold_idx4``
(L, 4) and ``fold_block4`` (G, L, 4); G = 0 means no fold (the dense product instead).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from .lanes import lane_axpy, lane_sums

# reassociation lets LLVM vectorise (as the models' kernels)
FASTMATH = {"reassoc", "contract", "nsz", "arcp"}

FoldScratch = namedtuple("FoldScratch", [
    "q4", "v4",  # (n_fam, L, 4) modal displacements and rates in lane order
    "g4",  # (n_fam, L, 4) modal pad forces in lane order
    "cls",  # (3, n_fam, 4) a group's class sums: displacement, rate, force
    "img",  # (3, n_fam) one image pad's rail displacement, rate and generalised force
    # the same for every group at once, the groups contiguous (a kernel's loops over the
    # groups then vectorise): (3, n_fam, 4, G) every group's class sums of displacement,
    # rate and force; (3, n_fam, G) one image's rail displacement, rate and generalised
    # force; (N_ROWS, G) the kernels' own per-group work rows
    "grp", "img_g", "rows",
])
N_ROWS = 8


def fold_scratch(n_fam: int, n_lanes_rows: int, n_groups: int = 0) -> FoldScratch:
    shape = (n_fam, n_lanes_rows, 4)
    return FoldScratch(np.zeros(shape), np.zeros(shape), np.zeros(shape),
                       np.zeros((3, n_fam, 4)), np.zeros((3, n_fam)),
                       np.zeros((3, n_fam, 4, n_groups)), np.zeros((3, n_fam, n_groups)),
                       np.zeros((N_ROWS, n_groups)))


@njit(cache=True)
def new_fold_scratch(n_fam, n_lanes_rows, n_groups):
    """:func:`fold_scratch` inside compiled code (each run's own, in the batch kernels)."""
    shape = (n_fam, n_lanes_rows, 4)
    return FoldScratch(np.zeros(shape), np.zeros(shape), np.zeros(shape),
                       np.zeros((3, n_fam, 4)), np.zeros((3, n_fam)),
                       np.zeros((3, n_fam, 4, n_groups)), np.zeros((3, n_fam, n_groups)),
                       np.zeros((N_ROWS, n_groups)))


# FoldScratch.grp's first index
GRP_DISPLACEMENT, GRP_RATE, GRP_FORCE = 0, 1, 2


@njit(cache=True, inline="always")
def grp_offset(ws, kind, fam):
    """Flat element offset of ``ws.grp[kind, fam]`` (a (4, G) block, lane-major), for the
    lane intrinsics (:mod:`vtgym.physics.lanes`), which address arrays flat."""
    n_fam, n_groups = ws.grp.shape[1], ws.grp.shape[3]
    return (kind * n_fam + fam) * 4 * n_groups


@njit(cache=True, fastmath=FASTMATH, inline="always")
def gather_lanes(X, V, base, idx4, ws, fam):
    """Family ``fam``'s modal coordinates X[base + k], V[base + k] in lane order (padding
    slots 0); its force lanes zeroed. (The scratch is indexed, never sliced: a view would
    cost two atomic reference counts per call in the kernels' loops.)"""
    q4, v4, g4 = ws.q4, ws.v4, ws.g4
    for j in range(idx4.shape[0]):
        for c in range(4):
            k = idx4[j, c]
            q4[fam, j, c] = X[base + k] if k >= 0 else 0.0
            v4[fam, j, c] = V[base + k] if k >= 0 else 0.0
            g4[fam, j, c] = 0.0


@njit(cache=True, fastmath=FASTMATH, inline="always")
def gather_lanes_combined(X, V, base, idx4, ws, fam, k, c):
    """:func:`gather_lanes` of the combination k X + c V alone (into ``q4``): a track
    whose pads all have stiffness k and damping c needs only that combination of the
    rail's motion at each pad."""
    q4, g4 = ws.q4, ws.g4
    for j in range(idx4.shape[0]):
        for cl in range(4):
            m = idx4[j, cl]
            q4[fam, j, cl] = k * X[base + m] + c * V[base + m] if m >= 0 else 0.0
            g4[fam, j, cl] = 0.0


@njit(cache=True, fastmath=FASTMATH, inline="always")
def class_sums_pair(block4, g, q4, fam):
    """Groups g and g + 1's four class sums of ``q4`` (a0..a3, then b0..b3)."""
    n_rows = block4.shape[1]
    a0, a1, a2, a3 = lane_sums(block4, g * n_rows * 4, q4, fam * n_rows * 4, n_rows)
    b0, b1, b2, b3 = lane_sums(block4, (g + 1) * n_rows * 4, q4, fam * n_rows * 4, n_rows)
    return a0, a1, a2, a3, b0, b1, b2, b3


@njit(cache=True, fastmath=FASTMATH, inline="always")
def class_sums(block4, g, q4, v4, fam):
    """Group g's four class sums of displacement (a0..a3) and rate (b0..b3) of family
    ``fam`` (q4, v4: the scratch's (n_fam, L, 4) lanes)."""
    n_rows = block4.shape[1]
    a0, a1, a2, a3 = lane_sums(block4, g * n_rows * 4, q4, fam * n_rows * 4, n_rows)
    b0, b1, b2, b3 = lane_sums(block4, g * n_rows * 4, v4, fam * n_rows * 4, n_rows)
    return a0, a1, a2, a3, b0, b1, b2, b3


@njit(cache=True, fastmath=FASTMATH, inline="always")
def add_class_forces(block4, g, g4, fam, f0, f1, f2, f3):
    """Family ``fam``'s force lanes += the group's class force sums f_c times its shapes."""
    n_rows = block4.shape[1]
    lane_axpy(g4, fam * n_rows * 4, f0, f1, f2, f3, block4, g * n_rows * 4, n_rows)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def scatter_lanes(A, base, idx4, g4, fam, scale):
    """A[base + k] += scale * family ``fam``'s modal force of mode k."""
    for j in range(idx4.shape[0]):
        for c in range(4):
            k = idx4[j, c]
            if k >= 0:
                A[base + k] += scale * g4[fam, j, c]


def lane_arrays(fold) -> tuple:
    """(fold_rows, fold_sign, fold_idx4, fold_block4) of a
    :class:`vtgym.physics.track.PadModeFolding` for a model's ``TrackArrays``; no groups
    (the dense product) unless it is a 4-class fold."""
    idx4, block4 = fold.lanes()
    if block4.shape[0] == 0:
        return (np.zeros((0, 4), np.int64), np.ones((4, 4)), idx4,
                np.zeros((0, 0, 4)))
    return (np.ascontiguousarray(fold.rows, dtype=np.int64), np.ascontiguousarray(fold.sign),
            np.ascontiguousarray(idx4), np.ascontiguousarray(block4))
