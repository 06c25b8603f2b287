"""What a new user hit (issue 9): option errors named before anything runs, plugin
commands, the version, the licence, the first-compile notice, fork-safe threading, and
training runs too short to learn."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

import vtgym
from vtgym import cli
from vtgym.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _fails(argv, capsys, *fragments):
    """main(argv) returns 2 with every fragment on stderr and no traceback."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    for f in fragments:
        assert f in err, (f, err)
    assert "Traceback" not in err
    return err


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a command gets as far as running a simulation."""
    import vtgym.simulation

    def boom(*a, **k):
        raise AssertionError("simulate() ran although an option was invalid")

    monkeypatch.setattr(vtgym.simulation, "simulate", boom)


# ----------------------------------------------------------------------------- 1. paths
@pytest.mark.parametrize(
    "args,fragments",
    [
        (["--out", "x.txt"], ["--out x.txt", ".npz"]),
        (["--out", "{tmp}/missing/run.npz"], ["--out", "does not exist"]),
        (["--plot", "{tmp}/missing/run.png"], ["--plot", "does not exist"]),
        (["--plot", "{tmp}/run.jpg"], ["--plot", ".png or .pdf or .svg"]),
        (["--out", "{tmp}"], ["--out", "is a folder"]),
        (["--irregularity-file", "{tmp}/nope.csv"], ["--irregularity-file", "no such file"]),
        (["--duration", "-1"], ["--duration"]),
        (["--speed", "0"], ["--speed"]),
        (["--seed", "-3"], ["--seed"]),
    ],
)
def test_simulate_checks_outputs_before_running(args, fragments, tmp_path, capsys,
                                                no_simulation):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    _fails(["simulate", *args], capsys, "vtgym simulate: error:", *fragments)


def test_output_names_get_their_suffix(tmp_path):
    assert cli._output_path("--out", str(tmp_path / "run"), (".npz",)) == tmp_path / "run.npz"
    assert cli._output_path("--plot", str(tmp_path / "a.PDF"), cli.PLOT_SUFFIXES).name == "a.PDF"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_folder_is_named(tmp_path, capsys, no_simulation):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        _fails(["simulate", "--out", str(ro / "r.npz")], capsys, "--out", "not writable")
    finally:
        ro.chmod(0o700)


def test_simulate_prints_the_path_it_wrote(tmp_path, capsys):
    assert main(["simulate", "--duration", "0.05", "--quiet", "--out",
                 str(tmp_path / "run")]) == 0
    assert f"saved               {tmp_path / 'run.npz'}" in capsys.readouterr().out
    assert (tmp_path / "run.npz").is_file() and not (tmp_path / "run").exists()


def test_simulate_record_rate_options(tmp_path, capsys):
    """--record-hz physics records every physics step; the default is the scenario's
    2 kHz; --forces-at-physics-rate saves the forces of every step beside it."""
    for argv, rate, full in ((["--record-hz", "physics"], 10000.0, False), ([], 2000.0, False),
                             (["--forces-at-physics-rate"], 2000.0, True)):
        out = tmp_path / "run.npz"
        assert main(["simulate", "--duration", "0.05", "--quiet", "--out", str(out),
                     *argv]) == 0
        r = vtgym.SimulationResult.load(out)
        assert r.metadata["sample_rate_hz"] == pytest.approx(rate), argv
        assert (r.physics_rate is not None) == full, argv
        if full:
            assert len(r.physics_rate["wheel_rail_force"]) == 500
    capsys.readouterr()


def test_irregularity_and_report_check_their_outputs(tmp_path, capsys):
    base = ["irregularity", "--spectrum", "china_hsr", "--length", "10"]
    _fails([*base, "--out", str(tmp_path / "no" / "p.csv")], capsys, "--out", "does not exist")
    _fails([*base, "--out", str(tmp_path / "p.txt")], capsys, "--out", ".csv")
    _fails([*base, "--out", str(tmp_path / "p.csv"), "--plot", str(tmp_path / "p.gif")],
           capsys, "--plot")
    assert not (tmp_path / "p.csv").exists()  # nothing written before the check
    run = _fake_npz(tmp_path / "run.npz")
    _fails(["report", str(run), "--out", str(tmp_path / "no" / "r.md")], capsys, "--out",
           "does not exist")
    _fails(["report", str(run), "--html", "--out", str(tmp_path / "r.md")], capsys, "--out",
           ".html")


# ----------------------------------------------------------------------------- 2. profile
def test_short_profile_is_refused_with_both_lengths(tmp_path, capsys):
    path = tmp_path / "short.csv"
    path.write_text("distance_m,elevation_mm\n0,0\n20,1\n")
    err = _fails(["simulate", "--duration", "1", "--quiet", "--irregularity-file", str(path)],
                 capsys, "--irregularity-file", "covers 0.00 to 20.00 m", "needs it up to",
                 "--extend-profile")
    assert "extend_profile" in err


def test_extend_profile_flag_maps_to_the_override(tmp_path, monkeypatch):
    import vtgym.simulation

    seen = {}

    def fake(scenario, **kw):
        seen.update(kw["overrides"])
        raise vtgym.simulation.SimulationDivergedError("stop here")

    monkeypatch.setattr(vtgym.simulation, "simulate", fake)
    assert main(["simulate", "--quiet", "--extend-profile"]) == 2
    assert seen == {"excitation.extend_profile": True}


# ----------------------------------------------------------------------------- 3. options
IRR = ["irregularity", "--length", "50"]


@pytest.mark.parametrize(
    "args,fragments",
    [
        (["--spectrum", "china_hsr", "--dx", "-1"], ["--dx -1", "> 0"]),
        (["--spectrum", "china_hsr", "--dx", "0"], ["--dx 0", "(0, 1] m"]),
        (["--spectrum", "china_hsr", "--dx", "5"], ["--dx 5", "half the shortest wavelength"]),
        (["--spectrum", "china_hsr", "--band", "a,b"], ["--band 'a,b'", "MIN,MAX"]),
        (["--spectrum", "china_hsr", "--band", "50,2"], ["--band", "0 < MIN < MAX"]),
        (["--spectrum", "china_hsr", "--band", "2"], ["--band", "two wavelengths"]),
        (["--spectrum", "fra"], ["--class is required", "1..6"]),
        (["--spectrum", "fra", "--class", "7"], ["--class 7", "1..6"]),
        (["--spectrum", "fra", "--class", "0"], ["--class 0", "1..6"]),
        (["--spectrum", "china_hsr", "--class", "3"], ["--class 3", "fra only"]),
        (["--spectrum", "china_hsr", "--component", "up"], ["--component up", "allowed:",
                                                            "vertical"]),
        (["--spectrum", "china_trunk", "--component", "gauge"], ["--component gauge",
                                                                 "vertical_left"]),
        (["--spectrum", "german_low", "--short-wave"], ["--short-wave", "china_trunk"]),
        (["--spectrum", "china_hsr", "--seed", "-1"], ["--seed -1"]),
    ],
)
def test_irregularity_option_errors_name_the_option(args, fragments, tmp_path, capsys):
    _fails([*IRR, *args, "--out", str(tmp_path / "p.csv")], capsys,
           "vtgym irregularity: error:", *fragments)
    assert not (tmp_path / "p.csv").exists()


@pytest.mark.parametrize("length", ["0", "-5", "nan", "inf", "1e12"])
def test_irregularity_length_is_checked(length, tmp_path, capsys):
    _fails(["irregularity", "--spectrum", "china_hsr", "--length", length, "--out",
            str(tmp_path / "p.csv")], capsys, "--length")


def test_argparse_errors_return_2_not_raise(capsys):
    assert main(["irregularity", "--spectrum", "nope", "--length", "1", "--out", "p.csv"]) == 2
    assert "--spectrum" in capsys.readouterr().err
    assert main(["irregularity", "--spectrum", "fra", "--class", "x", "--length", "1",
                 "--out", "p.csv"]) == 2
    assert "--class" in capsys.readouterr().err


def _fake_npz(path):
    np.savez(path, t=np.arange(3.0))  # a zip archive, but not a vtgym run
    return path


def test_report_refuses_what_is_not_a_run(tmp_path, capsys):
    csv = tmp_path / "profile.csv"
    csv.write_text("distance_m,elevation_mm\n0,0\n1,1\n")
    err = _fails(["report", str(csv)], capsys, "RUN", "CSV", "vtgym simulate --out")
    assert "pickle" not in err
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    _fails(["report", str(junk)], capsys, "RUN", "not a .npz archive")
    _fails(["report", str(_fake_npz(tmp_path / "other.npz"))], capsys, "RUN",
           "not a vtgym run")
    _fails(["report", str(tmp_path / "absent.npz")], capsys, "RUN", "no such file")
    assert zipfile.is_zipfile(tmp_path / "other.npz")


# ----------------------------------------------------------------------------- 7, 8
def test_version(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"vtgym {version('vtgym')}"


def test_licence_file_matches_the_declared_licence():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 vtgym developers" in text
    assert 'license = { text = "MIT" }' in (ROOT / "pyproject.toml").read_text()


# ----------------------------------------------------------------------------- 10. plugins
class _EP:
    def __init__(self, name, value, load):
        self.name, self.value, self._load = name, value, load

    def load(self):
        return self._load()


def _hello_register(sub):
    p = sub.add_parser("hello", help="say hello")
    p.add_argument("--who", default="world")
    p.set_defaults(func=lambda args: print(f"hello {args.who}") or 0)


def _broken_load():
    raise ImportError("No module named 'vtgym.agents'")


@pytest.fixture
def plugins(monkeypatch):
    eps = [_EP("hello", "demo:register", lambda: _hello_register),
           _EP("broken", "vtgym.agents.benchmark:register_cli", _broken_load),
           _EP("simulate", "evil:register", _broken_load)]  # never shadows a built-in
    monkeypatch.setattr(cli, "_entry_points", lambda: eps)


def test_plugin_commands_are_discovered(plugins, capsys):
    assert main(["hello", "--who", "rail"]) == 0
    assert capsys.readouterr().out.strip() == "hello rail"


def test_a_broken_plugin_leaves_other_commands_working(plugins, capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr()
    assert "scenarios:" in out.out and out.err == ""  # no warning for an unrelated command
    assert main(["broken", "suite.yaml", "--controllers", "x"]) == 2
    err = capsys.readouterr().err
    assert "'broken'" in err and "No module named 'vtgym.agents'" in err
    assert main(["--help"]) == 0  # loads every plugin; failures stay quiet
    out = capsys.readouterr()
    assert "hello" in out.out and "broken" in out.out and out.err == ""


def test_a_built_in_command_reads_no_plugins(monkeypatch, capsys):
    def unreadable():
        raise AssertionError("the plugins were read for a built-in command")

    monkeypatch.setattr(cli, "_entry_points", unreadable)
    assert main(["presets"]) == 0
    assert "scenarios:" in capsys.readouterr().out


def test_cli_does_not_import_agents():
    src = (ROOT / "vtgym" / "cli.py").read_text()
    assert "from agents" not in src and "import agents" not in src


def test_contact_command_is_lazy_and_guarded(capsys, monkeypatch):
    import types

    monkeypatch.setitem(sys.modules, "vtgym.contact.cli", None)  # "not installed"
    assert main(["contact", "--anything"]) == 2
    assert "contact command is not available" in capsys.readouterr().err

    mod = types.ModuleType("vtgym.contact.cli")
    mod.add_arguments = lambda p: p.add_argument("--radius", type=float, required=True)
    mod.run = lambda ns: print(f"radius {ns.radius}") or 0
    monkeypatch.setitem(sys.modules, "vtgym.contact", types.ModuleType("vtgym.contact"))
    monkeypatch.setitem(sys.modules, "vtgym.contact.cli", mod)
    assert main(["contact", "--radius", "0.46"]) == 0
    assert "radius 0.46" in capsys.readouterr().out
    assert main(["contact"]) == 2  # its own parser's error
    assert "--radius" in capsys.readouterr().err


# ----------------------------------------------------------------------------- 11. report
def test_two_reports_in_one_folder_coexist(tmp_path, capsys):
    import vtgym

    r = vtgym.simulate("default", duration=0.3)
    a = r.save(tmp_path / "run_a.npz")
    b = r.save(tmp_path / "run_b.npz")
    assert main(["report", str(a)]) == 0 and main(["report", str(b)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"run_a_report.md", "run_a_report_traces.png", "run_a_report_psd.png",
            "run_b_report.md", "run_b_report_traces.png", "run_b_report_psd.png"} <= names
    assert "run_a_report_psd.png" in (tmp_path / "run_a_report.md").read_text()
    assert main(["report", str(a), "--out", str(tmp_path / "x.html")]) == 0  # suffix: HTML
    assert "data:image/png;base64" in (tmp_path / "x.html").read_text()
    capsys.readouterr()


# ----------------------------------------------------------------------------- 6. notice
def _load_runtime(name="vt_runtime_test"):
    spec = importlib.util.spec_from_file_location(name, ROOT / "vtgym" / "runtime.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


KERNEL_SRC = textwrap.dedent("""
    from numba import njit

    @njit(cache=True)
    def twice(x):
        return 2.0 * x
