"""Spatial runs through the interface: summary, metrics (lateral ride, Q/P, wheel unloading,
wheelset lateral force), plots, `vtgym report`, and `vtgym simulate --irregularity-file`
with the five-column rail geometry (and the two-column profile) for both models."""

from __future__ import annotations

import numpy as np
import pytest

import vtgym
from vtgym import metrics as M
from vtgym.cli import main
from vtgym.excitation import read_geometry_csv, write_geometry_csv, write_profile_csv
from vtgym.simulation import SimulationResult, is_spatial_arrays

VERTICAL_SUMMARY_KEYS = {
    "duration_s", "distance_m", "carbody_acc_max_abs_m_s2", "carbody_acc_rms_m_s2",
    "carbody_acc_ends_max_abs_m_s2", "wheel_rail_force_max_N", "wheel_rail_force_min_N",
    "static_wheel_force_N", "wheel_unloading_max", "secondary_stroke_max_abs_m",
    "wall_time_s", "real_time_factor"}
LATERAL_SUMMARY_KEYS = {
    "carbody_lateral_acc_max_abs_m_s2", "carbody_lateral_acc_rms_m_s2",
    "carbody_lateral_acc_ends_max_abs_m_s2", "lateral_wheel_rail_force_max_abs_N",
    "derailment_coefficient_max", "wheelset_lateral_force_max_abs_N", "static_axle_load_N",
    "wheelset_lateral_force_limit_N", "wheelset_lateral_disp_max_abs_m",
    "secondary_lateral_stroke_max_abs_m"}


@pytest.fixture(scope="module")
def spatial_run():
    return vtgym.simulate("spatial_rigid", duration=1.0, record_hz="physics")


@pytest.fixture(scope="module")
def vertical_run():
    return vtgym.simulate("default", duration=1.0, record_hz="physics")


# ----------------------------------------------------------------------------- summary
def test_spatial_summary_keys_and_values(spatial_run):
    r = spatial_run
    s = r.summary()
    assert set(s) == VERTICAL_SUMMARY_KEYS | LATERAL_SUMMARY_KEYS
    assert all(np.isfinite(v) for v in s.values())
    a = r.arrays
    P0 = r.static_wheel_force
    assert P0.shape == (4, 2)
    assert s["wheel_rail_force_max_N"] == a["wheel_rail_force"].max()
    assert s["static_axle_load_N"] == pytest.approx(2 * P0.mean())
    assert s["wheelset_lateral_force_limit_N"] == pytest.approx(10e3 + 2 * P0.mean() / 3)
    assert 0.0 < s["derailment_coefficient_max"] < 1.0
    assert s["wheelset_lateral_force_max_abs_N"] == np.abs(a["axle_lateral_force"]).max()
    assert 0 < s["wheelset_lateral_force_max_abs_N"] < s["wheelset_lateral_force_limit_N"]
    assert 0 < s["carbody_lateral_acc_rms_m_s2"] <= s["carbody_lateral_acc_max_abs_m_s2"]
    assert 0 < s["wheelset_lateral_disp_max_abs_m"] < 0.01
    text = r.format_summary()
    for fragment in ("car-body lat. acc", "Q/P max", "wheelset |H| max", "wheelset lateral",
                     "max unloading"):
        assert fragment in text


def test_vertical_summary_and_metrics_unchanged(vertical_run):
    r = vertical_run
    assert not is_spatial_arrays(r.arrays)
    assert set(r.summary()) == VERTICAL_SUMMARY_KEYS
    a = r.arrays
    ends = np.column_stack([a["carbody_acc_front"], a["carbody_acc_rear"]])
    ref = M.evaluate_run(a["t"], a["carbody_acc"], a["wheel_rail_force"], r.static_wheel_force,
                         a["x_lead"], carbody_acc_ends=ends, speed_kmh=r.metadata["speed_kmh"])
    got = r.metrics()
    assert list(got) == list(ref)
    assert all(got[k].to_dict() == ref[k].to_dict() for k in ref)
    assert "lateral" not in r.format_summary()


