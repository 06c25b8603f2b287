"""The gain-scheduled controller (agents.scheduled): the blend, its window, its filters."""

import math

import numpy as np
import pytest

import vtgym
from agents.controllers import LaggedActuator
from agents.registry import load_controller_specs, make_controller
from agents.scheduled import ScheduledController
from vtgym.config import load_scenario


class Constant:
    """A stub law: a fixed command; records what it was told was sent."""

    def __init__(self, value):
        self.value = np.asarray(value, float)
        self.sent = []

    def __call__(self, m):
        return self.value.copy()

    def command_sent(self, forces):
        self.sent.append(np.asarray(forces, float).copy())


def _blend(zero_below=1.0, full_at=2.0, window_s=0.0, rate=100.0):
    smooth, rough = Constant([1.0, -1.0]), Constant([3.0, 5.0])
    ctl = ScheduledController(smooth, rough, {"channel": "bogie_acc", "window_s": window_s,
                                              "zero_below": zero_below, "full_at": full_at},
                              control_rate_hz=rate)
    return ctl, smooth, rough


@pytest.mark.parametrize("level, weight", [(0.5, 0.0), (1.0, 0.0), (1.25, 0.25), (1.5, 0.5),
                                           (2.0, 1.0), (7.0, 1.0)])
def test_the_command_is_the_linear_blend_of_the_two_laws(level, weight):
    ctl, smooth, rough = _blend()
    u = ctl({"bogie_acc": np.array([level, -0.1 * level])})  # no window: the largest |x|
    assert ctl.weight == pytest.approx(weight)
    np.testing.assert_allclose(u, (1 - weight) * smooth.value + weight * rough.value)
    # both laws' filters are told the blended command, what drove the actuators
    np.testing.assert_allclose(smooth.sent[-1], u)
    np.testing.assert_allclose(rough.sent[-1], u)


def test_the_window_is_the_plain_mean_until_it_fills_then_exponential():
    rate, window = 100.0, 0.5  # 50 samples
    ctl, *_ = _blend(window_s=window, rate=rate)
    # a steady sinusoid of amplitude a over two channels: RMS a / sqrt(2) from its first
    # whole cycles on (the plain mean of the squares over the samples so far)
    a, f = 2.0, 10.0
    levels = []
    for k in range(400):
        x = a * math.sin(2 * math.pi * f * k / rate)
        levels.append(ctl.level({"bogie_acc": np.array([x, x])}))
    assert levels[9] == pytest.approx(a / math.sqrt(2), rel=1e-9)  # one whole cycle
    assert levels[-1] == pytest.approx(a / math.sqrt(2), rel=0.05)
    # a step down to zero decays with the window's time constant: exp(-1) after window_s
    ctl.reset()
    for _ in range(200):
        ctl.level({"bogie_acc": np.array([1.0, 1.0])})
    ms = [ctl.level({"bogie_acc": np.zeros(2)}) ** 2 for _ in range(50)]
    assert ms[-1] == pytest.approx((1 - 1 / 50) ** 50, rel=1e-9)
    assert ms[-1] == pytest.approx(math.exp(-1), rel=0.02)


def test_bad_schedules_and_a_missing_channel_are_refused_by_name():
    s, r = Constant([0.0]), Constant([0.0])
    good = {"channel": "bogie_acc", "window_s": 1.0, "zero_below": 0.6, "full_at": 1.6}
    for bad, word in ((dict(good, full_at=0.5), "zero_below"),
                      (dict(good, window_s=-1), "window_s"),
                      (dict(good, window_s=1e-4), "window_s"),
                      (dict(good, zero_below=float("nan")), "zero_below"),
                      ({k: v for k, v in good.items() if k != "channel"}, "channel")):
        with pytest.raises(ValueError, match=word):
            ScheduledController(s, r, bad, control_rate_hz=200.0)
    ctl = ScheduledController(s, r, dict(good, channel="bogie_accc"), control_rate_hz=200.0)
    with pytest.raises(ValueError, match="bogie_accc.*bogie_acc"):
        ctl({"bogie_acc": np.zeros(2), "carbody_acc": np.zeros(3)})
    sc = load_scenario("default")
    with pytest.raises(ValueError, match="rough.*not in the controller specs"):
        make_controller("x", {"type": "scheduled", "smooth": "skyhook_acc", "rough": "lqr",
                              "schedule": good}, sc)
    with pytest.raises(ValueError, match="classical"):
        make_controller("x", {"type": "scheduled", "smooth": "skyhook_acc", "rough": "rl_ars",
                              "schedule": good}, sc)


