"""Hunting stability (vtgym.hunting, `vtgym hunting`): the eigen analysis against the
kinematic (Klingel) limit, the linear critical speed against the time domain, the
bifurcation diagram of the preset, the command line."""

import csv
import math
import re

import numpy as np
import pytest

from vtgym import hunting as H
from vtgym.cli import main
from vtgym.config import ConfigError
from vtgym.physics.spatial.vehicle import SPIN, WHEELSET1, Y, dof

FREE_WHEELSETS = {  # conical wheels, wheelsets nearly free: Klingel's kinematic oscillation
    "vehicle.spatial.wheel_profile": "cone:0.05",
    "vehicle.spatial.primary_lateral_stiffness_N_per_m": 1e3,
    "vehicle.spatial.primary_longitudinal_stiffness_N_per_m": 1e3,
    "vehicle.spatial.yaw_damper_damping_Ns_per_m": 0.0}


@pytest.fixture(scope="module")
def preset_model():
    return H._build_model(H.hunting_scenario("hunting"))


@pytest.fixture(scope="module")
def preset_critical(preset_model):
    return H.critical_speed_linear(speeds="420:520:20", model=preset_model)


def test_free_wheelset_eigenvalues_give_the_kinematic_frequency():
    """Nearly free wheelsets on conical wheels (tan gamma 0.05): four running-gear modes,
    one per wheelset, at the kinematic frequency V / lambda (Klingel, lambda from the pair's
    equivalent conicity 0.0523 and contact half-spacing), proportional to V and undamped.
    The model is 1.5 % below Klingel: the wheelset's roll rate enters the lateral creepage,
    which Klingel's planar derivation leaves out (the time domain shows the same, see
    test_spatial_model); the time-domain oscillation of the same model agrees to 0.3 %."""
    from vtgym.contact import wheelset_conicity

    m = H._build_model(H.hunting_scenario("spatial_rigid", FREE_WHEELSETS))
    conicity, e, wavelength = wheelset_conicity(m.wheelset_geometry, 1e-3)
    assert conicity == pytest.approx(0.0523, abs=5e-4)
    freqs = {}
    for kmh in (36.0, 72.0):
        f_kin = kmh / 3.6 / wavelength
        near = [md for md in H.linear_modes(m, kmh) if md.kind == "running_gear"
                and abs(md.frequency_hz / f_kin - 1) < 0.05]
        assert len(near) == 4
        for md in near:
            assert md.frequency_hz == pytest.approx(f_kin, rel=0.02)
            assert abs(md.damping_ratio) < 0.02  # kinematic: neither damped nor growing
            assert md.shares["running_gear"] > 0.75
        freqs[kmh] = np.mean([md.frequency_hz for md in near])
    assert freqs[72.0] / freqs[36.0] == pytest.approx(2.0, rel=2e-3)
    # the same model in the time domain: the leading wheelset's zero crossings
    m.speed[0] = 10.0
    m.reset()
    m.X[0, dof(WHEELSET1, Y)] += 1e-3
    H._restart_integrator(m, 0)
    rec = m.step(60000, 10)[0]
    t = m.channels.extract(rec, "t")
    y = m.channels.extract(rec, "wheelset_lateral_disp")[:, 0]
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    assert len(tc) >= 3
    assert 1.0 / np.mean(np.diff(tc)) == pytest.approx(freqs[36.0], rel=3e-3)


def test_running_state_rolls_without_creep_and_has_no_zero_eigenvalues(preset_model):
    """The linearisation point: static equilibrium with the spin rates at which every wheel
    rolls at its contact's rolling radius (no longitudinal creep); the spin angles carry no
    force and are no states, so no zero eigenvalue is left to be mistaken for a mode."""
    m = preset_model
    v = 400 / 3.6
    X, V = H.steady_running_state(m, v)
    F = m.forces(X, V, 0.0)
    spin = [dof(WHEELSET1 + i, SPIN) for i in range(4)]
    assert np.abs(F[m.static_dofs]).max() < 1e-2
    assert np.abs(F[spin]).max() < 1e-2
    r_contact = m.wheelset_geometry.solve(0.0).main("right").rolling_radius_m
    r0 = m.scenario.vehicle.wheel_radius_m
    assert np.allclose(-V[spin], v / r_contact - v / r0, rtol=1e-3)
    A, lay = H.state_matrix(m, 400.0)
    assert lay["n_pos"] == m.n_dof - 4
    lam = np.linalg.eigvals(A)
    assert np.abs(lam).min() > 1e-3
    modes = H.linear_modes(m, 400.0)
    assert all(abs(md.eigenvalue) >= H.ZERO_EIGENVALUE for md in modes)
    # below the critical speed every oscillatory mode is damped
    assert max(md.real for md in modes if md.oscillatory) < 0


def test_linear_critical_speed_is_bracketed_by_the_time_domain(preset_model, preset_critical):
    """The preset's bogie hunting mode crosses zero damping at the linear critical speed;
    5 % below it a 1 mm disturbance decays in the time domain, 5 % above it grows, and the
    decay rate below matches the eigenvalue's real part."""
    crit = preset_critical
    vc = crit["speed_kmh"]
    assert crit["status"] == "crossing"
    assert crit["mode"] == "running_gear"
    assert 420 < vc < 520  # 474.6 km/h, 3.63 Hz (this version)
    assert 3.0 < crit["frequency_hz"] < 4.5
    lo, hi = 0.95 * vc, 1.05 * vc
    re_lo = H.linear_stability(speeds=[lo], model=preset_model)[0]["max_real_1_per_s"]
    res = H.nonlinear_sweep("hunting", [lo, hi], duration_s=6.0, disturbance_mm=1.0,
                            down=False, refine=False)
    below, above = res["rows"]
    assert below["growth_up_1_per_s"] < 0 and below["amplitude_up_mm"] < 0.5
    assert above["growth_up_1_per_s"] > 0 and above["amplitude_up_mm"] > 1.0
    assert below["growth_up_1_per_s"] == pytest.approx(re_lo, abs=0.05)
    assert res["onset"]["bracket"] == (pytest.approx(lo), pytest.approx(hi))