""")

NOTICE_SCRIPT = textwrap.dedent("""
    import importlib.util, io, sys
    sys.path.insert(0, sys.argv[1])
    spec = importlib.util.spec_from_file_location("rt", sys.argv[2])
    rt = importlib.util.module_from_spec(spec); spec.loader.exec_module(rt)
    import tinykernel
    buf = io.StringIO()
    shown = rt.compile_notice("test", tinykernel.twice, stream=buf)
    again = rt.compile_notice("test", tinykernel.twice, stream=buf)
    tinykernel.twice(1.5)  # compiles and writes the cache when it was cold
    print(shown, again, repr(buf.getvalue()))
""")


def test_compile_notice_only_when_the_cache_is_cold(tmp_path):
    (tmp_path / "tinykernel.py").write_text(KERNEL_SRC)
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}

    def run():
        out = subprocess.run([sys.executable, "-c", NOTICE_SCRIPT, str(tmp_path),
                              str(ROOT / "vtgym" / "runtime.py")], capture_output=True,
                             text=True, timeout=60, env=env)
        assert out.returncode == 0, out.stderr
        return out.stdout.strip()

    cold = run()
    assert cold.startswith("True False") and (
        "vtgym: compiling test kernels (first run only, ~20-60 s; cached afterwards)" in cold)
    assert list((tmp_path / "__pycache__").glob("tinykernel.twice-*.nbi"))
    assert run() == "False False ''"  # warm: the on-disk cache is found, nothing printed


def test_compile_notice_is_silent_when_already_compiled_here():
    rt = _load_runtime()

    class Disp:  # a compiled dispatcher in this process needs no compilation
        signatures = ["(float64,)"]

    import io

    buf = io.StringIO()
    assert rt.compile_notice("x", Disp(), stream=buf) is False and buf.getvalue() == ""
    assert rt.cache_is_cold(object()) is True  # unknown object: in doubt, cold


# ----------------------------------------------------------------------------- 9. fork
FORK_SCRIPT = textwrap.dedent("""
    import os, sys
    import numpy as np
    import numba
    import vtgym
    cfg = vtgym.load_scenario("default", duration_s=0.05)
    m = vtgym.make_model(cfg, n_envs=4)  # the native batch: a parallel kernel
    m.reset()
    parent = m.step(20, 1).copy()
    print("layer", numba.threading_layer(), flush=True)
    state = [m.get_state(b) for b in range(4)]
    pid = os.fork()  # as AsyncVectorEnv's fork context does after the native batch ran
    if pid == 0:
        for b in range(4):
            m.set_state(b, state[b])
        # the same batch again in the child: it must run, and give the same numbers
        rec = m.step(20, 1)
        for b in range(4):
            m.set_state(b, state[b])
        ok = np.array_equal(m.step(20, 1), rec)
        print("child ok" if ok else "child wrong", flush=True)
        os._exit(0 if ok else 3)
    _, status = os.waitpid(pid, 0)
    print("child exit", os.waitstatus_to_exitcode(status), flush=True)