@pytest.mark.parametrize("which", ["smooth", "rough"])
def test_at_either_end_of_its_schedule_it_is_that_controller_exactly(which):
    """Closed loop on the vertical model: scheduled far below zero_below it is skyhook_acc,
    far above full_at the LQG, to the last bit of the force (the LQG's filter told the
    blended command, which is then its own)."""
    sc = load_scenario("default").replace(**{"speed_kmh": 300.0})
    specs = load_controller_specs()
    schedule = ({"channel": "bogie_acc", "window_s": 1.0, "zero_below": 1e3, "full_at": 2e3}
                if which == "smooth" else
                {"channel": "bogie_acc", "window_s": 1.0, "zero_below": 0.0, "full_at": 1e-9})
    scheduled = make_controller("s", {"type": "scheduled", "smooth": "skyhook_acc",
                                      "rough": "lqg", "schedule": schedule}, sc)
    alone = make_controller(which, specs["skyhook_acc" if which == "smooth" else "lqg"], sc)
    a = vtgym.simulate(sc, duration=1.0, controller=scheduled, seed=3)
    b = vtgym.simulate(sc, duration=1.0, controller=alone, seed=3)
    assert np.abs(a.actuator_force).max() > 1e3
    np.testing.assert_array_equal(a.actuator_force, b.actuator_force)


def test_the_shipped_schedule_reads_the_track_it_is_tuned_for():
    """``skyhook_acc_lqg`` in vertical_v1's loop (200 Hz, the 15 Hz actuator lag, 10 kN):
    its level is the bogies' vertical acceleration in m/s^2; on the Chinese spectrum at
    350 km/h it stays skyhook_acc (weight 0 past the first second), on the German
    low-disturbance one at 350 km/h (where the actuator saturates) it leans to the LQG."""
    weights = {}
    for spectrum in ("china_hsr", "german_low"):
        sc = load_scenario("default").replace(**{"speed_kmh": 350.0,
                                                 "excitation.spectrum": spectrum,
                                                 "control.control_rate_hz": 200.0})
        ctl = make_controller("skyhook_acc_lqg", load_controller_specs()["skyhook_acc_lqg"], sc)
        seen = []

        def probe(m, ctl=ctl, seen=seen):
            u = ctl(m)
            seen.append(ctl.weight)
            return u
        vtgym.simulate(sc, duration=4.0, controller=LaggedActuator(probe, 1e4, 200.0),
                       seed=1001)
        weights[spectrum] = np.array(seen[len(seen) // 4:])
    assert weights["china_hsr"].max() < 0.05
    assert 0.2 < weights["german_low"].mean() < 1.0


def test_a_specs_file_of_ones_own_may_schedule_its_own_controllers():
    from agents.scheduled import inline_parts

    specs = {"mine": {"type": "skyhook", "c_sky_Ns_per_m": 1e6},
             "both": {"type": "scheduled", "smooth": "mine", "rough": "lqg",
                      "schedule": {"channel": "bogie_acc", "window_s": 1.0,
                                   "zero_below": 0.6, "full_at": 1.6}}}
    out = inline_parts({**load_controller_specs(), **specs})
    assert out["both"]["smooth"] == specs["mine"] and out["both"]["rough"]["type"] == "lqg"
    assert specs["both"]["smooth"] == "mine"  # the caller's mapping is left as it was
    ctl = make_controller("both", out["both"], load_scenario("default"))
    assert ctl.smooth.c_sky == pytest.approx(1e6)


def test_the_benchmark_refuses_a_bad_scheduled_spec_before_any_run(tmp_path):
    from agents.benchmark import load_suite, run_benchmark

    good = {"channel": "bogie_acc", "window_s": 1.0, "zero_below": 0.6, "full_at": 1.6}
    suite = load_suite("vertical_v1")
    for spec, word in (({"type": "scheduled", "smooth": "nosuch", "rough": "lqg",
                         "schedule": good}, "smooth = 'nosuch'"),
                       ({"type": "scheduled", "smooth": "skyhook_acc", "rough": "lqg",
                         "schedule": dict(good, full_at=0.1)}, "zero_below"),
                       ({"type": "scheduled", "smooth": "skyhook_acc", "rough": "rl_ars",
                         "schedule": good}, "classical")):
        with pytest.raises(ValueError, match=f"'mine'.*{word}"):
            run_benchmark(suite, controllers={"mine": spec}, out_dir=tmp_path, plots=False)
