"""The four-wide lane intrinsics (vtgym.physics.lanes) against the scalar loops they replace:
the same lane sums and axpys, bit for bit, at any offset and row count; vector instructions
in the compiled code; arrays they cannot address refused by name when compiling."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from vtgym.physics.folding import FASTMATH
from vtgym.physics.lanes import lane_axpy, lane_axpy_many, lane_sums, lane_sums_many


@njit(fastmath=FASTMATH)
def _sums(a, a_off, b, b_off, n):
    return lane_sums(a, a_off, b, b_off, n)


@njit(fastmath={"contract"})  # multiply-adds may fuse, as in the lanes; no reassociation
def _scalar_sums(a, a_off, b, b_off, n):
    """The loop the kernels had: four scalar accumulators, rows in order (with reassociation
    LLVM may split each sum in partial sums, which the lanes do not)."""
    fa, fb = a.ravel(), b.ravel()
    s0 = s1 = s2 = s3 = 0.0
    for j in range(n):
        s0 += fa[a_off + 4 * j] * fb[b_off + 4 * j]
        s1 += fa[a_off + 4 * j + 1] * fb[b_off + 4 * j + 1]
        s2 += fa[a_off + 4 * j + 2] * fb[b_off + 4 * j + 2]
        s3 += fa[a_off + 4 * j + 3] * fb[b_off + 4 * j + 3]
    return s0, s1, s2, s3


@njit(fastmath=FASTMATH)
def _sums_many(a, a_off, a_stride, b, b_off, n, n_sums, out, out_off, out_stride):
    lane_sums_many(a, a_off, a_stride, b, b_off, n, n_sums, out, out_off, out_stride)


@njit(fastmath=FASTMATH)
def _axpy_many(y, y_off, f, f_off, f_stride, x, x_off, x_stride, n, n_terms):
    lane_axpy_many(y, y_off, f, f_off, f_stride, x, x_off, x_stride, n, n_terms)


@njit(fastmath=FASTMATH)
def _axpy(y, y_off, f, x, x_off, n):
    lane_axpy(y, y_off, f[0], f[1], f[2], f[3], x, x_off, n)


@njit(fastmath={"contract"})
def _scalar_axpy(y, y_off, f, x, x_off, n):
    fy, fx = y.ravel(), x.ravel()
    for j in range(n):
        for c in range(4):
            fy[y_off + 4 * j + c] += f[c] * fx[x_off + 4 * j + c]


@pytest.mark.parametrize("n_rows, a_row, b_row", [(18, 3, 0), (17, 0, 2), (1, 5, 1), (0, 0, 0)])
def test_lane_sums_are_the_scalar_loops_sums_bit_for_bit(n_rows, a_row, b_row):
    rng = np.random.default_rng(n_rows)
    a = rng.standard_normal((7, 20, 4))  # (groups, rows, lanes), as the fold's block4
    b = rng.standard_normal((3, 20, 4))
    a_off, b_off = a_row * 80, b_row * 80 + 4  # a group's rows; a family's from its 2nd row
    got = _sums(a, a_off, b, b_off, n_rows)
    assert got == _scalar_sums(a, a_off, b, b_off, n_rows)
    # and the products they stand for
    want = (a.ravel()[a_off:a_off + 4 * n_rows].reshape(-1, 4)
            * b.ravel()[b_off:b_off + 4 * n_rows].reshape(-1, 4)).sum(axis=0)
    assert np.allclose(got, want, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("n_sums", [0, 1, 7, 8, 9, 17, 20])
def test_many_lane_sums_are_each_blocks_lane_sums_bit_for_bit_lane_major(n_sums):
    """Eight sums side by side, then the rest side by side (every remainder width 1..7):
    each the lone sum of its block, in the same order, at out[c * stride + s]."""
    rng = np.random.default_rng(n_sums)
    n_rows = 18
    a = rng.standard_normal((max(n_sums, 1), n_rows, 4))  # (groups, rows, lanes)
    b = rng.standard_normal((2, n_rows, 4))
    out = np.full((3, 4, 21), 7.0)  # (.., lane, sum), more room than the sums take
    _sums_many(a, 0, n_rows * 4, b, n_rows * 4, n_rows, n_sums, out, 4 * 21, 21)
    want = np.full_like(out, 7.0)
    for s in range(n_sums):
        want[1, :, s] = _sums(a, s * n_rows * 4, b, n_rows * 4, n_rows)
    assert np.array_equal(out, want)


@pytest.mark.parametrize("n_terms", [0, 1, 6, 8, 9, 17])
def test_many_lane_axpys_are_the_terms_one_by_one_bit_for_bit(n_terms):
    """Eight terms a pass over the rows of y, then the rest (each remainder width): the
    same sums, in the same order, as one lane_axpy per term; factors read lane-major."""
    rng = np.random.default_rng(10 + n_terms)
    n_rows = 18
    x = rng.standard_normal((max(n_terms, 1), n_rows, 4))
    f = rng.standard_normal((2, 4, 17))  # (.., lane, term)
    y0 = rng.standard_normal((2, n_rows, 4))
    y_many, y_each = y0.copy(), y0.copy()
    _axpy_many(y_many, n_rows * 4, f, 4 * 17, 17, x, 0, n_rows * 4, n_rows, n_terms)
    for s in range(n_terms):
        _axpy(y_each, n_rows * 4, f[1, :, s].copy(), x, s * n_rows * 4, n_rows)
    assert np.array_equal(y_many, y_each)
    assert np.array_equal(y_many[0], y0[0])  # the rows before its offset untouched


@pytest.mark.parametrize("n_rows, y_off, x_off", [(18, 0, 160), (5, 12, 0), (0, 0, 0)])
def test_lane_axpy_is_the_scalar_loop_bit_for_bit_and_touches_only_its_rows(n_rows, y_off,
                                                                             x_off):
    rng = np.random.default_rng(7)
    x = rng.standard_normal((4, 20, 4))
    f = rng.standard_normal(4)
    y0 = rng.standard_normal((2, 20, 4))
    y_lanes, y_scalar = y0.copy(), y0.copy()
    _axpy(y_lanes, y_off, f, x, x_off, n_rows)
    _scalar_axpy(y_scalar, y_off, f, x, x_off, n_rows)
    assert np.array_equal(y_lanes, y_scalar)
    touched = np.zeros(y0.size, bool)
    touched[y_off:y_off + 4 * n_rows] = True
    changed = (y_lanes != y0).ravel()
    assert not changed[~touched].any()
    if n_rows:
        assert changed[touched].mean() > 0.9  # (a product of exactly 0 would leave one)


def test_lanes_compile_to_four_wide_vector_instructions():
    a = np.ones((2, 18, 4))
    _sums(a, 0, a, 0, 18)
    _axpy(a, 0, np.ones(4), a, 72, 18)
    _sums_many(a, 0, 72, a, 0, 18, 2, np.zeros((4, 2)), 0, 2)
    _axpy_many(a, 0, np.ones((4, 2)), 0, 2, a, 0, 72, 18, 2)
    for fn in (_sums, _axpy, _sums_many, _axpy_many):
        asm = "\n".join(fn.inspect_asm().values())
        # four doubles at once: a 256-bit (ymm) register, or two 128-bit (xmm) halves of
        # packed-double instructions on a machine without AVX
        assert "pd\t" in asm, fn.__name__


@pytest.mark.parametrize("bad", [np.ones((4, 18, 4), np.float32),
                                 np.ones((4, 18, 8))[:, :, :4]])
def test_arrays_the_lanes_cannot_address_are_refused_by_name(bad):
    with pytest.raises(TypingError, match=r"lane_sums: a must be a C-contiguous float64"):
        _sums(bad, 0, np.ones((4, 18, 4)), 0, 18)
