"""Nothing a user hands in crashes the process: thousands of random actions (shapes, dtypes,
lists, scalars, NaN, +-inf, 1e300, empty arrays), reset options, snapshots and controller
outputs for both models, single and vector env, the SB3 adapter and ``simulate``
(``tests/fuzz_driver.py``). Each target runs in its own subprocess with a timeout: a
segfault, a heap corruption that glibc finds at exit (``free(): invalid pointer``, which
a wrong-shaped action used to cause) or a hang fails the test with the driver's output,
instead of killing the suite."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

DRIVER = Path(__file__).with_name("fuzz_driver.py")

TARGETS = [
    ("vertical-single", 2000, False),
    ("vertical-vector", 2000, False),
    ("vertical-sb3", 1000, False),
    ("vertical-simulate", 500, True),
    ("spatial-single", 1000, True),
    ("spatial-vector", 1000, True),
    ("spatial-simulate", 200, True),
]


@pytest.mark.parametrize("target, n_cases", [
    pytest.param(t, n, marks=pytest.mark.slow) if slow else (t, n) for t, n, slow in TARGETS])
def test_fuzzed_inputs_are_accepted_or_refused_clearly(target, n_cases):
    # the kernels come from numba's on-disk cache (compiled by the first test that needs
    # them); a cold cache adds up to ~2 min of compilation to the first target of a model
    proc = subprocess.run([sys.executable, str(DRIVER), target, "--cases", str(n_cases),
                           "--seed", "0", "--hang-s", "540"],
                          capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{target}: exit code {proc.returncode}\n{out[-4000:]}"
    summary = [line for line in proc.stdout.splitlines() if line.startswith("fuzz ok")]
    assert summary, out[-4000:]
    # both outcomes were exercised: the fuzz is not all refusals
    assert not re.search(r"(?<!\d)0 (accepted|refused)", summary[0]), summary[0]


def test_driver_contract_matches_the_checks_of_vtgym_arrays():
    """The driver's independent rule and vtgym.arrays.as_float_array agree on a sample of
    the values it generates (the fuzz asserts the env behaves by the rule)."""
    import numpy as np

    sys.path.insert(0, str(DRIVER.parent))
    try:
        import fuzz_driver
    finally:
        sys.path.pop(0)
    from vtgym.arrays import as_float_array

    rng = np.random.default_rng(1)
    agree = 0
    for _ in range(3000):
        v = fuzz_driver.random_value(rng, (4, 2))
        expected = fuzz_driver.contract_accepts(v, (4, 2))
        try:
            out = as_float_array(v, (4, 2), "f", "x")
            got = True
            assert out.dtype == np.float64 and out.flags.c_contiguous
        except ValueError:
            got = False
        assert got == expected, fuzz_driver.describe(v)
        agree += 1
    assert agree == 3000
    # the ambiguities are refused, not guessed
    for v, shape in ((np.zeros(4), (4, 1)), (0.0, (1,)), (np.zeros((1, 2)), (2,)),
                     (np.zeros((2, 1)), (2,)), ([[0.0, 0.0]], (2,))):
        with pytest.raises(ValueError, match=r"must have shape"):
            as_float_array(v, shape, "f", "x")
