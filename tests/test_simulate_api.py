"""The scripted simulation API, its result object, the irregularity CSV and the CLI."""

import json

import numpy as np
import pytest

import vtgym
from vtgym.cli import main
from vtgym.excitation import ProfileFileError, read_profile_csv, write_profile_csv

NPZ_KEYS = {
    "t",
    "x_lead",
    "carbody_acc",
    "carbody_acc_front",
    "carbody_acc_rear",
    "bogie_acc",
    "wheelset_acc",
    "wheel_rail_force",
    "rail_disp",
    "secondary_stroke",
    "actuator_force",
    "static_wheel_force",
    "metadata",
}


@pytest.fixture(scope="module")
def short_run():
    return vtgym.simulate("default", duration=0.4)


def test_result_arrays_shapes_and_units(short_run):
    r = short_run
    n = len(r.t)
    # recorded at the preset's 2 kHz: every fifth physics step, the last one at the end
    assert n == 800 and r.t[0] == pytest.approx(5e-4) and r.t[-1] == pytest.approx(0.4)
    assert r.x_lead[-1] == pytest.approx(0.4 * 300 / 3.6)
    shapes = {
        "bogie_acc": 2,
        "wheelset_acc": 4,
        "wheel_rail_force": 4,
        "rail_disp": 4,
        "secondary_stroke": 2,
        "actuator_force": 2,
    }
    for k, w in shapes.items():
        assert getattr(r, k).shape == (n, w)
    # positive up: the loaded rail sits below its unloaded position
    assert np.all(r.rail_disp < 0)
    # contact forces positive in compression, around the static load
    assert np.mean(r.wheel_rail_force) == pytest.approx(r.static_wheel_force.mean(), rel=0.01)
    # the car body above each bogie = centre +/- lc * pitch acceleration (nose up +)
    lc = 9.0
    assert np.allclose(r.carbody_acc_front, r.carbody_acc + lc * r.carbody_pitch_acc)
    assert np.allclose(r.carbody_acc_rear, r.carbody_acc - lc * r.carbody_pitch_acc)
    s = r.summary()
    assert s["wheel_rail_force_max_N"] > s["static_wheel_force_N"] > s["wheel_rail_force_min_N"]
    assert s["real_time_factor"] > 0


def test_save_and_load_roundtrip(short_run, tmp_path):
    path = short_run.save(tmp_path / "run.npz")
    with np.load(path) as data:
        assert NPZ_KEYS <= set(data.files)
        assert data["static_wheel_force"].shape == (4,)
        meta = json.loads(str(data["metadata"]))
    assert meta["scenario"]["vehicle"]["name"] == "hs_passenger"
    assert meta["scenario"]["numerics"]["dt_s"] == 1e-4
    back = vtgym.SimulationResult.load(path)
    assert np.array_equal(back.wheel_rail_force, short_run.wheel_rail_force)


def test_plot_writes_a_figure(short_run, tmp_path):
    out = tmp_path / "run.png"
    short_run.plot(out)
    assert out.stat().st_size > 10_000


def test_simulation_is_deterministic():
    a = vtgym.simulate("default", duration=0.2)
    b = vtgym.simulate("default", duration=0.2)
    assert np.array_equal(a.wheel_rail_force, b.wheel_rail_force)


class _SkyhookLike:
    """Opposes the car body's absolute velocity above each bogie (Karnopp skyhook)."""

    def __init__(self, c):
        self.c, self.calls, self.times, self.seed = c, 0, [], None

    def reset(self, seed=None):
        self.seed = seed

    def __call__(self, meas):
        self.calls += 1
        self.times.append(meas["t"])
        return -self.c * meas["carbody_vel"]


def _rough_scenario():
    # a 4 mm, 60 m long dip: 1.4 Hz at 300 km/h, near the car body's bounce and pitch
    return {
        "excitation.spectrum": None,
        "excitation.defects": [
            {"type": "cosine", "position_m": 10.0, "length_m": 60.0, "depth_mm": 4.0}
        ],
    }