# ----------------------------------------------------------------------------- metrics
def test_spatial_metrics_lateral_ride_and_safety(spatial_run):
    r = spatial_run
    a = r.arrays
    ms = r.metrics()
    for name in ("weighted_rms_Wb", "weighted_rms_Wd_lateral", "weighted_rms_Wd_lat_front",
                 "weighted_rms_Wd_lat_rear", "wheel_load_reduction", "wheel_rail_force_max",
                 "derailment_coefficient", "wheelset_lateral_force", "overturning_coefficient"):
        assert name in ms and np.isfinite(ms[name].value), name
    fs = r.metadata["sample_rate_hz"]
    for j, name in enumerate(("weighted_rms_Wd_lateral", "weighted_rms_Wd_lat_front",
                              "weighted_rms_Wd_lat_rear")):
        assert ms[name].value > 0 and ms[name].limit == M.LIMITS["weighted_rms_Wd"][0]
        assert ms[name].value == pytest.approx(
            M.weighted_rms(a["carbody_lateral_acc"][:, j], fs, "Wd"))
    qp = ms["derailment_coefficient"]
    assert 0.0 < qp.value < 1.0 and qp.limit == 0.8 and qp.passed
    P, Q = a["wheel_rail_force"], a["lateral_wheel_rail_force"]
    assert qp.value == pytest.approx((np.abs(Q) / P).max())
    assert qp.value == pytest.approx(r.summary()["derailment_coefficient_max"])
    assert a["derailment_coefficient"].max() <= qp.value + 1e-12  # the flange-side channel
    h = ms["wheelset_lateral_force"]
    axle_kN = 2 * r.static_wheel_force.mean() / 1e3
    assert h.limit == pytest.approx((10 + axle_kN / 3) * 1e3)  # Prud'homme, metrics.md s. 3
    assert h.value == pytest.approx(np.abs(a["axle_lateral_force"]).max(), rel=1e-12)
    assert 0 < h.value < h.limit and h.passed
    dpp = ms["wheel_load_reduction"]
    assert dpp.limit == M.wheel_load_reduction_limit(300.0)[0]
    assert dpp.value == pytest.approx(a["wheel_unloading"].max(), rel=1e-6)
    assert 0 < dpp.value < dpp.limit
    assert 0 <= ms["overturning_coefficient"].value < 0.8
    # the groups the report uses
    groups = {k: M.metric_group(k) for k in ms}
    assert groups["weighted_rms_Wd_lateral"] == "ride_lateral"
    assert groups["derailment_coefficient"] == groups["wheel_load_reduction"] == "safety"
    assert groups["weighted_rms_Wb"] == "ride_vertical"


def test_lateral_ride_metrics_on_a_harmonic():
    fs, f, amp = 1000.0, 2.0, 0.3
    t = np.arange(0, 10.0, 1 / fs)
    acc = amp * np.sin(2 * np.pi * f * t)
    x = 80.0 * t
    ms = M.lateral_ride_metrics(t, np.column_stack([acc, 0.5 * acc, 2 * acc]), x)
    # spectral summation reads a Hann-spread line about 2.3 % high (see test_metrics)
    assert ms["sperling_lateral"].value == pytest.approx(
        M.sperling_harmonic(amp, f, "lateral"), rel=0.03)
    assert ms["sperling_lateral_ends"].value == pytest.approx(
        M.sperling_harmonic(2 * amp, f, "lateral"), rel=0.03)
    assert ms["sperling_lateral"].limit == 2.5
    wd = abs(M.weighting_response("Wd", f))
    aw = M.lateral_ride_metrics(t, acc, x, skip_s=5.0)["weighted_rms_Wd_lateral"].value
    assert aw == pytest.approx(amp / np.sqrt(2) * wd, rel=0.02)
    assert ms["carbody_lateral_acc_peak"].value == pytest.approx(2 * amp, rel=0.02)


