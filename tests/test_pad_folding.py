"""The folded pad <-> rail-mode products (vtgym.physics.track.PadModeFolding): exact
reconstruction of the mode-shape matrix, the right fold depth for each grid, and the
folded kernels against the dense ones (numerics.pad_projection = dense) on the channels."""

from __future__ import annotations

import numpy as np
import pytest

import vtgym
from vtgym.physics.track import RAIL_BASIS_RING, RAIL_BASIS_SPAN, fold_pad_modes, rail_mode_shapes


@pytest.mark.parametrize("basis, n_pads, n_harmonics, level", [
    (RAIL_BASIS_RING, 68, 34, 2),   # the default ring: 68 = 4 x 17 sleepers
    (RAIL_BASIS_RING, 70, 35, 1),   # even, not divisible by 4
    (RAIL_BASIS_RING, 69, 35, 0),   # odd: no mirror pairs, the dense product
    (RAIL_BASIS_RING, 64, 40, 2),   # more harmonics than N / 2 (aliased): still exact
    (RAIL_BASIS_SPAN, 68, 68, 1),   # the fixed track: sin modes, one reflection
    (RAIL_BASIS_SPAN, 67, 67, 0),
])
def test_folding_reproduces_the_mode_shapes_at_the_pads(basis, n_pads, n_harmonics, level):
    spacing = 0.6
    x = (np.arange(n_pads) + 0.5) * spacing
    phi = rail_mode_shapes(x, basis, n_harmonics, n_pads * spacing, 60.0)
    fold = fold_pad_modes(phi, basis)
    assert fold.level == level
    assert fold.block.shape == (n_pads // 2**level, phi.shape[1])
    assert np.max(np.abs(fold.dense() - phi)) < 1e-12 * np.max(np.abs(phi))
    # the product it stands for, both ways
    rng = np.random.default_rng(0)
    q = rng.standard_normal(phi.shape[1])
    z = np.zeros(n_pads)
    for c in range(fold.sign.shape[1]):
        cols = slice(fold.class_ptr[c], fold.class_ptr[c + 1])
        acc = fold.block[:, cols] @ q[fold.perm[cols]]
        for m in range(fold.sign.shape[0]):
            z[fold.rows[:, m]] += fold.sign[m, c] * acc
    assert np.allclose(z, phi @ q, rtol=0, atol=1e-12 * np.abs(phi @ q).max())


def test_lane_layout_holds_the_four_classes_side_by_side():
    """PadModeFolding.lanes: lane c of slot j is class c's j-th mode (index -1 and a zero
    shape where the class is shorter); no lanes for a 1- or 2-class fold."""
    x = (np.arange(68) + 0.5) * 0.6
    phi = rail_mode_shapes(x, RAIL_BASIS_RING, 34, 40.8, 60.0)
    fold = fold_pad_modes(phi, RAIL_BASIS_RING)
    idx4, block4 = fold.lanes()
    assert idx4.shape == (18, 4) and block4.shape == (17, 18, 4)
    for j in range(18):
        for c in range(4):
            k = idx4[j, c]
            expect = phi[fold.rows[:, 0], k] if k >= 0 else np.zeros(17)
            assert np.array_equal(block4[:, j, c], expect)
    assert sorted(idx4[idx4 >= 0]) == list(range(69))
    span = fold_pad_modes(rail_mode_shapes(x, RAIL_BASIS_SPAN, 68, 40.8, 60.0),
                          RAIL_BASIS_SPAN)
    assert span.lanes()[1].shape[0] == 0


def test_supports_off_the_symmetric_grid_fall_back_to_the_dense_product():
    x = (np.arange(68) + 0.5) * 0.6
    x[5] += 0.01  # one support displaced
    phi = rail_mode_shapes(x, RAIL_BASIS_RING, 34, 40.8, 60.0)
    assert fold_pad_modes(phi, RAIL_BASIS_RING).level == 0


def _channels_agree(scenario, duration, overrides=None, tol=1e-9):
    runs = [vtgym.simulate(scenario, seed=3, duration=duration,
                           overrides={**(overrides or {}), "numerics.pad_projection": p})
            for p in ("dense", "folded")]
    a, b = (r.arrays for r in runs)
    worst = {}
    for k in a:
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        if x.size and np.max(np.abs(x)) > 0:
            worst[k] = float(np.max(np.abs(x - y)) / np.max(np.abs(x)))
    assert max(worst.values()) < tol, worst
    return runs


@pytest.mark.parametrize("scenario, overrides", [
    ("default", None),                                   # ballasted ring, K = 4
    ("default", {"track": "slab"}),                      # CRTS II slab ring
    ("default", {"numerics.track_window": "fixed"}),     # span: 2 classes, dense in the kernel
])
def test_vertical_folded_kernel_equals_the_dense_one(scenario, overrides):
    """Same channels to 1e-9 relative (the products only reassociate: measured about
    1e-12 on the default ring over 0.5 s)."""
    _channels_agree(scenario, 0.5, overrides)


def test_spatial_folded_kernel_equals_the_dense_one():
    """Six modal families (two rails x vertical, lateral, torsion) through the same fold:
    the channels to 1e-9 relative (measured about 1e-11 over 1 s)."""
    _channels_agree("spatial", 0.3)


@pytest.mark.parametrize("overrides, defects", [
    (None, False), ({"track": "slab"}, False), (None, True),
])
def test_the_kernels_fast_paths_equal_the_general_ones(overrides, defects):
    """The substructure's forces as diagonals of its assembled matrices
    (track.substructure_diagonals: 7 on the ballasted ring, 1 on the slab) and the pads of
    a uniform track through one class sum of k q + c q' (each on one sleeper DOF: direct)
    against the element-by-element loop and the pads one by one, at a random state; with
    defective supports (stiffness and damping factors, hanging sleepers' gaps open and
    closed) on top of the banded product."""
    sc = vtgym.load_scenario("default")
    if overrides:
        sc = sc.replace(**overrides)
    m = vtgym.VerticalModel(sc)
    assert m._track_arrays.dia_offset.size in (1, 7)
    m.reset()
    rng = np.random.default_rng(4)
    X = m.X[0] + 1e-4 * rng.standard_normal(m.n_dof)
    V = 1e-2 * rng.standard_normal(m.n_dof)
    intact = m.accelerations(X, V, 0.0).copy()
    if defects:  # the 10 supports under the leading bogie (x = -6 .. 0 m) defective
        table = np.ones((1, 10, 5))
        table[0, :, 2] = rng.uniform(0.3, 1.0, 10)
        table[0, :, 3] = rng.uniform(0.3, 1.0, 10)
        table[0, :, 4] = rng.uniform(0.0, 2e-4, 10)  # gaps: some open, some closed
        m.set_support_defects(-10, table)
    banded = m.accelerations(X, V, 0.0).copy()
    assert defects != np.array_equal(banded, intact)
    fast = m._track_arrays
    # the general paths: element loop; pads one by one with their own k, c and CSR rows
    m._track_arrays = fast._replace(dia_offset=np.zeros(0, np.int64), pad_uniform=np.zeros(0),
                                    pad_one_dof=np.zeros(0))
    general = m.accelerations(X, V, 0.0)
    m._track_arrays = fast
    scale = np.abs(general[m.sub_slice]).max()
    assert np.allclose(banded, general, rtol=0, atol=1e-12 * scale)
    assert np.abs(banded).max() > 0


def _defective_supports(m, rng, pad_factors: bool) -> None:
    """The 10 supports under the leading bogie of spatial model ``m`` defective: random
    foundation factors and hanging-sleeper gaps (some open, some closed), and with
    ``pad_factors`` random fastener factors too."""
    table = np.ones((10, 5))
    if pad_factors:
        table[:, 0:2] = rng.uniform(0.3, 1.0, (10, 2))
    table[:, 2:4] = rng.uniform(0.3, 1.0, (10, 2))
    table[:, 4] = rng.uniform(0.0, 2e-4, 10)
    m.sup_i0 = -10
    m.sup_tab = np.ascontiguousarray(table[None])


@pytest.mark.parametrize("defects", [False, True])
def test_spatial_banded_substructure_product_equals_the_element_loop(defects):
    """The spatial track's elements (vertical, lateral and roll couplings of sleepers and
    ballast: 13 diagonals) as a banded product against the element loop, at a random
    state; with defective supports (factors and gaps) corrected on top."""
    sc = vtgym.load_scenario("spatial")
    m = vtgym.make_model(sc)
    assert m._track_arrays.dia_offset.size == 13
    m.reset()
    rng = np.random.default_rng(5)
    X = m.X[0] + 1e-5 * rng.standard_normal(m.n_dof)
    V = 1e-3 * rng.standard_normal(m.n_dof)
    intact = m.accelerations(X, V, 0.0).copy()
    if defects:
        _defective_supports(m, rng, pad_factors=False)
    banded = m.accelerations(X, V, 0.0).copy()
    assert defects != np.array_equal(banded, intact)
    fast = m._track_arrays
    m._track_arrays = fast._replace(dia_offset=np.zeros(0, np.int64))
    by_element = m.accelerations(X, V, 0.0)
    m._track_arrays = fast
    sub = slice(m.n_dof - fast.sub_inv_mass.size, m.n_dof)
    assert np.allclose(banded[sub], by_element[sub], rtol=0,
                       atol=1e-12 * np.abs(by_element[sub]).max())
    assert np.allclose(banded, by_element, rtol=1e-9, atol=1e-12 * np.abs(by_element).max())


@pytest.mark.parametrize("defects", [False, True])
def test_spatial_grouped_fasteners_equal_the_pad_loop(defects):
    """The folded pads' fasteners as spring slots for all groups at once
    (TrackArrays.fold_spring_*: six springs a pad, alike on every pad) against the pad loop
    one image at a time, at a random state; with the supports' pad factors (and foundation
    factors and gaps) of defective supports."""
    sc = vtgym.load_scenario("spatial")
    m = vtgym.make_model(sc)
    fast = m._track_arrays
    assert fast.fold_spring_slots.shape[0] == 6 and fast.fold_rows.shape[0] == 17
    m.reset()
    rng = np.random.default_rng(6)
    X = m.X[0] + 1e-5 * rng.standard_normal(m.n_dof)
    V = 1e-3 * rng.standard_normal(m.n_dof)
    if defects:
        _defective_supports(m, rng, pad_factors=True)
    grouped = m.accelerations(X, V, 0.0).copy()
    m._track_arrays = fast._replace(fold_spring_slots=np.zeros((0, 2), np.int64))
    pad_loop = m.accelerations(X, V, 0.0)
    m._track_arrays = fast
    assert np.allclose(grouped, pad_loop, rtol=0, atol=1e-12 * np.abs(pad_loop).max())
    rails = slice(m.n_dof - fast.sub_inv_mass.size - 6 * fast.mode_omega2.shape[1],
                  m.n_dof)  # the rails and the supports: what the fasteners act on
    assert np.abs(pad_loop[rails]).max() > 0


def test_fasteners_unlike_from_pad_to_pad_take_the_pad_loop():
    """A pad whose springs differ in a coefficient (or in the entries they reach) leaves
    the spring slots empty: the kernel then runs the pad loop, which takes each pad's own."""
    import dataclasses

    from vtgym.physics.spatial.model import _fastener_slots

    m = vtgym.make_model(vtgym.load_scenario("spatial"))
    tr, rows = m.track, m._track_arrays.fold_rows
    assert _fastener_slots(tr, rows, False)[0].shape == (6, 2)
    coef = tr.spring_coef.copy()
    coef[6 * 5 + 1, 2] *= 1.01  # pad 5's second spring: another lever
    assert _fastener_slots(dataclasses.replace(tr, spring_coef=coef), rows, False)[0].size == 0
    sub_coef = tr.spring_sub_coef.copy()
    sub_coef[tr.spring_sub_ptr[6 * 7] + 1] *= 1.01  # pad 7's first spring, support side
    assert _fastener_slots(dataclasses.replace(tr, spring_sub_coef=sub_coef), rows,
                           False)[0].size == 0
    assert _fastener_slots(tr, rows, True)[0].size == 0  # rigid: no pads
    assert _fastener_slots(tr, rows[:0], False)[0].size == 0  # unfolded


def test_element_diagonals_are_the_assembled_matrices():
    """track.element_diagonals of elements over 1, 2 or 3 DOFs (random CSR combinations)
    holds K = sum_e k_e c_e c_e^T and C likewise, entry (r, r + offset) in row r, against a
    dense assembly element by element."""
    from vtgym.physics.track import element_diagonals

    rng = np.random.default_rng(3)
    n_sub, n_el = 30, 60
    m = rng.integers(1, 4, n_el)
    ptr = np.concatenate([[0], np.cumsum(m)])
    idx = np.concatenate([
        np.sort(rng.choice(np.arange(max(0, s - 3), min(n_sub, s + 3)), size, replace=False))
        for s, size in zip(rng.integers(0, n_sub, n_el), m, strict=True)])
    coef = rng.standard_normal(ptr[-1])
    k, c = rng.uniform(1.0, 2.0, n_el), rng.uniform(0.0, 1.0, n_el)
    offsets, K, C = element_diagonals(n_sub, ptr, idx, coef, k, c, max_diagonals=40)
    dense_K, dense_C = np.zeros((n_sub, n_sub)), np.zeros((n_sub, n_sub))
    for e in range(n_el):
        v = np.zeros(n_sub)
        v[idx[ptr[e]:ptr[e + 1]]] = coef[ptr[e]:ptr[e + 1]]
        dense_K += k[e] * np.outer(v, v)
        dense_C += c[e] * np.outer(v, v)
    for diag, dense in ((K, dense_K), (C, dense_C)):
        rebuilt = np.zeros((n_sub, n_sub))
        for d, off in enumerate(offsets):
            r = np.arange(max(0, -off), min(n_sub, n_sub - off))
            rebuilt[r, r + off] = diag[d, r]
        assert np.allclose(rebuilt, dense, rtol=1e-13, atol=1e-13)
    # too many distances: empty, the kernels' element loop instead
    assert element_diagonals(n_sub, ptr, idx, coef, k, c, max_diagonals=2)[0].size == 0


def test_diagonal_spans_hold_every_nonzero_and_trim_the_rest():
    """track.diagonal_spans: each diagonal's rows [lo, hi) hold all its nonzero entries
    and lie inside the rows its offset leaves; on the ballasted ring the sleepers' shear
    (+-1) spans half the DOFs and the ring's closure (+-67) one row."""
    from vtgym.physics.track import diagonal_spans

    m = vtgym.VerticalModel(vtgym.load_scenario("default"))
    trk = m._track_arrays
    spans = diagonal_spans(trk.dia_offset, trk.dia_k, trk.dia_c)
    assert np.array_equal(spans, trk.dia_span)
    n_sub = trk.dia_k.shape[1]
    for (lo, hi), o, k, c in zip(spans, trk.dia_offset, trk.dia_k, trk.dia_c, strict=True):
        assert max(0, -o) <= lo <= hi <= min(n_sub, n_sub - o)
        outside = np.ones(n_sub, bool)
        outside[lo:hi] = False
        assert not k[outside].any() and not c[outside].any()
        assert hi == lo or (k[lo] or c[lo]) and (k[hi - 1] or c[hi - 1])
    length = dict(zip(trk.dia_offset.tolist(), (spans[:, 1] - spans[:, 0]).tolist(),
                      strict=True))
    assert length == {-68: 68, -67: 1, -1: 67, 0: 136, 1: 67, 67: 1, 68: 68}
    empty = diagonal_spans(np.array([0, 3]), np.zeros((2, 5)), np.zeros((2, 5)))
    assert (empty[:, 0] == empty[:, 1]).all()