def test_controller_called_at_the_control_rate_and_saturated():
    ctl = _SkyhookLike(c=1e9)  # absurd gain: every force hits the limit
    r = vtgym.simulate(
        "default",
        duration=0.5,
        controller=ctl,
        seed=5,
        record_hz="physics",
        overrides={
            **_rough_scenario(),
            "control.control_rate_hz": 200.0,
            "control.actuator_force_limit_N": 5000.0,
        },
    )
    assert ctl.seed == 5
    assert ctl.calls == 100
    assert np.allclose(np.diff(ctl.times), 1 / 200.0)
    u = r.actuator_force
    assert np.max(np.abs(u)) == pytest.approx(5000.0)
    # zero-order hold: constant over each 5 ms control period (50 physics steps)
    assert np.all(u[1:50] == u[0]) and np.all(u[50:100] == u[50])


def test_skyhook_sign_reduces_carbody_motion_over_a_long_dip():
    passive = vtgym.simulate("default", duration=2.5, overrides=_rough_scenario())
    active = vtgym.simulate(
        "default",
        duration=2.5,
        controller=_SkyhookLike(c=1e5),
        overrides={**_rough_scenario(), "control.actuator_force_limit_N": 1e5},
    )
    rms = lambda x: np.sqrt(np.mean(x**2))  # noqa: E731
    # measured: 0.45 of passive; the wrong sign would amplify the motion
    assert rms(active.carbody_acc) < 0.7 * rms(passive.carbody_acc)


def test_bad_control_rate_is_refused():
    with pytest.raises(vtgym.ConfigError, match="control.control_rate_hz = 300 Hz"):
        vtgym.simulate(
            "default",
            duration=0.1,
            controller=lambda m: (0, 0),
            overrides={"control.control_rate_hz": 300.0},
        )


def test_irregularity_file_roundtrip_and_use(tmp_path):
    x = np.arange(0.0, 60.0, 0.25)
    z = 1e-3 * np.sin(2 * np.pi * x / 12.0)
    path = tmp_path / "p.csv"
    write_profile_csv(path, x, z)
    xr, zr = read_profile_csv(path)
    assert np.allclose(xr, x) and np.allclose(zr, z, atol=1e-9)
    r = vtgym.simulate(
        "default",
        duration=0.5,
        irregularity_file=path,
        overrides={"excitation.spectrum": None, "excitation.defects": []},
    )
    flat = vtgym.simulate(
        "default", duration=0.5, overrides={"excitation.spectrum": None, "excitation.defects": []}
    )
    assert np.ptp(r.wheel_rail_force) > 3 * np.ptp(flat.wheel_rail_force)
    # 12 m wavelength at 300 km/h: 6.9 Hz, near the car body's bogie-bounce modes
    assert np.max(np.abs(r.carbody_acc)) > 10 * np.max(np.abs(flat.carbody_acc))


@pytest.mark.parametrize(
    "text,fragment",
    [
        ("distance,elevation\n0,1\n1,2\n", "header must be 'distance_m,elevation_mm'"),
        ("distance_m,elevation_mm\n0,1\n2,2\n1,3\n", "row 4: distance 1.0 m is not greater"),
        ("distance_m,elevation_mm\n0,1\n1,nan\n", "row 3 holds NaN"),
        ("distance_m,elevation_mm\n0,1\n1,abc\n", "row 3 is not numeric"),
        ("distance_m,elevation_mm\n0,1\n", "at least two data rows"),
    ],
)
def test_malformed_profile_files_name_the_row(tmp_path, text, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ProfileFileError, match=fragment):
        read_profile_csv(path)


def test_cli_simulate_default_and_outputs(tmp_path, capsys):
    out, png = tmp_path / "run.npz", tmp_path / "run.png"
    assert (
        main(["simulate", "--duration", "0.3", "--out", str(out), "--plot", str(png), "--quiet"])
        == 0
    )
    text = capsys.readouterr().out
    for fragment in ("car-body acc", "wheel-rail force", "real-time factor", "max"):
        assert fragment in text
    assert out.exists() and png.exists()