def test_spatial_safety_indices_on_hand_built_forces():
    """Forces in the model's convention (lateral towards the right rail +): the left
    wheel pushing its rail outwards has Q < 0."""
    n = 50
    t = np.arange(n) * 1e-3
    P = np.full((n, 4, 2), 60e3)
    Q = np.zeros((n, 4, 2))
    Q[10, 0, 0], Q[10, 0, 1] = -30e3, 5e3  # wheelset 1: flanging on the left
    P[10, 0, 0] = 40e3
    ms = M.evaluate_spatial_run(t, np.zeros(n), np.zeros((n, 3)), P, Q,
                                np.full((4, 2), 60e3), 80.0 * t, speed_kmh=300.0)
    assert ms["derailment_coefficient"].value == pytest.approx(30 / 40)
    assert ms["wheelset_lateral_force"].value == pytest.approx(25e3)  # |Q_L + Q_R|
    assert ms["wheelset_lateral_force"].limit == pytest.approx((10 + 120 / 3) * 1e3)
    assert ms["wheel_load_reduction"].value == pytest.approx(1 / 3)
    assert ms["overturning_coefficient"].value == pytest.approx(20 / 100)
    ql, qr = M.outward_lateral_forces(Q)
    assert ql[10, 0] == 30e3 and qr[10, 0] == 5e3


# ----------------------------------------------------------------------------- plot, report
def test_spatial_plot_and_report(spatial_run, tmp_path):
    r = spatial_run
    r.plot(tmp_path / "run.png")
    assert (tmp_path / "run.png").stat().st_size > 10_000
    path = r.save(tmp_path / "run.npz")
    back = SimulationResult.load(path)
    assert is_spatial_arrays(back.arrays) and back.static_wheel_force.shape == (4, 2)
    assert main(["report", str(path)]) == 0
    text = (tmp_path / "run_report.md").read_text()
    for fragment in ("## Ride comfort: vertical", "## Ride comfort: lateral",
                     "## Running safety", "| weighted_rms_Wd_lateral |",
                     "| derailment_coefficient |", "| wheelset_lateral_force |",
                     "| wheel_load_reduction |", "Prud'homme", "run_report_lateral.png"):
        assert fragment in text, fragment
    lateral = text.split("## Ride comfort: lateral")[1].split("## Running safety")[0]
    assert "weighted_rms_Wd_lat_front" in lateral and "derailment" not in lateral
    for stem in ("traces", "psd", "lateral"):
        assert (tmp_path / f"run_report_{stem}.png").exists()
    assert main(["report", str(path), "--html", "--out", str(tmp_path / "r.html")]) == 0
    html = (tmp_path / "r.html").read_text()
    assert "<h2>Ride comfort: lateral</h2>" in html and html.count("data:image/png") == 3


def test_vertical_report_keeps_one_table(vertical_run, tmp_path):
    path = vertical_run.save(tmp_path / "v.npz")
    assert main(["report", str(path)]) == 0
    text = (tmp_path / "v_report.md").read_text()
    assert "## " not in text and text.count("| index |") == 1
    assert not (tmp_path / "v_report_lateral.png").exists()


# ----------------------------------------------------------------------------- CLI files
def _geometry(path, x0=-100.0, x1=150.0, lateral=True):
    x = np.arange(x0, x1, 0.25)
    zl, zr = 1e-3 * np.sin(x / 5), 1e-3 * np.sin(x / 7 + 1)
    yl = 2e-3 * np.sin(x / 11) if lateral else np.zeros_like(x)
    yr = yl + (5e-4 * np.sin(x / 3) if lateral else 0)
    write_geometry_csv(path, x, zl, zr, yl, yr)
    return x, zl, zr


