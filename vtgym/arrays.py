"""Checks of the arrays that cross into compiled code.

The kernels run without bounds checks (numba's default): an action of the wrong shape, a
snapshot array of another run's size or a non-numeric value would read and write past the
ends of the preallocated state and corrupt the process's memory long after the call that
brought it. Every array a user hands in — actions, controller outputs, snapshots, reset
options, per-run vehicle values — is checked here, in Python, before any compiled call: its
type, dtype, exact shape and finiteness. A mismatch is a :class:`ValueError` that names who
was called, what was expected and what was given.

Shapes are compared exactly: a value that would fit only by guessing (a scalar for one
actuator, ``(n_envs,)`` for ``(n_envs, 1)``, ``(1, n)`` for ``(n,)``) is refused.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["as_float_array", "as_finite_number", "as_whole_number", "check_state_array",
           "controller_forces", "describe_value"]

# dtype kinds that are numbers a force or a state can be made of: signed and unsigned
# integers and reals (float16 and float32 are widened to float64)
_NUMERIC_KINDS = "iuf"


def describe_value(value) -> str:
    """A short description of ``value`` for an error message (its type, shape and dtype;
    not its contents, which may be large)."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    if isinstance(value, dict):
        return f"a dict of {len(value)} key(s)"
    if isinstance(value, (list, tuple)):
        return f"a {type(value).__name__} of {len(value)} item(s)"
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def as_float_array(value, shape: tuple, who: str, what: str = "value", *,
                   finite: bool = True, hint: str | None = None) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of exactly ``shape``, or a ValueError.

    ``who`` names the function or env that was called (``"ActiveSuspensionEnv.step"``),
    ``what`` the argument (``"action"``); ``hint`` (optional) what the axes hold, for the
    message. Refused: booleans, strings, objects, complex numbers, ragged lists, a
    different shape (no broadcasting, no reshaping), and with ``finite`` NaN or +-inf.
    """
    shape = tuple(int(n) for n in shape)
    if isinstance(value, (str, bytes, dict, set)) or value is None:
        raise ValueError(f"{who}: {what} must be an array of shape {shape}, got "
                         f"{describe_value(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # a ragged list, an unconvertible object
        raise ValueError(f"{who}: {what} must be an array of shape {shape}, got "
                         f"{describe_value(value)} ({exc})") from None
    if arr.dtype.kind not in _NUMERIC_KINDS:
        kind = {"b": "booleans", "c": "complex numbers", "O": "Python objects",
                "U": "strings", "S": "bytes"}.get(arr.dtype.kind, f"dtype {arr.dtype}")
        raise ValueError(f"{who}: {what} must hold real numbers (float or int), got "
                         f"{kind} (dtype {arr.dtype}, shape {arr.shape})")
    if arr.shape != shape:
        held = f" ({hint})" if hint else ""
        raise ValueError(f"{who}: {what} must have shape {shape}{held}, got shape "
                         f"{arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if finite and arr.size and not np.isfinite(arr).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{who}: {what} must be finite, got {arr[where]} at index "
                         f"{where if len(where) != 1 else where[0]}")
    return arr


def as_finite_number(value, who: str, what: str) -> float:
    """``value`` as a finite float (a Python or numpy real number, or a 0-d array), or a
    ValueError naming ``what``."""
    if isinstance(value, (bool, np.bool_)) or not (
            isinstance(value, numbers.Real)
            or (isinstance(value, np.ndarray) and value.shape == ()
                and value.dtype.kind in _NUMERIC_KINDS)):
        raise ValueError(f"{who}: {what} must be a real number, got {describe_value(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{who}: {what} must be finite, got {x}")
    return x


def as_whole_number(value, who: str, what: str, lo: int | None = None,
                    hi: int | None = None) -> int:
    """``value`` as an int (an integer, or a real number with no fractional part) in
    [``lo``, ``hi``], or a ValueError naming ``what`` and the range."""
    span = (f" in [{lo}, {hi}]" if lo is not None and hi is not None
            else f" >= {lo}" if lo is not None else f" <= {hi}" if hi is not None else "")
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{who}: {what} must be a whole number{span}, got {value!r}")
    if isinstance(value, numbers.Integral):
        k = int(value)
    else:
        x = as_finite_number(value, who, what)
        if x != math.floor(x):
            raise ValueError(f"{who}: {what} must be a whole number{span}, got {x}")
        k = int(x)
    if (lo is not None and k < lo) or (hi is not None and k > hi):
        raise ValueError(f"{who}: {what} = {k} must be{span}")
    return k


def check_state_array(value, expected: np.ndarray, who: str, key: str, *,
                      finite: bool = False) -> None:
    """Refuse ``value`` as the snapshot entry ``key`` where ``expected`` (the live entry)
    stands: not an array, another shape (no broadcasting: a scalar would fill a whole
    state), a dtype that does not cast to the live one's kind (booleans stay booleans,
    integers integers), and with ``finite`` a NaN or +-inf."""
    expected = np.asarray(expected)
    if not isinstance(value, (np.ndarray, numbers.Number, np.generic)):
        raise ValueError(f"{who}: state[{key!r}] must be an array of shape {expected.shape} "
                         f"and dtype {expected.dtype}, got {describe_value(value)}")
    arr = np.asarray(value)
    if arr.shape != expected.shape:
        raise ValueError(f"{who}: state[{key!r}] must have shape {expected.shape}, got "
                         f"shape {arr.shape} (a snapshot of another model or batch?)")
    ok = (arr.dtype == expected.dtype
          or (expected.dtype.kind == "f" and arr.dtype.kind in "iuf")
          or (expected.dtype.kind in "iu" and arr.dtype.kind in "iu"))
    if not ok:
        raise ValueError(f"{who}: state[{key!r}] must have dtype {expected.dtype}, got "
                         f"{arr.dtype}")
    if finite and arr.dtype.kind == "f" and not np.isfinite(arr).all():
        raise ValueError(f"{who}: state[{key!r}] must be finite (it holds NaN or inf)")


def controller_forces(controller, output, actuator_names, t: float) -> np.ndarray:
    """A controller's ``output`` checked before it reaches the actuators: exactly one
    finite force per actuator (``actuator_names``), real numbers; ValueError naming the
    controller, the simulated time ``t`` and what came back."""
    name = getattr(controller, "name", type(controller).__name__)
    return as_float_array(output, (len(actuator_names),),
                          f"controller {name!r} at t = {t:.4f} s", "its output",
                          hint=f"one force in N per actuator: {', '.join(actuator_names)}")
