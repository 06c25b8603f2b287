"""LQR / LQG: gains against hand solutions, the design model, the closed loop."""

import math

import numpy as np
import pytest

import vtgym
from vtgym.agents import LaggedActuator, LQGController
from vtgym.agents.lqg import HalfVehicleDesignModel, kalman_gain, lqr_gain
from vtgym.config import load_scenario, load_vehicle
from vtgym.metrics import weighted_rms


def test_scalar_lqr_against_the_hand_solution():
    # x+ = 1.1 x + u, cost x^2 + u^2: b^2 P^2 + (r - q b^2 - a^2 r) P - q r = 0
    a, b, q, r = 1.1, 1.0, 1.0, 1.0
    c = r - q * b**2 - a**2 * r
    P = (-c + math.sqrt(c**2 + 4 * b**2 * q * r)) / (2 * b**2)
    assert P == pytest.approx(1.773771, abs=1e-6)  # (1.21 + sqrt(5.4641)) / 2
    K, Pn = lqr_gain([[a]], [[b]], [[q]], [[r]])
    assert Pn[0, 0] == pytest.approx(P, rel=1e-10)
    assert K[0, 0] == pytest.approx(a * b * P / (r + b**2 * P), rel=1e-10)
    assert K[0, 0] == pytest.approx(0.703428, abs=1e-6)


def test_cross_term_equals_the_transformed_problem():
    rng = np.random.default_rng(0)
    A = np.array([[1.0, 0.01], [-0.2, 0.98]])
    B = np.array([[0.0], [0.01]])
    N = rng.normal(size=(2, 1)) * 0.01
    Q, R = np.eye(2), np.array([[0.5]])
    K, _ = lqr_gain(A, B, Q, R, N)
    # u = v - R^-1 N' x turns it into a problem without cross term
    Rin = np.linalg.inv(R)
    K2, _ = lqr_gain(A - B @ Rin @ N.T, B, Q - N @ Rin @ N.T, R)
    assert np.allclose(K, K2 + Rin @ N.T, rtol=1e-9)


def test_scalar_kalman_gain_against_the_hand_solution():
    # x+ = a x + w, y = x + v: P = a^2 P R / (P + R) + Q, L = P / (P + R)
    a, Qw, Rv = 0.9, 0.5, 2.0
    # P^2 + P (R - a^2 R - Q) - Q R = 0
    c = Rv - a**2 * Rv - Qw
    P = (-c + math.sqrt(c**2 + 4 * Qw * Rv)) / 2
    L = kalman_gain(np.array([[a]]), np.array([[1.0]]), np.array([[Qw]]), np.array([[Rv]]))
    assert L[0, 0] == pytest.approx(P / (P + Rv), rel=1e-10)


def test_design_model_bounce_frequency_and_stability():
    veh = load_vehicle("hs_passenger")
    ev = np.linalg.eigvals(HalfVehicleDesignModel.from_vehicle(veh, 300 / 3.6).A)
    assert np.all(ev.real < 0)  # passive vehicle and shaped inputs are stable
    # undamped: the car-body bounce is the secondary in series with the primary (the bogie
    # mass, 1/10 of the car body's share, shifts it by about 1 %)
    veh = load_vehicle("hs_passenger", secondary_damping_Ns_per_m=0.0,
                       primary_damping_Ns_per_m=0.0)
    ev = np.linalg.eigvals(HalfVehicleDesignModel.from_vehicle(veh, 300 / 3.6).A)
    # car-body bounce: the secondary in series with the primary, per bogie
    k_eq = 1.0 / (1.0 / veh.secondary_stiffness_N_per_m + 1.0 / (2 * veh.primary_stiffness_N_per_m))
    f_bounce = math.sqrt(2 * k_eq / (veh.carbody_mass_kg / 2)) / (2 * math.pi)
    wn = np.abs(ev) / (2 * math.pi)
    assert np.min(np.abs(wn - f_bounce)) / f_bounce < 0.02


def _cmp_run(ctl, seed=5, duration=4.0):
    sc = load_scenario("default", overrides={"duration_s": duration,
                                             "control.control_rate_hz": 200.0})
    c = None if ctl is None else LaggedActuator(ctl(sc), 1e4, 200.0)
    r = vtgym.simulate(sc, controller=c, seed=seed, record_hz="physics")
    return r, weighted_rms(r.carbody_acc, 1e4, "Wb")


def test_lqg_reduces_weighted_acceleration_and_its_filter_tracks_the_state():
    _, aw_passive = _cmp_run(None)
    est, true = [], []

    def make(sc):
        lqg = LQGController.from_scenario(sc, r_force=0.01)

        def probe(m):
            u = lqg(m)
            x = lqg.x
            lc = sc.vehicle.half_bogie_spacing_m
            est.append([x[6] + lc * x[7], x[6] - lc * x[7]])  # car-body velocity above bogies
            true.append(m["carbody_vel"].copy())
            return u
        return probe

    r, aw = _cmp_run(make)
    assert aw < 0.5 * aw_passive
    est, true = np.array(est)[100:], np.array(true)[100:]
    assert np.sqrt(np.mean((est - true) ** 2)) < 0.15 * np.sqrt(np.mean(true**2))


def test_the_actuator_lag_in_the_design_model_matters():
    """Designed for an ideal actuator, the same weights do far worse behind the 15 Hz lag."""
    _, aw_passive = _cmp_run(None)
    _, aw_lag = _cmp_run(lambda sc: LQGController.from_scenario(sc, r_force=0.01))
    _, aw_ideal = _cmp_run(lambda sc: LQGController.from_scenario(
        sc, r_force=0.01, actuator_bandwidth_hz=None))
    assert aw_lag < 0.7 * aw_ideal < aw_passive


def test_lqg_refuses_bad_weights():
    veh = load_vehicle("hs_passenger")
    with pytest.raises(ValueError, match="r_force"):
        LQGController(veh, 80.0, r_force=0.0)
    with pytest.raises(ValueError, match="speed_m_per_s"):
        LQGController(veh, 0.0)
