"""Tuples handed to compiled functions by reference (vtgym.physics.byref): the callee sees
the caller's arrays themselves (its writes are the caller's) and every member's value
(booleans, integers, nested named tuples); the call passes one pointer where the tuple
would be dozens of words; anything but a tuple is refused by name when compiling."""

from __future__ import annotations

import re
from collections import namedtuple

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from vtgym.physics.byref import by_reference, dereference

Pair = namedtuple("Pair", ["left", "right"])


@njit(_nrt=False)
def _callee(ref, scale):
    a, b, flag, count, pair = dereference(ref)
    for i in range(a.shape[0]):
        a[i] *= scale  # the caller's array
    total = 0.0
    for i in range(b.shape[0]):
        total += b[i]
    if flag:
        total += count
    return total + pair.left[0] + pair.right[1, 1]


@njit
def _caller(a, b, flag, count, pair, scale):
    return _callee(by_reference((a, b, flag, count, pair)), scale)


def test_callee_sees_the_tuple_and_writes_the_callers_arrays():
    a = np.arange(5.0)
    b = np.array([0.5, 0.25, 0.125])
    pair = Pair(np.array([10.0]), np.arange(4.0).reshape(2, 2))
    total = _caller(a, b, True, 7, pair, 2.0)
    assert total == 0.875 + 7 + 10.0 + 3.0
    assert np.array_equal(a, 2.0 * np.arange(5.0))
    assert _caller(a, b, False, 7, pair, 1.0) == 0.875 + 13.0


@njit(_nrt=False)
def _sum_many(ref):
    arrays = dereference(ref)
    return arrays[0][0] + arrays[19][0]


@njit
def _call_many(a):
    return _sum_many(by_reference((a, a, a, a, a, a, a, a, a, a, a, a, a, a, a, a, a, a, a, a)))


def test_the_call_passes_one_pointer_not_the_tuples_words():
    a = np.ones(3)
    assert _call_many(a) == 2.0
    ir = next(iter(_sum_many.inspect_llvm().values()))
    define = next(line for line in ir.splitlines()
                  if line.startswith("define") and "_sum_many" in line)
    params = re.search(r"\((.*)\)", define).group(1).count(",") + 1
    # numba's calling convention: return slot, exception slot, then the argument: one
    # pointer (the tuple itself would be 20 arrays x 7 words)
    assert params <= 4


def test_anything_but_a_tuple_is_refused_by_name():
    @njit
    def bad(a):
        return by_reference(a)

    with pytest.raises(TypingError, match="by_reference takes a tuple"):
        bad(np.ones(2))

    @njit
    def bad_deref(a):
        return dereference(a)

    with pytest.raises(TypingError, match="dereference takes a by_reference pointer"):
        bad_deref(np.ones(2))
