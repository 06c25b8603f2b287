"""Signal processing shared by the task layer (envs) and the controllers (``vtgym.agents``),
each written once: the actuator law, the leaky velocity estimator and the observation
assembly. The env's core runs them on batches ``(n_envs, ...)``; a controller in
``vtgym.simulate`` runs the same code on a batch of one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["ActuatorLaw", "actuator_step", "LeakyIntegrator", "leaky_integrate",
           "ObservationLayout", "assemble_observations", "OBS_BOUND", "SPEED_SCALE",
           "CurvePreview", "curve_preview_rows"]

OBS_BOUND = 100.0  # observations are clipped to +-OBS_BOUND (scaled units)
SPEED_SCALE = 100.0  # m/s: the speed observation's scale
CURVATURE_SCALE_1_PER_M = 2.0e-4  # curvature observation: R = 5000 m -> 1
CANT_SCALE_RAD = 0.1  # cant-angle observation: 150 mm over 1500 mm -> 1
CURVE_GRID_M = 0.5  # the curve-preview table's step (the alignment is piecewise linear)


# --------------------------------------------------------------------------- actuator
@njit(cache=True, _nrt=False)
def actuator_step(command, force, limit, alpha, max_du, command_scale=1.0):
    """One control period of the actuator, in place on ``force`` (2-D: (n_envs, n_act)).

    The command (N: ``command_scale`` times ``command``, e.g. the force limit times
    normalised actions, without an array for the product) is saturated at +-``limit``;
    the force moves toward it by the exact first-order-lag fraction ``alpha`` for a held
    command, at most ``max_du`` (the rate limit times the period). ``alpha = 1``,
    ``max_du = inf``: an ideal actuator.
    """
    for b in range(force.shape[0]):
        for j in range(force.shape[1]):
            target = min(limit, max(-limit, command[b, j] * command_scale))
            du = alpha * (target - force[b, j])
            force[b, j] += min(max_du, max(-max_du, du))


@dataclass(frozen=True)
class ActuatorLaw:
    """Saturation, first-order lag and rate limit of a force actuator at a control period.

    ``bandwidth_hz = None`` is an ideal actuator (the force follows the saturated command).
    """

    force_limit_N: float
    control_dt_s: float
    bandwidth_hz: float | None = 15.0
    rate_limit_N_per_s: float = 1.0e6

    def __post_init__(self):
        if not self.force_limit_N > 0:
            raise ValueError(f"force_limit_N = {self.force_limit_N} must be > 0")
        if not self.control_dt_s > 0:
            raise ValueError(f"control_dt_s = {self.control_dt_s} must be > 0")
        if self.bandwidth_hz is not None and not self.bandwidth_hz > 0:
            raise ValueError(f"bandwidth_hz = {self.bandwidth_hz} must be > 0 (or None: ideal)")
        if not self.rate_limit_N_per_s > 0:
            raise ValueError(f"rate_limit_N_per_s = {self.rate_limit_N_per_s} must be > 0")

    @property
    def alpha(self) -> float:
        if self.bandwidth_hz is None:
            return 1.0
        return 1.0 - math.exp(-2 * math.pi * self.bandwidth_hz * self.control_dt_s)

    @property
    def max_du(self) -> float:
        return math.inf if self.bandwidth_hz is None else (
            self.rate_limit_N_per_s * self.control_dt_s)

    def step(self, command_N: np.ndarray, force_N: np.ndarray) -> None:
        """Advance ``force_N`` (n_envs, n_act) one period toward ``command_N``, in place."""
        actuator_step(np.ascontiguousarray(command_N, dtype=np.float64), force_N,
                      float(self.force_limit_N), self.alpha, self.max_du)


# --------------------------------------------------------------------------- velocity
@njit(cache=True, _nrt=False)
def leaky_integrate(state, acc, decay, gain, cols=None):
    """v <- decay v + gain a, in place on ``state`` (2-D): a = ``acc[b, j]`` or, given
    ``cols``, ``acc[b, cols[j]]`` (the samples' columns read in place, not gathered into a
    new array)."""
    for b in range(state.shape[0]):
        for j in range(state.shape[1]):
            a = acc[b, j] if cols is None else acc[b, cols[j]]
            state[b, j] = decay * state[b, j] + gain * a


class LeakyIntegrator:
    """v' = a - v / tau, tau = 1 / (2 pi f_hp), discretised exactly for a sample held over
    one control period: the absolute-velocity estimate from an accelerometer, with the
    drift below ``highpass_hz`` removed. ``state`` is (n,) or, for a batch, (n_envs, n)."""

    def __init__(self, highpass_hz: float, dt_s: float, n: int = 2, n_envs: int | None = None):
        if not highpass_hz > 0:
            raise ValueError(f"highpass_hz = {highpass_hz} must be > 0")
        if not dt_s > 0:
            raise ValueError(f"dt_s = {dt_s} must be > 0")
        tau = 1.0 / (2 * math.pi * highpass_hz)
        self.decay = math.exp(-dt_s / tau)
        self.gain = tau * (1 - self.decay)
        self.state = np.zeros(n if n_envs is None else (n_envs, n))

    def reset(self, envs=None):
        if envs is None:
            self.state[...] = 0.0
        else:
            self.state[envs] = 0.0

    def update(self, acc) -> np.ndarray:
        """Advance by one period with the accelerations ``acc`` (shaped like ``state``)."""
        state2d = self.state.reshape(-1, self.state.shape[-1])
        acc2d = np.ascontiguousarray(np.asarray(acc, float).reshape(state2d.shape))
        leaky_integrate(state2d, acc2d, self.decay, self.gain)
        return self.state

    def __call__(self, acc) -> np.ndarray:
        return self.update(acc)


# --------------------------------------------------------------------------- observation
@njit(cache=True)
def assemble_observations(rows, sensor_idx, sensor_scale, speed, last_action, v_est, v_scale,
                          out):
    """Sensor part of the observations of a batch: for run r,

    out[r] = [rows[r, sensor_idx] / sensor_scale, speed / SPEED_SCALE, last_action,
              v_est / v_scale (if any)]

    ``rows``: each run's latest recorded channels (n, size).
    """
    n_s = sensor_idx.shape[0]
    n_a = last_action.shape[1]
    n_v = v_est.shape[1]
    for r in range(rows.shape[0]):
        for j in range(n_s):
            out[r, j] = rows[r, sensor_idx[j]] / sensor_scale[j]
        out[r, n_s] = speed[r] / SPEED_SCALE
        for j in range(n_a):
            out[r, n_s + 1 + j] = last_action[r, j]
        for j in range(n_v):
            out[r, n_s + 1 + n_a + j] = v_est[r, j] / v_scale[j]


class ObservationLayout:
    """Which channels a model's sensors read, with their scales, and the order of the
    sensor observations: sensors, speed, last action (of the enabled ``actuators``, default
    all), velocity estimates (optional)."""

    def __init__(self, model_cls, velocity_estimates: bool, actuators=None):
        layout = model_cls.channels
        self.sensor_names = [s.name for s in model_cls.sensors]
        self.sensor_idx = np.array([layout.index(s.channel, *s.element)
                                    for s in model_cls.sensors], dtype=np.int64)
        self.sensor_scale = np.array([s.scale for s in model_cls.sensors], float)
        vel = model_cls.estimated_velocities if velocity_estimates else ()
        self.velocity_names = [s.name for s in vel]
        self.velocity_idx = np.array([layout.index(s.channel, *s.element)
                                      for s in model_cls.estimated_velocities], dtype=np.int64)
        self.velocity_scale = np.array([s.scale for s in vel], float)
        self.all_velocity_names = [s.name for s in model_cls.estimated_velocities]
        # the enabled actuators (default: all), whose last actions are observed
        self.actuator_names = (list(actuators) if actuators is not None
                               else [a.name for a in model_cls.actuators])
        self.names = (self.sensor_names + ["speed"]
                      + [f"last_action_{a}" for a in self.actuator_names] + self.velocity_names)
        # the sensors proper (noise applies to them, not to speed or last action)
        self.n_sensors = len(self.sensor_names)
        self.dim = len(self.names)

    def assemble(self, rows, speed, last_action, v_est) -> np.ndarray:
        """Scaled sensor observations (n, dim), float64, unclipped."""
        n = rows.shape[0]
        out = np.empty((n, self.dim))
        v = np.ascontiguousarray(v_est[:, :len(self.velocity_names)], dtype=np.float64)
        assemble_observations(np.ascontiguousarray(rows, dtype=np.float64), self.sensor_idx,
                              self.sensor_scale, np.ascontiguousarray(speed, dtype=np.float64),
                              np.ascontiguousarray(last_action, dtype=np.float64), v,
                              self.velocity_scale, out)
        return out


def finalise_observation(obs: np.ndarray) -> np.ndarray:
    """Clip to +-OBS_BOUND and cast to float32 (non-finite values become 0)."""
    out = np.clip(obs, -OBS_BOUND, OBS_BOUND).astype(np.float32)
    out[~np.isfinite(out)] = 0.0
    return out


# --------------------------------------------------------------------------- curve ahead
@njit(cache=True)
def curve_preview_rows(tables, runs, x0, dx, x_lead, distances, out):
    """Scaled curvature and cant at ``distances`` ahead of the leading wheelset of each of
    ``runs``, linear in the tables (n, 2, n_grid) on x0 + i dx: out[r] = [kappa..., phi...]
    for run runs[r] at x_lead[r]."""
    n_grid = tables.shape[2]
    n_d = distances.shape[0]
    for r in range(out.shape[0]):
        b = runs[r]
        for j in range(n_d):
            s = (x_lead[r] + distances[j] - x0) / dx
            i = int(math.floor(s))
            if i < 0:
                i, f = 0, 0.0
            elif i >= n_grid - 1:
                i, f = n_grid - 2, 1.0
            else:
                f = s - i
            for q in range(2):
                out[r, q * n_d + j] = (1.0 - f) * tables[b, q, i] + f * tables[b, q, i + 1]


class CurvePreview:
    """The design curvature and cant of the line ahead of the leading wheelset, as the
    observation of a task with curves (the env's core and ``PolicyController`` alike):
    tabulated per run on a 0.5 m grid from ``vtgym.curves`` (exact where the alignment is
    linear in distance: tangents, circles, clothoid transitions)."""

    def __init__(self, distances_m, x_end_m: float, n_runs: int = 1, x_start_m: float = -50.0):
        self.distances = np.ascontiguousarray(np.asarray(distances_m, float))
        self.x0 = float(x_start_m)
        n = int(math.ceil((x_end_m + self.distances.max(initial=0.0) + 10.0 - self.x0)
                          / CURVE_GRID_M)) + 2
        self.x = self.x0 + CURVE_GRID_M * np.arange(n)
        self.tables = np.zeros((n_runs, 2, n))
        self.dim = 2 * len(self.distances)

    def set_curve(self, run: int, curve_cfg) -> None:
        """Tabulate run ``run``'s curve (a ``CurveConfig`` or None: tangent track)."""
        from .curves import cant_angle_at, curvature_at

        self.tables[run, 0] = curvature_at(curve_cfg, self.x) / CURVATURE_SCALE_1_PER_M
        self.tables[run, 1] = cant_angle_at(curve_cfg, self.x) / CANT_SCALE_RAD

    def rows(self, runs, x_lead) -> np.ndarray:
        """(len(runs), dim): [curvature at each distance, cant at each distance], scaled."""
        runs = np.asarray(runs, dtype=np.int64)
        out = np.empty((len(runs), self.dim))
        curve_preview_rows(self.tables, runs, self.x0, CURVE_GRID_M,
                           np.ascontiguousarray(np.asarray(x_lead, float)), self.distances,
                           out)
        return out
