"""``vtgym contact`` (vtgym.contact.cli: add_arguments, run)."""

from __future__ import annotations

import argparse
import csv

import pytest

from vtgym.contact.cli import add_arguments, run

GEOMETRY_COLUMNS = ["y_mm", "roll_rad", "r_left_mm", "r_right_mm", "delta_r_mm",
                    "contact_angle_left_rad", "contact_angle_right_rad",
                    "rail_contact_y_left_mm", "rail_contact_y_right_mm", "n_contacts_left",
                    "n_contacts_right"]
LOAD_COLUMNS = ["normal_force_left_N", "a_left_mm", "b_left_mm", "creep_long_left",
                "creep_lat_left", "spin_left_1pm", "Fx_left_N", "Fy_left_N",
                "normal_force_right_N", "Fy_right_N"]


def _run(argv):
    p = argparse.ArgumentParser(prog="vtgym contact")
    add_arguments(p)
    return run(p.parse_args(argv))


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_manchester_benchmark_command(tmp_path, capsys):
    out, png = tmp_path / "table.csv", tmp_path / "geometry.png"
    rc = _run(["--wheel", "S1002", "--rail", "UIC60", "--inclination", "1/40",
               "--gauge-mm", "1435", "--back-to-back-mm", "1360", "--radius-mm", "460",
               "--shift-mm", "-10:10:0.5", "--yaw-mrad-per-mm", "2.4", "--load-N", "10000",
               "--speed-m-s", "2", "--friction", "0.3", "--law", "fastsim",
               "--out", str(out), "--plot", str(png)])
    text = capsys.readouterr().out
    assert rc == 0
    assert "equivalent conicity 0.18" in text and "Klingel wavelength" in text
    rows = _read(out)
    assert len(rows) == 41
    for col in GEOMETRY_COLUMNS + LOAD_COLUMNS:
        assert col in rows[0], col
    by_y = {float(r["y_mm"]): r for r in rows}
    r8 = by_y[8.0]
    assert float(r8["roll_rad"]) == pytest.approx(-8.606e-3, rel=0.02)  # CONTACT
    assert float(r8["contact_angle_right_rad"]) == pytest.approx(0.950, abs=0.01)
    assert float(r8["delta_r_mm"]) == pytest.approx(
        float(r8["r_right_mm"]) - float(r8["r_left_mm"]), abs=1e-6)
    assert float(r8["normal_force_right_N"]) > 1.1e4  # flange contact at 0.95 rad
    # mirror: y = -8 mm with yaw -19.2 mrad on the left wheel
    assert float(by_y[-8.0]["contact_angle_left_rad"]) == pytest.approx(
        float(r8["contact_angle_right_rad"]), abs=1e-9)
    assert float(by_y[0.0]["roll_rad"]) == 0.0
    assert png.stat().st_size > 10_000


def test_defaults_are_lma_on_60n(tmp_path, capsys):
    out = tmp_path / "lma.csv"
    assert _run(["--shift-mm", "-2:2:1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "LMA on 60N, inclination 1:40, gauge 1435 mm at 16 mm, back-to-back 1353 mm, " \
           "r0 430 mm" in text
    rows = _read(out)
    assert [float(r["y_mm"]) for r in rows] == [-2, -1, 0, 1, 2]
    assert all(r["n_contacts_left"] == "1" for r in rows)


@pytest.mark.parametrize("argv,option", [
    (["--shift-mm", "3:1:0.5"], "--shift-mm"),
    (["--shift-mm", "0:1"], "--shift-mm"),
    (["--wheel", "NOPE"], "--wheel"),
    (["--rail", "/no/such/file.prr"], "--rail"),
    (["--inclination", "steep"], "--inclination"),
    (["--gauge-mm", "14350"], "--gauge-mm"),
    (["--radius-mm", "46"], "--radius-mm"),
    (["--back-to-back-mm", "1415"], "--back-to-back-mm"),
    (["--load-N", "-5"], "--load-N"),
    (["--friction", "0", "--load-N", "1e4"], "--friction"),
])
def test_bad_input_names_the_option(argv, option, capsys):
    assert _run(argv + ["--shift-mm" if "--shift-mm" not in argv else "--amplitude-mm",
                        "0:1:1" if "--shift-mm" not in argv else "3"]) == 2
    err = capsys.readouterr().err
    assert f"error: {option}:" in err


def test_bad_profile_file_names_file_and_row(tmp_path, capsys):
    bad = tmp_path / "wheel.txt"
    bad.write_text("0 0\n1 x\n")
    assert _run(["--wheel", str(bad), "--shift-mm", "0:1:1"]) == 2
    err = capsys.readouterr().err
    assert "--wheel" in err and "wheel.txt, row 2" in err


# ----------------------------------------------------------------------------- issue 26
@pytest.mark.parametrize("argv,option,span", [
    # the gauge set, the wheel's default back-to-back (LMA: 1353 mm)
    (["--gauge-mm", "1000"], "--gauge-mm: 1000 mm", "for --gauge-mm 14"),
    (["--gauge-mm", "1400"], "--gauge-mm: 1400 mm", "for --gauge-mm 14"),
    # the back-to-back set at the default gauge
    (["--back-to-back-mm", "1415"], "--back-to-back-mm: 1415 mm",
     "for --back-to-back-mm 1"),
    # both set: the gauge is named, the other option as the alternative
    (["--gauge-mm", "1440", "--back-to-back-mm", "1415"], "--gauge-mm: 1440 mm",
     "(or change --back-to-back-mm)"),
])
def test_a_gauge_and_back_to_back_that_do_not_fit_blame_the_option_set(argv, option, span,
                                                                        capsys):
    """issue 26: `--gauge-mm 1000` blamed --back-to-back-mm; the option set is named with
    the range that the other one allows, and that range works at both ends."""
    assert _run(argv + ["--shift-mm", "0:1:1"]) == 2
    err = capsys.readouterr().err
    assert f"error: {option}:" in err and span in err, err
    blamed = option.split(":")[0]
    lo, hi = (float(v) for v in err.split(f"treads for {blamed} ")[1].split(" mm")[0]
              .split(" to "))
    assert lo < hi
    for value in (lo, hi):  # the range is one the wheelset sits on
        assert _run([*_with(argv, blamed, value), "--shift-mm", "0:1:1"]) == 0, value
    capsys.readouterr()


def _with(argv, option, value):
    out = list(argv)
    out[out.index(option) + 1] = f"{value:g}"
    return out


@pytest.mark.parametrize("flag,path,fragment", [
    ("--out", "{tmp}/nodir/t.csv", "does not exist"),
    ("--out", "{tmp}", "is a folder"),
    ("--plot", "{tmp}/nodir/p.png", "does not exist"),
    ("--plot", "{tmp}/p.xyz", "matplotlib cannot write '.xyz'"),
])
def test_outputs_are_checked_before_the_sweep_prints(flag, path, fragment, tmp_path, capsys):
    """issue 26: `vtgym contact --out nodir/t.csv` printed its results, then failed."""
    path = path.replace("{tmp}", str(tmp_path))
    assert _run(["--shift-mm", "-2:2:1", flag, path]) == 2
    captured = capsys.readouterr()
    assert f"error: {flag}: {path}: " in captured.err and fragment in captured.err
    assert captured.out == ""  # refused before anything was computed or printed