def test_five_column_file_round_trip_spatial(tmp_path, capsys):
    f = tmp_path / "rails.csv"
    _geometry(f)
    out = tmp_path / "s.npz"
    assert main(["simulate", "spatial_rigid", "--irregularity-file", str(f), "--duration",
                 "0.5", "--quiet", "--out", str(out)]) == 0
    assert "note:" not in capsys.readouterr().err
    got = SimulationResult.load(out)
    assert got.metadata["irregularity_file"] == str(f)
    ref = vtgym.simulate("spatial_rigid", duration=0.5, profile=read_geometry_csv(f))
    for k in ("wheel_rail_force", "lateral_wheel_rail_force", "wheelset_lateral_disp"):
        np.testing.assert_array_equal(got.arrays[k], ref.arrays[k])
    assert np.abs(got.arrays["wheelset_lateral_disp"]).max() > 5e-4  # the alignment acts
    # the random profile is replaced, not added to
    rand = vtgym.simulate("spatial_rigid", duration=0.5)
    assert not np.allclose(rand.arrays["wheel_rail_force"], got.arrays["wheel_rail_force"])


def test_short_five_column_file_needs_extend_profile(tmp_path, capsys):
    f = tmp_path / "short.csv"
    _geometry(f, x1=20.0)
    argv = ["simulate", "spatial_rigid", "--irregularity-file", str(f), "--duration", "0.5",
            "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--irregularity-file" in err and "--extend-profile" in err
    assert main(argv + ["--extend-profile"]) == 0


def test_two_column_file_on_the_spatial_model_loads_both_rails(tmp_path):
    f = tmp_path / "profile.csv"
    x = np.arange(-100.0, 150.0, 0.25)
    write_profile_csv(f, x, 1e-3 * np.sin(x / 5))
    out = tmp_path / "s2.npz"
    assert main(["simulate", "spatial_rigid", "--irregularity-file", str(f), "--duration",
                 "0.5", "--quiet", "--out", str(out)]) == 0
    a = SimulationResult.load(out).arrays
    P = a["wheel_rail_force"]
    assert P.max() - P.min() > 500.0  # the profile excites
    np.testing.assert_allclose(P[..., 0], P[..., 1], atol=1.0)  # same on both rails
    assert np.abs(a["axle_lateral_force"]).max() < 1.0


def test_five_column_file_on_the_vertical_model_uses_the_mean_rail(tmp_path, capsys):
    f = tmp_path / "rails.csv"
    _geometry(f)
    out = tmp_path / "v.npz"
    assert main(["simulate", "--irregularity-file", str(f), "--duration", "0.5", "--quiet",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    notes = [line for line in err.splitlines() if "note:" in line]
    assert len(notes) == 1 and "mean vertical of the two rails" in notes[0]
    g = read_geometry_csv(f)
    z = 0.5 * (g["left_vertical_m"] + g["right_vertical_m"])
    ref = vtgym.simulate("default", duration=0.5, profile=(g["distance_m"], z))
    np.testing.assert_array_equal(SimulationResult.load(out).arrays["wheel_rail_force"],
                                  ref.arrays["wheel_rail_force"])


def test_two_column_file_on_the_vertical_model_as_before(tmp_path, capsys):
    f = tmp_path / "profile.csv"
    x = np.arange(-100.0, 150.0, 0.25)
    write_profile_csv(f, x, 1e-3 * np.sin(x / 5))
    out = tmp_path / "v2.npz"
    assert main(["simulate", "--irregularity-file", str(f), "--duration", "0.5", "--quiet",
                 "--out", str(out)]) == 0
    assert "note:" not in capsys.readouterr().err
    got = SimulationResult.load(out)
    ref = vtgym.simulate("default", duration=0.5, irregularity_file=f)
    np.testing.assert_array_equal(got.arrays["wheel_rail_force"],
                                  ref.arrays["wheel_rail_force"])
    assert got.metadata["irregularity_file"] == str(f)
