"""The first-compile notice (vtgym.runtime.compile_notice): one per set of cold kernels, so a
vector env built after the single env announces its parallel step; each entry point quotes
the time measured for it on a cold cache."""

import importlib.util
import io
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _fresh_runtime():
    """runtime.py as a new module: its own record of what was announced."""
    spec = importlib.util.spec_from_file_location("vt_runtime_notice", ROOT / "vtgym" /
                                                  "runtime.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _kernel(module: str, name: str):
    """A stand-in for a numba dispatcher without an on-disk cache (cold) of the function
    ``module.name``."""
    def f():
        pass

    f.__module__, f.__name__ = module, name

    class Kernel:
        py_func = f
        signatures = []
        targetoptions = {}

    return Kernel()


SPATIAL = [_kernel("vtgym.physics.spatial.kernels", n)
           for n in ("accelerations", "run_batch_serial", "fd_jacobian")]
ENV_STEP = _kernel("vtgym.envs.step_kernels", "env_step")
ENV_STEP_PARALLEL = _kernel("vtgym.envs.step_kernels", "env_step_parallel")


def test_vector_env_after_single_env_gets_its_own_notice():
    rt = _fresh_runtime()
    buf = io.StringIO()
    assert rt.compile_notice("environment", *SPATIAL, ENV_STEP, stream=buf)
    assert not rt.compile_notice("environment", *SPATIAL, ENV_STEP, stream=buf)  # once
    for k in (*SPATIAL, ENV_STEP):  # the single env ran: compiled in this process
        k.signatures = ["()"]
    try:
        assert rt.compile_notice("environment", *SPATIAL, ENV_STEP_PARALLEL, stream=buf)
    finally:
        for k in (*SPATIAL, ENV_STEP):
            k.signatures = []
    single, vector = buf.getvalue().splitlines()
    assert (f"the single env of the spatial model took "
            f"{rt._seconds(rt.COLD_COMPILE_S[('env', 'spatial')])} on " in single)
    parallel = rt._seconds(rt.COLD_COMPILE_S[("parallel step", "spatial")])
    assert ("a vector env's parallel step, after the single env of the spatial model "
            f"compiled the rest, took {parallel}" in vector)
    for line in (single, vector):
        assert line.startswith("vtgym: compiling environment kernels (first run only; from "
                               "a cold cache ")
        assert line.endswith(f" on {rt.COLD_COMPILE_MACHINE}; cached afterwards)")


def test_each_entry_point_quotes_its_measured_cold_time():
    rt = _fresh_runtime()
    assert all(0 < low <= high for low, high in rt.COLD_COMPILE_S.values())
    vertical = [_kernel("vtgym.physics.vertical.kernels", "accelerations")]
    cases = {("simulate", "vertical"): ("vertical model", vertical),
             ("simulate", "spatial"): ("spatial model", SPATIAL),
             ("env", "vertical"): ("environment", [*vertical, ENV_STEP]),
             ("vector env", "spatial"): ("environment", [*SPATIAL, ENV_STEP_PARALLEL]),
             ("hunting", "spatial"): ("hunting analysis", [])}
    for key, (what, kernels) in cases.items():
        text = rt.cold_compile_estimate(what, kernels)
        assert text.startswith("first run only; from a cold cache "), text
        assert f" took {rt._seconds(rt.COLD_COMPILE_S[key])} on " in text
        assert key[0] == "hunting" or f"of the {key[1]} model" in text
    assert rt._seconds((43, 51)) == "43-51 s" and rt._seconds((27, 27)) == "27 s"
    # an entry point without a measurement keeps the general range
    assert rt.cold_compile_estimate("test", []) == "first run only, ~20-60 s"


def test_set_up_that_outlasts_a_few_seconds_says_so_and_a_quick_one_stays_quiet():
    """notice_if_slow: the message after the delay, then the time taken; nothing for a block
    that ends sooner, nor where a compile notice has already explained the wait."""
    import io
    import time

    from vtgym import runtime
    from vtgym.runtime import notice_if_slow

    out = io.StringIO()
    with notice_if_slow("building something", after_s=0.05, stream=out):
        time.sleep(0.3)
    lines = out.getvalue().splitlines()
    assert lines[0] == "vtgym: building something ..."
    assert lines[1].startswith("vtgym: building something: done in ")
    quiet = io.StringIO()
    with notice_if_slow("quick", after_s=1.0, stream=quiet):
        pass
    assert quiet.getvalue() == ""
    explained = io.StringIO()
    with notice_if_slow("compiling anyway", after_s=0.05, stream=explained):
        runtime._compile_notices += 1  # as compile_notice does when it prints
        time.sleep(0.2)
    assert explained.getvalue() == ""
