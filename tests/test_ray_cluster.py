"""``--address``: the benchmark on a Ray cluster started with ``ray start --head`` (a
one-node cluster on this machine), joined by address: the serial run's table (the ``ray``
extra; skipped without it)."""

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from conftest import assert_benchmark_tables_agree  # noqa: E402

from agents.benchmark import load_suite, run_benchmark  # noqa: E402
from agents.ray_backend import ray_executor  # noqa: E402
from agents.registry import load_controller_specs  # noqa: E402

pytestmark = pytest.mark.slow


@pytest.fixture
def head_node():
    ray.shutdown()
    here = Path(sys.executable).parent / "ray"  # the ray command of this environment
    exe = str(here) if here.is_file() else shutil.which("ray")
    if exe is None:
        pytest.skip("no ray command")
    temp = tempfile.mkdtemp(prefix="vtr", dir="/tmp")  # Unix sockets: short paths
    env = dict(os.environ, RAY_AUTH_MODE="disabled")
    out = subprocess.run([exe, "start", "--head", "--num-cpus", "2", "--port", "6391",
                          "--include-dashboard=false", "--disable-usage-stats",
                          f"--temp-dir={temp}"],
                         capture_output=True, text=True, env=env, timeout=120)
    m = re.search(r"--address='([^']+)'", out.stdout + out.stderr)
    if out.returncode or m is None:
        pytest.skip(f"ray start failed here: {(out.stdout + out.stderr)[-500:]}")
    old = os.environ.get("RAY_AUTH_MODE")
    os.environ["RAY_AUTH_MODE"] = "disabled"
    yield m.group(1)
    ray.shutdown()
    subprocess.run([exe, "stop", "--force"], capture_output=True, env=env, timeout=120)
    if old is None:
        os.environ.pop("RAY_AUTH_MODE", None)
    else:
        os.environ["RAY_AUTH_MODE"] = old
    shutil.rmtree(temp, ignore_errors=True)


def test_benchmark_on_a_started_cluster_joined_by_address(head_node):
    suite = load_suite("vertical_v1")
    suite = replace(suite, seeds=suite.seeds[:2], speeds_kmh=(300.0,), duration_s=5.5,
                    spectra=suite.spectra[:1], plot_case={})
    specs = load_controller_specs()
    fanned = run_benchmark(suite, ["skyhook"], specs, log=lambda *_: None,
                           executor=ray_executor(head_node))
    assert ray.get_runtime_context().gcs_address == head_node  # joined, not a local Ray
    serial = run_benchmark(suite, ["skyhook"], specs, log=lambda *_: None)
    assert_benchmark_tables_agree(serial, fanned)  # to 1e-9 (fresh vs cached kernels)