def test_preset_bifurcation_is_subcritical(preset_critical):
    """Swept up from a 1 mm disturbance the oscillation grows from the linear critical
    speed (within 1 %); followed down from the flange-contact limit cycle (6.7 mm) it
    persists to ~376 km/h, 20 % lower: a subcritical Hopf bifurcation with hysteresis."""
    r = H.hunting_analysis("hunting", "360:520:40", duration_s=6.0)
    vc = preset_critical["speed_kmh"]
    assert r.linear["speed_kmh"] == pytest.approx(vc, abs=0.5)
    assert r.onset["speed_kmh"] == pytest.approx(vc, rel=0.01)
    assert r.case == "subcritical"
    vn = r.nonlinear["speed_kmh"]
    assert 0.7 * vc < vn < 0.9 * vc
    assert r.nonlinear["branch"] == "down"
    rows = {row["speed_kmh"]: row for row in r.rows}
    assert rows[440.0]["amplitude_up_mm"] < 0.5 < 5.0 < rows[440.0]["amplitude_down_mm"]
    assert rows[520.0]["amplitude_up_mm"] == pytest.approx(rows[520.0]["amplitude_down_mm"],
                                                           rel=0.02)
    assert rows[360.0]["amplitude_down_mm"] < 0.5


def test_linear_sweep_reports_each_speed_as_it_is_done(preset_model):
    """progress: one line per speed, in order, with that speed's time; None: silent."""
    lines = []
    rows = H.linear_stability(speeds="440:480:20", model=preset_model, progress=lines.append)
    assert [r["speed_kmh"] for r in rows] == [440.0, 460.0, 480.0]
    assert [ln.split(" ... ")[0] for ln in lines] == [
        "hunting: eigenvalues at 440 km/h (1/3)", "hunting: eigenvalues at 460 km/h (2/3)",
        "hunting: eigenvalues at 480 km/h (3/3)"]
    assert all(float(ln.split(" ... ")[1].removesuffix(" s")) >= 0 for ln in lines)
    again = H.linear_stability(speeds="440:480:20", model=preset_model)  # silent, same rows
    assert [r["max_real_1_per_s"] for r in again] == [r["max_real_1_per_s"] for r in rows]


def test_parse_speeds():
    assert np.allclose(H.parse_speeds("200:600:20"), np.arange(200, 601, 20))
    assert np.allclose(H.parse_speeds("300,250"), [250, 300])
    for bad in ("600:200:20", "200:600", "a:b:c", "200:600:0", "-5,10", ""):
        with pytest.raises(ConfigError, match="speeds"):
            H.parse_speeds(bad)
    with pytest.raises(ConfigError, match="model = spatial"):
        H.hunting_scenario("default")


def test_cli_prints_both_critical_speeds_and_writes_the_csv(tmp_path, capsys):
    out = tmp_path / "hunting.csv"
    plot = tmp_path / "bifurcation.png"
    rc = main(["hunting", "--speeds", "440:520:40", "--duration", "4", "--out", str(out),
               "--plot", str(plot)])
    captured = capsys.readouterr()
    text = captured.out
    assert rc == 0
    # long work speaks: a progress line per step on stderr, none on stdout
    progress = [ln for ln in captured.err.splitlines() if ln.startswith("hunting: ")]
    assert not [ln for ln in text.splitlines() if ln.startswith("hunting: ")]
    for i, kmh in enumerate((440, 480, 520)):
        assert any(ln.startswith(f"hunting: eigenvalues at {kmh} km/h ({i + 1}/3) ... ")
                   for ln in progress), progress
    assert any(ln.startswith("hunting: time domain upwards, 3 speeds at once: 1 of 4 s "
                             "simulated ... ") for ln in progress), progress
    assert any(ln.startswith("hunting: time domain downwards at ") for ln in progress)
    assert all(re.fullmatch(r"hunting: .+ \.\.\. \d+\.\d s", ln) for ln in progress), progress
    lines = {ln.split()[0] + " " + ln.split()[1]: ln for ln in text.splitlines()
             if ln.startswith(("linear critical", "non-linear critical"))}
    assert set(lines) == {"linear critical", "non-linear critical"}
    v_lin = float(lines["linear critical"].split()[2])
    assert v_lin == pytest.approx(474.6, abs=2.0)
    assert "km/h" in lines["non-linear critical"]
    assert "subcritical" in text
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["speed_kmh"]) for r in rows] == [440.0, 480.0, 520.0]
    for key in ("least_damping_ratio", "frequency_hz", "amplitude_up_mm", "amplitude_down_mm"):
        assert all(math.isfinite(float(r[key])) for r in rows)
    assert float(rows[0]["least_damping_ratio"]) > 0 > float(rows[1]["least_damping_ratio"])
    assert plot.stat().st_size > 10_000


def test_cli_refuses_bad_options(tmp_path, capsys):
    assert main(["hunting", "--speeds", "600:200:20"]) == 2
    assert "--speeds" in capsys.readouterr().err
    assert main(["hunting", "--out", str(tmp_path / "x.npz")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["hunting", "--duration", "1", "--speeds", "400"]) == 2
    assert "duration" in capsys.readouterr().err