""")


def _fork_run(env_extra=None):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING")}
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, "-c", FORK_SCRIPT], capture_output=True, text=True,
                         timeout=300, env=env)
    return out.returncode, out.stdout, out.stderr


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork()")
def test_native_batch_then_fork_runs_in_the_child():
    """A process that ran the native batch (parallel kernel, numba's default layer: OpenMP
    on Linux) forks; the child runs the batch again (serially under OpenMP, with a note)
    instead of being killed."""
    rc, out, err = _fork_run()
    assert rc == 0, err
    assert "child ok" in out and "child exit 0" in out, (out, err)
    assert "Terminating" not in err
    if "layer omp" in out:
        assert "run on one thread here" in err


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork()")
def test_a_fork_safe_layer_chosen_by_the_user_keeps_threads_in_the_child():
    rc, out, err = _fork_run({"NUMBA_THREADING_LAYER": "workqueue"})
    assert rc == 0, err
    assert "layer workqueue" in out and "child exit 0" in out, (out, err)
    assert "run on one thread here" not in err


# ----------------------------------------------------------------------------- 5. training
def test_training_shorter_than_learning_starts_is_refused(monkeypatch, tmp_path, capsys):
    pytest.importorskip("stable_baselines3")  # the algorithms' default learning_starts
    T = importlib.import_module("vtgym.agents.train")  # the agents/ folder, installed

    def no_env(*a, **k):
        raise AssertionError("an env was built for a run that cannot train")

    monkeypatch.setattr(T, "_make_vec_env", no_env)
    with pytest.raises(ValueError, match=r"total timesteps = 50 .* learning_starts = 100"):
        T.check_training_length("SAC", 50, {"learning_starts": 100})
    cfg = tmp_path / "sac.yaml"
    cfg.write_text("algo: SAC\ntotal_timesteps: 100000\nalgo_kwargs: {learning_starts: 500}\n")
    assert T.main(["--config", str(cfg), "--timesteps", "200"]) == 2
    err = capsys.readouterr().err
    assert "200" in err and "learning_starts = 500" in err and "--timesteps" in err
    T.check_training_length("PPO", 10, {})  # on-policy: nothing to wait for


def test_final_model_is_validated_when_no_validation_ran(monkeypatch, tmp_path):
    pytest.importorskip("stable_baselines3")
    gym = pytest.importorskip("gymnasium")
    import yaml
    from stable_baselines3.common.vec_env import DummyVecEnv

    T = importlib.import_module("vtgym.agents.train")

    def pendulum(**kw):
        return gym.make("Pendulum-v1", max_episode_steps=5)

    monkeypatch.setattr(T, "_make_vec_env", lambda n, seed, **kw: DummyVecEnv([pendulum] * n))
    monkeypatch.setattr(T, "_make_eval_env", pendulum)
    cfg = {"algo": "SAC", "total_timesteps": 30, "n_envs": 1, "seed": 0,
           "algo_kwargs": {"learning_starts": 10, "batch_size": 8, "buffer_size": 100},
           "eval": {"seeds": [1], "speed_kmh": [300.0], "every_steps": 10_000}}
    path = T.train(cfg, out_dir=str(tmp_path))
    meta = yaml.safe_load((tmp_path / "best_model.yaml").read_text())
    assert path.exists() and len(meta["validation"]) == 1
    assert np.isfinite(meta["validation"][0][1])


def test_record_hz_errors_name_the_option(capsys, no_simulation):
    _fails(["simulate", "--record-hz", "-5", "--quiet"], capsys, "--record-hz -5",
           "numerics.record_hz = -5.0 is outside the allowed range (0, 1e+07]")
    _fails(["simulate", "--record-hz", "300", "--duration", "0.01", "--quiet"], capsys,
           "--record-hz 300: numerics.record_hz = 300 Hz must divide the physics rate "
           "10000 Hz", "303.03 Hz (every 33 steps)")
    _fails(["simulate", "--record-hz", "fast", "--quiet"], capsys, "--record-hz fast",
           "'physics'")
    _fails(["simulate", "--set", "numerics.record_hz=-3", "--duration", "0.01", "--quiet"],
           capsys, "numerics.record_hz = -3", "outside the allowed range")


# ----------------------------------------------------------------------------- issue 26
@pytest.mark.parametrize("flag,setting,fragments", [
    (["--speed", "0"], ["--set", "speed_kmh=0"], ["speed_kmh = 0", "(0, 600]"]),
    (["--speed", "-5"], ["--set", "speed_kmh=-5"], ["speed_kmh = -5", "(0, 600]"]),
    (["--speed", "inf"], ["--set", "speed_kmh=.inf"], ["speed_kmh must be finite"]),
    (["--duration", "0"], ["--set", "duration_s=0"], ["duration_s = 0", "(0, 100000]"]),
    (["--record-hz", "7"], ["--set", "numerics.record_hz=7"],
     ["numerics.record_hz = 7 Hz must divide the physics rate 10000 Hz",
      "7.0028 Hz (every 1428 steps)"]),
])
def test_a_flag_and_its_set_key_meet_the_same_rule(flag, setting, fragments, capsys,
                                                   no_simulation):
    """One validation, the config's: the flag's error names the flag and the key, the
    --set one the key; both the allowed range; nothing runs."""
    err = _fails(["simulate", *flag, "--quiet"], capsys, f"error: {flag[0]} {flag[1]}",
                 *fragments)
    assert "--set" not in err
    _fails(["simulate", *setting, "--quiet"], capsys, f"error: --set {setting[1].split('=')[0]}",
           *fragments)


def test_a_record_rate_met_from_above_says_so(capsys, monkeypatch):
    """At or above 1 kHz a rate is a floor: --record-hz 3000 (and --set numerics.record_hz=
    3000) record every 3rd step at 10 kHz, and stderr says so before the run."""
    import vtgym.simulation

    seen = []

    def fake(scenario, **kw):
        seen.append(vtgym.load_scenario(scenario, overrides=kw["overrides"]).numerics.record_hz)
        raise vtgym.simulation.SimulationDivergedError("stop here")

    monkeypatch.setattr(vtgym.simulation, "simulate", fake)
    for argv in (["--record-hz", "3000"], ["--set", "numerics.record_hz=3000"]):
        assert main(["simulate", "--quiet", *argv]) == 2
        err = capsys.readouterr().err
        assert ("note: numerics.record_hz = 3000 Hz does not divide the physics rate "
                "10000 Hz: recording every 3 physics steps, 3333.33 Hz") in err, err
    assert seen == [3000.0, 3000]
    assert main(["simulate", "--quiet", "--record-hz", "physics"]) == 2
    assert "note:" not in capsys.readouterr().err and seen[-1] is None


def test_unknown_set_keys_get_the_closest_match(capsys, no_simulation):
    _fails(["simulate", "--set", "vehcle=crh_type"], capsys,
           "--set vehcle: unknown scenario parameter(s) vehcle (did you mean 'vehicle'?); "
           "allowed: contact, control, curve")
    _fails(["simulate", "--set", "vehicle.carbody_mas_kg=3e4"], capsys,
           "vehicle.carbody_mas_kg (did you mean 'vehicle.carbody_mass_kg'?)",
           "allowed in vehicle:")
    _fails(["hunting", "--set", "vehicle.spatial.yaw_damper_damping=2e5", "--linear-only"],
           capsys, "did you mean 'vehicle.spatial.yaw_damper_damping_Ns_per_m'?")


def test_curve_on_the_vertical_model_is_refused_naming_the_spatial_one(capsys,
                                                                        no_simulation):
    for argv, where in ((["curve", "--set", "model=vertical"], "--set model: "),
                        (["--set", "curve.radius_m=7000"], "--set curve.radius_m: ")):
        _fails(["simulate", *argv, "--quiet"], capsys, f"error: {where}curve: the vertical "
               "model has no track alignment", "--set model=spatial")


def test_the_curve_preset_runs_the_spatial_model(monkeypatch):
    import vtgym.simulation

    seen = {}

    def fake(scenario, **kw):
        seen["cfg"] = vtgym.load_scenario(scenario, overrides=kw["overrides"])
        raise vtgym.simulation.SimulationDivergedError("stop here")

    monkeypatch.setattr(vtgym.simulation, "simulate", fake)
    assert main(["simulate", "curve", "--quiet"]) == 2
    assert seen["cfg"].model == "spatial" and seen["cfg"].curve.radius_m == 7000.0


def _closed_pipe_run(code: str):
    """Run ``code`` in a fresh interpreter whose stdout is a pipe closed before it writes
    (as `| head` leaves it); its exit code and stderr."""
    r, w = os.pipe()
    os.close(r)  # the reader is gone before anything is written
    try:
        proc = subprocess.run([sys.executable, "-c", code], stdout=w, stderr=subprocess.PIPE,
                              text=True, timeout=300, cwd=ROOT)
    finally:
        os.close(w)
    return proc.returncode, proc.stderr


@pytest.mark.parametrize("argv", [["presets"], ["simulate", "--duration", "0.05", "--quiet"],
                                  ["contact", "--shift-mm", "0:2:1"]])
def test_a_closed_stdout_pipe_ends_quietly_with_141(argv):
    """`vtgym simulate curve | head`: no BrokenPipeError traceback, exit code 141 (128 +
    SIGPIPE, what the shell shows for a Unix tool killed by it), for every subcommand."""
    code, err = _closed_pipe_run(f"import sys; from vtgym.cli import main; "
                                 f"sys.exit(main({argv!r}))")
    assert code == cli.EXIT_BROKEN_PIPE == 141, err
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert "Exception ignored" not in err, err


def test_a_broken_pipe_that_is_not_stdouts_is_not_hidden(monkeypatch, capsys):
    def breaks(args):
        raise BrokenPipeError("a worker's pipe")

    monkeypatch.setattr(cli, "_cmd_presets", breaks)
    with pytest.raises(BrokenPipeError, match="a worker's pipe"):
        main(["presets"])


def test_contact_checks_its_outputs_before_printing(tmp_path, capsys):
    err = _fails(["contact", "--shift-mm", "0:1:1", "--out", str(tmp_path / "nodir" / "t.csv")],
                 capsys, "--out", "does not exist")
    assert "nodir" in err
    assert capsys.readouterr().out == ""  # nothing computed, nothing printed


def test_contact_gauge_error_blames_the_gauge(capsys):
    err = _fails(["contact", "--gauge-mm", "1000", "--shift-mm", "0:1:1"], capsys,
                 "error: --gauge-mm: 1000 mm", "sits on its treads for --gauge-mm")
    assert "--back-to-back-mm:" not in err
