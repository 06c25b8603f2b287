"""Four-wide lane arithmetic for compiled kernels, emitted as LLVM vector instructions.

The folded pad <-> rail-mode products (:mod:`vtgym.physics.folding`) keep four mode classes
side by side, one per SIMD lane, so a group's four class sums are one four-wide multiply-add
per mode slot. LLVM turns four such scalar statements into one vector instruction only in
its SLP vectoriser, which numba leaves off (``NUMBA_SLP_VECTORIZE`` = 0: measured, the
lanes' loops compiled to scalar multiply-adds). These two intrinsics write the loops with a
``<4 x double>`` value directly, so they are four-wide on any machine (LLVM splits the
vector in two on a 128-bit one) and need no process-wide numba setting.

Each lane's arithmetic is exactly the scalar loop's: the same products, added in the same
order (multiply-adds may fuse, as the kernels' ``contract`` fast-math flag allows there),
so the lanes give the scalar code's results.

Arguments are C-contiguous float64 arrays of any shape, addressed flat: ``offset`` counts
elements from the first, and row ``j`` of the lanes is elements ``offset + 4 j`` to
``offset + 4 j + 3``. The caller keeps every row inside the arrays (no checks: these sit in
the kernels' innermost loops).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

__all__ = ["lane_sums", "lane_sums_many", "lane_axpy", "lane_axpy_many"]

_V4 = ir.VectorType(ir.DoubleType(), 4)
# sums computed side by side in :func:`lane_sums_many`: independent multiply-add chains
# (a chain waits ~4 cycles per row; eight keep both multiply-add units busy) that, with the
# row they share, fit the 16 vector registers of AVX2
_BLOCK = 8
_I64 = ir.IntType(64)
# the kernels' fast-math set: fusing and reassociation allowed, NaN and inf kept
_FLAGS = ("contract", "reassoc", "nsz", "arcp")


def _require_lanes(name: str, **arrays) -> None:
    for arg, ty in arrays.items():
        if not (isinstance(ty, types.Array) and ty.dtype == types.float64
                and ty.layout == "C"):
            raise TypingError(f"{name}: {arg} must be a C-contiguous float64 array, got {ty}")


def _index(builder, value):
    return builder.sext(value, _I64) if value.type.width < 64 else value


def _element_ptr(context, builder, array_type, array, offset):
    data = context.make_array(array_type)(context, builder, array).data
    return builder.gep(data, [_index(builder, offset)])


def _row(builder, base, j):
    """Pointer to lane row j (four doubles) from element pointer ``base``."""
    return builder.bitcast(builder.gep(base, [builder.mul(j, ir.Constant(_I64, 4))]),
                           _V4.as_pointer())


def _in_blocks(builder, count, emit):
    """``emit(first, width)`` for items first .. first + width - 1 over ``count`` items: in
    blocks of ``_BLOCK``, then the rest side by side too, each rest width its own code
    (a lone item's chain of multiply-adds would wait as long as a whole block's)."""
    n_blocks = builder.udiv(count, ir.Constant(_I64, _BLOCK))
    with cgutils.for_range(builder, n_blocks) as block:
        emit(builder.mul(block.index, ir.Constant(_I64, _BLOCK)), _BLOCK)
    rest_first = builder.mul(n_blocks, ir.Constant(_I64, _BLOCK))
    rest = builder.sub(count, rest_first)
    for width in range(1, _BLOCK):
        with builder.if_then(builder.icmp_unsigned("==", rest, ir.Constant(_I64, width))):
            emit(rest_first, width)


@intrinsic
def lane_sums(typingctx, a, a_offset, b, b_offset, n_rows):
    """The four lanes' sums over rows j < n_rows of ``a`` row j times ``b`` row j:
    (s_0, s_1, s_2, s_3) with s_c = sum_j a.flat[a_offset + 4 j + c] b.flat[b_offset + 4 j + c]."""
    _require_lanes("lane_sums", a=a, b=b)
    sig = types.UniTuple(types.float64, 4)(a, a_offset, b, b_offset, n_rows)

    def codegen(context, builder, signature, args):
        a_type, _, b_type, _, _ = signature.args
        a_val, a_off, b_val, b_off, n = args
        pa = _element_ptr(context, builder, a_type, a_val, a_off)
        pb = _element_ptr(context, builder, b_type, b_val, b_off)
        acc = cgutils.alloca_once_value(builder, ir.Constant(_V4, [0.0] * 4))
        with cgutils.for_range(builder, _index(builder, n)) as loop:
            row_a = builder.load(_row(builder, pa, loop.index), align=8)
            row_b = builder.load(_row(builder, pb, loop.index), align=8)
            product = builder.fmul(row_a, row_b, flags=_FLAGS)
            builder.store(builder.fadd(builder.load(acc), product, flags=_FLAGS), acc)
        total = builder.load(acc)
        lanes = [builder.extract_element(total, ir.Constant(ir.IntType(32), c))
                 for c in range(4)]
        return context.make_tuple(builder, signature.return_type, lanes)

    return sig, codegen


@intrinsic
def lane_sums_many(typingctx, a, a_offset, a_stride, b, b_offset, n_rows, n_sums, out,
                   out_offset, out_stride):
    """:func:`lane_sums` of ``n_sums`` blocks of ``a`` (block s from element
    a_offset + s a_stride) against the same rows of ``b``, written lane-major:
    out.flat[out_offset + c out_stride + s] = lane c of block s's sum. The same sums, each
    in the same order; computed eight at a time, so their chains of multiply-adds overlap
    where one sum after another waits on each (measured: the spatial model's 204 class
    sums a step 3.2 -> 0.6 us)."""
    _require_lanes("lane_sums_many", a=a, b=b, out=out)
    sig = types.void(a, a_offset, a_stride, b, b_offset, n_rows, n_sums, out, out_offset,
                     out_stride)

    def codegen(context, builder, signature, args):
        a_type, b_type, out_type = signature.args[0], signature.args[3], signature.args[7]
        a_val, a_off, a_str, b_val, b_off, n, n_s, out_val, out_off, out_str = args
        a_str, n, n_s, out_str = (_index(builder, v) for v in (a_str, n, n_s, out_str))
        pa = _element_ptr(context, builder, a_type, a_val, a_off)
        pb = _element_ptr(context, builder, b_type, b_val, b_off)
        po = _element_ptr(context, builder, out_type, out_val, out_off)
        accs = [cgutils.alloca_once(builder, _V4) for _ in range(_BLOCK)]
        zero = ir.Constant(_V4, [0.0] * 4)

        def sums_from(first, width):
            """Sums first .. first + width - 1 (width known here, first at run time)."""
            bases = [builder.gep(pa, [builder.mul(builder.add(first, ir.Constant(_I64, k)),
                                                  a_str)]) for k in range(width)]
            for k in range(width):
                builder.store(zero, accs[k])
            with cgutils.for_range(builder, n) as loop:
                row_b = builder.load(_row(builder, pb, loop.index), align=8)
                for k in range(width):
                    row_a = builder.load(_row(builder, bases[k], loop.index), align=8)
                    product = builder.fmul(row_a, row_b, flags=_FLAGS)
                    builder.store(builder.fadd(builder.load(accs[k]), product, flags=_FLAGS),
                                  accs[k])
            for k in range(width):
                total = builder.load(accs[k])
                s_k = builder.add(first, ir.Constant(_I64, k))
                for c in range(4):
                    at = builder.add(builder.mul(ir.Constant(_I64, c), out_str), s_k)
                    builder.store(builder.extract_element(total, ir.Constant(ir.IntType(32), c)),
                                  builder.gep(po, [at]))

        _in_blocks(builder, n_s, sums_from)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lane_axpy(typingctx, y, y_offset, f0, f1, f2, f3, x, x_offset, n_rows):
    """``y`` row j += (f0, f1, f2, f3) times ``x`` row j, lane by lane, for rows j < n_rows:
    y.flat[y_offset + 4 j + c] += f_c x.flat[x_offset + 4 j + c]."""
    _require_lanes("lane_axpy", y=y, x=x)
    sig = types.void(y, y_offset, f0, f1, f2, f3, x, x_offset, n_rows)

    def codegen(context, builder, signature, args):
        y_type, x_type = signature.args[0], signature.args[6]
        y_val, y_off, g0, g1, g2, g3, x_val, x_off, n = args
        py = _element_ptr(context, builder, y_type, y_val, y_off)
        px = _element_ptr(context, builder, x_type, x_val, x_off)
        factors = ir.Constant(_V4, ir.Undefined)
        for c, (g, g_type) in enumerate(zip((g0, g1, g2, g3), signature.args[2:6],
                                            strict=True)):
            g = context.cast(builder, g, g_type, types.float64)
            factors = builder.insert_element(factors, g, ir.Constant(ir.IntType(32), c))
        with cgutils.for_range(builder, _index(builder, n)) as loop:
            row_y = _row(builder, py, loop.index)
            row_x = builder.load(_row(builder, px, loop.index), align=8)
            product = builder.fmul(factors, row_x, flags=_FLAGS)
            builder.store(builder.fadd(builder.load(row_y, align=8), product, flags=_FLAGS),
                          row_y, align=8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lane_axpy_many(typingctx, y, y_offset, f, f_offset, f_stride, x, x_offset, x_stride,
                   n_rows, n_terms):
    """``y`` row j += sum over terms s < n_terms of (f lanes of term s) times row j of
    ``x``'s block s (from element x_offset + s x_stride), for rows j < n_rows; term s's
    factors are lane-major, lane c at f.flat[f_offset + c f_stride + s]. The terms are
    added in order, as :func:`lane_axpy` once per term would (the same results), but each
    row of ``y`` is loaded and stored once per eight terms, not once per term."""
    _require_lanes("lane_axpy_many", y=y, f=f, x=x)
    sig = types.void(y, y_offset, f, f_offset, f_stride, x, x_offset, x_stride, n_rows,
                     n_terms)

    def codegen(context, builder, signature, args):
        y_type, f_type, x_type = signature.args[0], signature.args[2], signature.args[5]
        y_val, y_off, f_val, f_off, f_str, x_val, x_off, x_str, n, n_t = args
        f_str, x_str, n, n_t = (_index(builder, v) for v in (f_str, x_str, n, n_t))
        py = _element_ptr(context, builder, y_type, y_val, y_off)
        pf = _element_ptr(context, builder, f_type, f_val, f_off)
        px = _element_ptr(context, builder, x_type, x_val, x_off)

        def terms_from(first, width):
            """Terms first .. first + width - 1 (width known here, first at run time)."""
            factors, bases = [], []
            for k in range(width):
                s_k = builder.add(first, ir.Constant(_I64, k))
                vec = ir.Constant(_V4, ir.Undefined)
                for c in range(4):
                    at = builder.add(builder.mul(ir.Constant(_I64, c), f_str), s_k)
                    vec = builder.insert_element(vec, builder.load(builder.gep(pf, [at])),
                                                 ir.Constant(ir.IntType(32), c))
                factors.append(vec)
                bases.append(builder.gep(px, [builder.mul(s_k, x_str)]))
            with cgutils.for_range(builder, n) as loop:
                row_y = _row(builder, py, loop.index)
                acc = builder.load(row_y, align=8)
                for k in range(width):
                    row_x = builder.load(_row(builder, bases[k], loop.index), align=8)
                    acc = builder.fadd(acc, builder.fmul(factors[k], row_x, flags=_FLAGS),
                                       flags=_FLAGS)
                builder.store(acc, row_y, align=8)

        _in_blocks(builder, n_t, terms_from)
        return context.get_dummy_value()

    return sig, codegen