def test_cli_overrides_and_errors(tmp_path, capsys):
    assert (
        main(
            [
                "simulate",
                "--duration",
                "0.2",
                "--speed",
                "160",
                "--set",
                "track=slab",
                "--set",
                "vehicle=crh_type",
                "--quiet",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "crh_type on slab, 160 km/h" in text
    assert main(["simulate", "--set", "vehicle.wheelset_mass_kg=-5", "--quiet"]) == 2
    assert "vehicle.wheelset_mass_kg = -5 is outside the allowed range" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n")
    assert main(["simulate", "--irregularity-file", str(bad), "--quiet"]) == 2
    assert "header must be" in capsys.readouterr().err


def test_ring_model_size_does_not_grow_with_distance():
    """Cost per step is set by the ring, not by the distance run; a fixed track grows."""
    short = vtgym.VerticalModel(
        vtgym.load_scenario("default", duration_s=1.0), check_stability=False
    )
    long = vtgym.VerticalModel(
        vtgym.load_scenario("default", duration_s=120.0), check_stability=False
    )
    assert short.n_dof == long.n_dof and short.track.length_m == long.track.length_m
    fixed = vtgym.VerticalModel(
        vtgym.load_scenario("default", duration_s=2.0, **{"numerics.track_window": "fixed"}),
        check_stability=False,
    )
    assert fixed.track.length_m > 2.0 * 300 / 3.6


def test_divergence_is_reported_not_returned_as_nan():
    sc = vtgym.load_scenario(
        "default", duration_s=0.2, **{"numerics.dt_s": 4e-4, "control.control_rate_hz": 250.0}
    )
    unstable = vtgym.VerticalModel(sc, check_stability=False)
    with pytest.raises(vtgym.SimulationDivergedError, match="non-finite"):
        vtgym.simulate(sc, model=unstable)


def test_record_hz_keeps_every_nth_sample_of_the_same_run():
    """record_hz = 2000 at dt = 1e-4 (the presets' numerics.record_hz): the physics is
    untouched, the channels are every fifth sample of the full-rate run (the same
    numbers), a fifth of the memory."""
    full = vtgym.simulate("default", duration=0.2, seed=4, record_hz="physics")
    low = vtgym.simulate("default", duration=0.2, seed=4, record_hz=2000.0)
    default = vtgym.simulate("default", duration=0.2, seed=4)
    assert full.metadata["sample_rate_hz"] == pytest.approx(10000.0)
    assert default.metadata["sample_rate_hz"] == pytest.approx(2000.0)
    assert np.array_equal(default.arrays["wheel_rail_force"], low.arrays["wheel_rail_force"])
    assert low.metadata["sample_rate_hz"] == pytest.approx(2000.0)
    n = len(low.arrays["t"])
    assert n == len(full.arrays["t"]) // 5
    # every channel, the track's too (computed only on the kept rows: track_every)
    timed = [k for k, v in full.arrays.items() if np.ndim(v) and len(v) == len(full.arrays["t"])]
    assert {"rail_disp", "pad_force_lead", "carbody_acc", "wheel_rail_force"} <= set(timed)
    for k in timed:
        assert np.isfinite(low.arrays[k]).all(), k
        assert np.array_equal(low.arrays[k], full.arrays[k][4::5][:n]), k
    # the argument obeys the config's rule for numerics.record_hz (vtgym.config.record_steps)
    fast = vtgym.simulate("default", duration=0.01, record_hz=3000.0)  # a floor, met above
    assert fast.metadata["sample_rate_hz"] == pytest.approx(10000.0 / 3)
    with pytest.raises(vtgym.ConfigError, match=r"record_hz = 7 Hz must divide the physics "
                                                r"rate 10000 Hz"):
        vtgym.simulate("default", duration=0.01, record_hz=7.0)
    with pytest.raises(vtgym.ConfigError, match=r"record_hz = 20000 Hz is above the physics "
                                                r"rate 10000 Hz"):
        vtgym.simulate("default", duration=0.01, record_hz=20000.0)


@pytest.mark.parametrize("control_rate_hz", [500.0, 2500.0])
def test_a_decimated_record_under_a_controller_has_every_channel(control_rate_hz):
    """With a controller the run goes in control steps: at 500 Hz (20 physics steps, whole
    samples of a 2 kHz record) the track's channels are computed on the kept rows alone, at
    2.5 kHz (4 steps: chunks that start inside a sample) on every row; either way the
    record is the physics-rate run's every fifth row, every channel."""
    sc = vtgym.load_scenario("default").replace(**{"control.control_rate_hz": control_rate_hz})

    def push(measurement):
        return np.array([300.0, -200.0])

    full = vtgym.simulate(sc, duration=0.05, seed=1, controller=push, record_hz="physics")
    low = vtgym.simulate(sc, duration=0.05, seed=1, controller=push, record_hz=2000.0)
    n = len(low.arrays["t"])
    for k in ("rail_disp", "rail_acc", "pad_force_lead", "support_disp_lead",
              "carbody_acc", "wheel_rail_force", "actuator_force"):
        assert np.isfinite(low.arrays[k]).all(), k
        assert np.array_equal(low.arrays[k], full.arrays[k][4::5][:n]), k


def test_indices_on_the_fly_match_the_physics_rate_record(tmp_path):
    """Recorded at 200 Hz, a run's indices come from the on-the-fly data
    (vtgym.streaming_indices): the force indices are the physics-rate extremes exactly (the
    kept samples hold them), the ride indices (from the 1 kHz anti-aliased accelerations)
    within 0.1 % of the 10 kHz record's (the 2 m statistic within 1 %); the 200 Hz record
    itself would miss the force peaks. The data survive save/load; a controlled run
    (chunks of one control period) keeps the samples the kernel's own decimation keeps."""
    full = vtgym.simulate("default", duration=8.0, seed=3, record_hz="physics")
    low = vtgym.simulate("default", duration=8.0, seed=3, record_hz=200.0)
    mf, ml = full.metrics(), low.metrics()
    assert set(mf) == set(ml)
    for name in ("wheel_load_reduction", "wheel_rail_force_max", "wheel_rail_force_min"):
        assert ml[name].value == mf[name].value, name
    for name in ("sperling_vertical", "sperling_vertical_ends", "weighted_rms_Wb",
                 "weighted_rms_Wk"):
        assert ml[name].value == pytest.approx(mf[name].value, rel=1e-3), name
    # the 2 m peak statistic: its zero-phase band-pass has end transients that depend on the
    # last samples (at 8 s: 0.4 %; at 12 s: 0.01 %)
    for name in ("carbody_acc_9985", "carbody_acc_peak"):
        assert ml[name].value == pytest.approx(mf[name].value, rel=1e-2), name
    # the decimated record alone underestimates the peak force
    assert low.arrays["wheel_rail_force"].max() < mf["wheel_rail_force_max"].value - 100.0
    assert low.summary()["wheel_rail_force_max_N"] == full.summary()["wheel_rail_force_max_N"]
    back = vtgym.SimulationResult.load(low.save(tmp_path / "low.npz"))
    assert back.metrics()["wheel_rail_force_max"].value == mf["wheel_rail_force_max"].value
    # with a controller: the record is the full-rate run's every 50th sample
    ctl_full = vtgym.simulate("default", duration=0.3, seed=1, controller=_Sky(),
                              record_hz="physics")
    ctl_low = vtgym.simulate("default", duration=0.3, seed=1, controller=_Sky(),
                             record_hz=200.0)
    n = len(ctl_low.arrays["t"])
    assert n == 60
    assert np.array_equal(ctl_low.arrays["carbody_acc"], ctl_full.arrays["carbody_acc"][49::50])
    assert ctl_low.summary()["wheel_rail_force_max_N"] == ctl_full.summary()[
        "wheel_rail_force_max_N"]


@pytest.mark.parametrize("scenario", ["default", "spatial"])
def test_forces_at_the_physics_rate_beside_a_decimated_record(scenario, tmp_path):
    """record_forces_at_physics_rate: beside the 2 kHz record, the wheel-rail forces (the
    spatial model's lateral ones too) of every physics step, the physics-rate record's
    numbers bit for bit; saved and loaded with the result; plotted from."""
    full = vtgym.simulate(scenario, duration=0.12, seed=2, record_hz="physics")
    low = vtgym.simulate(scenario, duration=0.12, seed=2, record_forces_at_physics_rate=True)
    assert low.metadata["sample_rate_hz"] == pytest.approx(2000.0)
    names = ["wheel_rail_force"] + (["lateral_wheel_rail_force"] if scenario == "spatial"
                                    else [])
    assert set(low.physics_rate) == {"t", *names}
    for k in ["t", *names]:
        assert np.array_equal(low.physics_rate[k], full.arrays[k]), k
    back = vtgym.SimulationResult.load(low.save(tmp_path / "run.npz"))
    assert set(back.arrays) == set(low.arrays)
    for k in ["t", *names]:
        assert np.array_equal(back.physics_rate[k], low.physics_rate[k])
    fig = low.plot(tmp_path / "run.png")
    # the force panel carries the physics-rate samples
    assert any(len(line.get_xdata()) == len(full.arrays["t"])
               for ax in fig.axes for line in ax.get_lines())
    # off by default; nothing extra where the record is at the physics rate anyway
    assert vtgym.simulate(scenario, duration=0.02, seed=2).physics_rate is None
    assert full.physics_rate is None


def test_record_rate_config_and_the_old_decimation_key():
    """numerics.record_hz sets the default record (null: every physics step; the dipped
    joint preset records so, for its P1 impact); a rate that does not divide the physics
    rate is met from above at or above 1 kHz (every n-th step, n the largest keeping the
    rate >= it: any time step works with the presets' 2 kHz); the replaced
    numerics.output_decimation is refused with its replacement named."""
    every = vtgym.simulate("default", duration=0.01, overrides={"numerics.record_hz": None})
    assert every.metadata["sample_rate_hz"] == pytest.approx(10000.0)
    joint = vtgym.load_scenario("dipped_joint")
    assert joint.numerics.record_hz is None
    for hz, dt, rate in ((3000.0, 1e-4, 10000 / 3), (2000.0, 2e-3 / 15, 2500.0),
                         (3000.0, 2e-3 / 15, 3750.0), (2000.0, 5e-5, 2000.0)):
        r = vtgym.simulate("default", duration=0.01, overrides={"numerics.record_hz": hz,
                                                                "numerics.dt_s": dt})
        assert r.metadata["sample_rate_hz"] == pytest.approx(rate), (hz, dt)
    # a record faster than the physics is refused (it had silently been the physics rate)
    with pytest.raises(vtgym.ConfigError, match=r"numerics.record_hz = 20000 Hz is above the "
                                                r"physics rate 10000 Hz"):
        vtgym.load_scenario("default", **{"numerics.record_hz": 20000.0})
    with pytest.raises(vtgym.ConfigError, match=r"numerics.output_decimation is no longer a "
                                                r"parameter: set numerics.record_hz"):
        vtgym.load_scenario("default", **{"numerics.output_decimation": 1})
    with pytest.raises(vtgym.ConfigError, match=r"record_hz = 'fast' must be a number"):
        vtgym.simulate("default", duration=0.01, record_hz="fast")


class _Sky:
    """A skyhook on the car-body velocity estimates (the measurement's own)."""

    def __call__(self, m):
        return -2.0e4 * np.asarray(m["carbody_vel"], float)


@pytest.mark.parametrize("window_m", [150.0, 230.0, 330.0])
def test_a_moving_profile_window_runs_the_same_as_the_whole_profile(window_m):
    """profile_window_m holds 150 m of a 500 m run's profile, moved on as the run goes: the
    held values are the whole profile's bit for bit (every term is a function of absolute
    position), and the run agrees to rounding (the kernel's origin moves with the window,
    so its interpolation fraction rounds differently: ~1e-13 of the channels)."""
    cfg = vtgym.load_scenario("default", duration_s=6.0)
    full_model = vtgym.VerticalModel(cfg)
    full = vtgym.simulate(cfg, seed=5, model=full_model)
    m = vtgym.VerticalModel(cfg, profile_window_m=window_m)
    win = vtgym.simulate(cfg, seed=5, model=m)
    assert m.n_grid < 0.7 * m.n_grid_run and m.grid_i0 > m.n_grid_run // 3  # it moved
    assert m.grid_i0 + m.n_grid == m.n_grid_run  # and reached the run's end
    assert np.array_equal(m.z0[0], full_model.z0[0, m.grid_i0:m.grid_i0 + m.n_grid])
    for k in ("carbody_acc", "wheel_rail_force", "rail_disp", "secondary_stroke"):
        a, b = full.arrays[k], win.arrays[k]
        assert np.abs(a - b).max() <= 1e-11 * np.abs(a).max(), k
    with pytest.raises(vtgym.ConfigError, match="profile_window_m = 20.0 must be at least"):
        vtgym.VerticalModel(cfg, profile_window_m=20.0)


def test_indices_on_the_fly_at_a_time_step_that_is_no_divisor_of_1khz():
    """dt = 1.5e-4 s (6667 Hz): the ride accelerations are kept every 6th sample (1111 Hz,
    the largest step that keeps >= 1 kHz); Wb within 0.1 % of the full-rate record's and the
    force extremes exact, as at dt = 1e-4 s."""
    sc = vtgym.load_scenario("default", **{"numerics.dt_s": 1.5e-4,
                                           "control.control_rate_hz": 1 / 1.5e-3})
    full = vtgym.simulate(sc, duration=6.0, seed=1)
    low = vtgym.simulate(sc, duration=6.0, seed=1, record_hz=1 / 1.5e-3)
    mf, ml = full.metrics(), low.metrics()
    assert ml["weighted_rms_Wb"].value == pytest.approx(mf["weighted_rms_Wb"].value, rel=1e-3)
    assert ml["wheel_rail_force_max"].value == mf["wheel_rail_force_max"].value
    assert np.median(np.diff(low.indices["ride_t"])) == pytest.approx(6 * 1.5e-4)


@pytest.mark.parametrize("dt_s", [1e-4, 1.5e-3])
def test_streamed_ride_record_is_scipys_filter_of_the_whole_signal(dt_s):
    """The compiled low-pass of the streaming indices, fed in chunks of awkward sizes, gives
    the decimated record that scipy.signal.sosfilt gives on the whole signal at once (the
    same transposed direct form II, term by term), starting in the first sample's steady
    state; a physics rate below RIDE_HZ keeps every sample unfiltered."""
    from scipy import signal

    from vtgym.streaming_indices import StreamingIndices

    model = vtgym.make_model(vtgym.load_scenario("default"))
    layout = model.channels
    n = 4321
    rng = np.random.default_rng(5)
    rows = rng.normal(size=(n, layout.size))
    rows[:, layout.offset("t")] = dt_s * np.arange(1, n + 1)
    stream = StreamingIndices(layout, dt_s, n)
    start = 0
    for size in (1, 7, 500, 13, 1999, 2, 10000):
        stream.add(rows[start:start + size])
        start += size
        if start >= n:
            break
    got = stream.arrays()
    cols = np.concatenate([layout.indices(name) for name in stream.ride_names])
    x = rows[:, cols]
    if stream.decimation > 1:
        zi = signal.sosfilt_zi(stream.sos)[:, :, None] * x[0]
        x, _ = signal.sosfilt(stream.sos, x, axis=0, zi=zi)
    keep = np.arange(stream.decimation - 1, n, stream.decimation)
    streamed = np.concatenate([got[f"ride_{name}"].reshape(len(keep), -1)
                               for name in stream.ride_names], axis=1)
    np.testing.assert_array_equal(got["ride_t"], rows[keep, layout.offset("t")])
    np.testing.assert_array_equal(streamed, x[keep])
    assert stream.decimation == (10 if dt_s == 1e-4 else 1)
