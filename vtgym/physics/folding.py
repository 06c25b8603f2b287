"""Compiled pad <-> rail-mode projections folded by the supports' mirror symmetry.

The rail's displacement at every support, and the supports' forces on the rail modes, are
products with the (n_pads, n_modes) matrix of mode shapes at the pads. With the supports
uniformly spaced on a ring or a span, groups of mirror-image pads share one row of that
matrix up to the signs of a few mode classes (:class:`vtgym.physics.track.PadModeFolding`:
the first radix-2 stages of the real DFT the products are), so each product costs
n_pads n_modes / K multiply-adds (K = 4 on the default ring) and stays a contiguous,
vectorisable inner loop.

Both functions treat ``n_fam`` modal families at once (the vertical model's one rail, the
spatial model's two rails x vertical/lateral/torsion): family f's modal coordinates are
``X[r0 + f * n_modes + k]``. The folding arrays travel in the models' ``TrackArrays``
(``fold_rows``, ``fold_sign``, ``fold_perm``, ``fold_ptr``, ``fold_block``); the scratch
is a :data:`FoldScratch` per run.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

# reassociation lets LLVM vectorise the class sums (as the models' kernels)
FASTMATH = {"reassoc", "contract", "nsz", "arcp"}

FoldScratch = namedtuple("FoldScratch", [
    "q", "qd",  # (n_fam, n_modes) modal displacements and rates in class order
    "z", "zd",  # (n_fam, n_pads) rail displacement and rate at each pad
    "f",  # (n_fam, n_pads) force at each pad (the sign the caller chooses)
    "g",  # (n_fam, n_modes) its modal projection in class order
    "acc",  # (2, n_fam, n_classes) per-group class sums
])


def fold_scratch(n_fam: int, n_modes: int, n_pads: int, n_classes: int) -> FoldScratch:
    return FoldScratch(np.zeros((n_fam, n_modes)), np.zeros((n_fam, n_modes)),
                       np.zeros((n_fam, n_pads)), np.zeros((n_fam, n_pads)),
                       np.zeros((n_fam, n_pads)), np.zeros((n_fam, n_modes)),
                       np.zeros((2, n_fam, n_classes)))


@njit(cache=True)
def new_fold_scratch(n_fam, n_modes, n_pads, n_classes):
    """:func:`fold_scratch` inside compiled code (each run's own, in the batch kernels)."""
    return FoldScratch(np.zeros((n_fam, n_modes)), np.zeros((n_fam, n_modes)),
                       np.zeros((n_fam, n_pads)), np.zeros((n_fam, n_pads)),
                       np.zeros((n_fam, n_pads)), np.zeros((n_fam, n_modes)),
                       np.zeros((2, n_fam, n_classes)))


@njit(cache=True, fastmath=FASTMATH, inline="always")
def pads_from_modes(X, V, r0, rows, sign, perm, ptr, block, ws):
    """Rail displacement ``ws.z[f, p]`` and rate ``ws.zd[f, p]`` of every family f at every
    pad p from the modal coordinates (no normalisation: the mode shapes of ``block``)."""
    q, qd, acc = ws.q, ws.qd, ws.acc
    n_fam, nm = q.shape
    for f in range(n_fam):
        base = r0 + f * nm
        for i in range(nm):
            q[f, i] = X[base + perm[i]]
            qd[f, i] = V[base + perm[i]]
    n_cls = sign.shape[1]
    for g in range(rows.shape[0]):
        for c in range(n_cls):
            lo, hi = ptr[c], ptr[c + 1]
            for f in range(n_fam):
                a = 0.0
                b = 0.0
                for i in range(lo, hi):
                    a += block[g, i] * q[f, i]
                    b += block[g, i] * qd[f, i]
                acc[0, f, c] = a
                acc[1, f, c] = b
        for m in range(n_cls):
            p = rows[g, m]
            for f in range(n_fam):
                z = 0.0
                zd = 0.0
                for c in range(n_cls):
                    z += sign[m, c] * acc[0, f, c]
                    zd += sign[m, c] * acc[1, f, c]
                ws.z[f, p] = z
                ws.zd[f, p] = zd


@njit(cache=True, fastmath=FASTMATH, inline="always")
def modes_from_pads(A, r0, scale, rows, sign, perm, ptr, block, ws):
    """Add ``scale[f]`` times the pad forces ``ws.f[f, p]`` projected on family f's rail
    modes to A (the transpose of :func:`pads_from_modes`)."""
    g_acc = ws.g
    n_fam, nm = g_acc.shape
    for f in range(n_fam):
        for i in range(nm):
            g_acc[f, i] = 0.0
    n_cls = sign.shape[1]
    for g in range(rows.shape[0]):
        for c in range(n_cls):
            lo, hi = ptr[c], ptr[c + 1]
            for f in range(n_fam):
                fc = 0.0
                for m in range(n_cls):
                    fc += sign[m, c] * ws.f[f, rows[g, m]]
                for i in range(lo, hi):
                    g_acc[f, i] += fc * block[g, i]
    for f in range(n_fam):
        base = r0 + f * nm
        for i in range(nm):
            A[base + perm[i]] += scale[f] * g_acc[f, i]
