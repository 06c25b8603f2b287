"""The tasks of the active-suspension envs: which signals a model's channels give, which
reward terms are made of them, and the compiled kernel that scores every run of a batch
after a control step.

A task is data (:class:`TaskSpec`): its reward terms (info key, the :class:`EnvConfig`
fields of the weight and the normaliser, the signal), the channels it reads by name, and
the defaults. The vertical task is the one ``vtgym/VerticalActiveSuspension-v0`` has
always had; the spatial task adds lateral ride (Wd) and the lateral running-safety
indices: Q/P, the wheelset lateral force H against Prud'homme's limit, flange climbing.

The kernel computes, per run and control step (means over the step's physics samples):

* ``ride_vertical``: Wb-weighted vertical car-body acceleration squared, mean over points;
* ``ride_lateral``: Wd-weighted lateral car-body acceleration squared, mean over points;
* ``wheel_load``: ((P - P0) / P0)^2, mean over the wheels;
* ``derailment``: (Q/P)^2 of the flange-side ratio (max(Q/P, 0)), mean over the wheels;
* ``axle_force``: (H / H_lim)^2, mean over the wheelsets, H_lim = 10 kN + P0_axle / 3;
* ``effort``: (u / u_max)^2, mean over the enabled actuators;
* ``stroke``: the stroke beyond 80 % of each bump-stop travel, in units of the remaining
  20 %, squared, mean over the strokes (vertical and lateral).

and the flags of the step: worst unloading (P0 - P)/P0, worst Q/P, worst H / H_lim, a wheel
off the rail at the step's end, a stroke at its bump stop, Q/P above the Nadal limit.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..metrics import sos_sample

__all__ = ["RewardTerm", "TaskSpec", "TASKS", "task_for_model", "TaskChannels", "task_step",
           "nadal_limit", "prudhomme_limit_N", "SIGNALS", "FLAGS"]

SIGNALS = ("ride_vertical", "ride_lateral", "wheel_load", "derailment", "axle_force",
           "effort", "stroke")
FLAGS = ("unloading", "derailment_coefficient", "axle_force_ratio", "airborne", "bump_stop",
         "flange_climb")
S_RIDE_V, S_RIDE_L, S_LOAD, S_DERAIL, S_AXLE, S_EFFORT, S_STROKE = range(len(SIGNALS))
N_SIG = len(SIGNALS)
F_UNLOAD, F_QP, F_AXLE, F_AIR, F_BUMP, F_CLIMB = range(N_SIG, N_SIG + len(FLAGS))
N_OUT = N_SIG + len(FLAGS)
# a step's outcome per run (task_step's ``out[b]``) and the limits it is judged by
# (its ``limits``), by position in those arrays
OUTCOME = ("reward", "cost", "finite")
O_REWARD, O_COST, O_FINITE = range(len(OUTCOME))
LIMITS = ("unloading", "derailment", "axle_force", "flange_climb", "control_dt_s")
L_UNLOAD, L_QP, L_AXLE, L_NADAL, L_DT = range(len(LIMITS))

# the channel indices the kernel reads (int64 arrays; empty where a model has none)
TaskChannels = namedtuple("TaskChannels", ["ride_vertical", "ride_lateral", "wheel_force",
                                           "derailment", "axle_force", "stroke"])


@dataclass(frozen=True)
class RewardTerm:
    """One reward term: ``info[key] = -weight * signal / reference``."""

    key: str  # the info key, e.g. "reward_ride_lateral"
    weight: str  # the EnvConfig field of its weight
    reference: str | None  # the EnvConfig field of its normaliser (None: already O(1))
    signal: str  # one of SIGNALS
    doc: str = ""


@dataclass(frozen=True)
class TaskSpec:
    """A model's task: its reward terms, the channels they read, their default weights
    and the passive vehicle's values that normalise them (``defaults``: EnvConfig field ->
    value), whether it observes the curve ahead."""

    name: str
    terms: tuple
    ride_vertical: tuple  # channel names (every element of each)
    ride_lateral: tuple = ()
    derailment: str | None = None
    axle_force: str | None = None
    strokes: tuple = ("secondary_stroke",)  # channel names
    lateral_strokes: tuple = ()  # their limit: lateral_stroke_limit_m
    defaults: dict = None
    curve_preview: bool = False

    @property
    def weight_fields(self) -> tuple:
        return tuple(t.weight for t in self.terms)

    @property
    def reference_fields(self) -> tuple:
        return tuple(t.reference for t in self.terms if t.reference is not None)

    def channels(self, layout) -> TaskChannels:
        def idx(*names):
            return (layout.indices(*names) if names else np.zeros(0, np.int64)).astype(np.int64)

        return TaskChannels(
            idx(*self.ride_vertical), idx(*self.ride_lateral), idx("wheel_rail_force"),
            idx(self.derailment) if self.derailment else np.zeros(0, np.int64),
            idx(self.axle_force) if self.axle_force else np.zeros(0, np.int64),
            idx(*(self.strokes + self.lateral_strokes)))


# Passive vehicle on the default scenario (hs_passenger, ballasted, 300 km/h, China HSR
# profile), mean over 20 episodes of 10 s (seeds 0-19; agents/calibrate_reward.py).
VERTICAL_TASK = TaskSpec(
    name="vertical",
    terms=(
        RewardTerm("reward_ride", "w_ride", "ride_reference", "ride_vertical",
                   "Wb-weighted car-body acceleration^2 (centre, above both bogies)"),
        RewardTerm("reward_wheel_load", "w_wheel_load", "wheel_load_reference", "wheel_load",
                   "((P - P0) / P0)^2 of the wheels"),
        RewardTerm("reward_effort", "w_effort", None, "effort", "(u / u_max)^2"),
        RewardTerm("reward_stroke", "w_stroke", None, "stroke",
                   "stroke beyond 80 % of the bump-stop travel"),
    ),
    ride_vertical=("carbody_acc", "carbody_acc_front", "carbody_acc_rear"),
    defaults={"w_ride": 0.7, "w_wheel_load": 0.3, "w_effort": 0.02, "w_stroke": 1.0,
              "ride_reference": 1.0e-3, "wheel_load_reference": 2.8e-3},
)

# Passive vehicle on the spatial env's default scenario (the `spatial` preset:
# hs_passenger with LMA wheels on 60N rails, ballasted track, 300 km/h, China HSR
# irregularity in all four components), mean over 8 episodes of 10 s at 500 Hz (seeds 0-7;
# `python -m agents.calibrate_reward --model spatial --episodes 8`). The weights sum to 1
# over the passive terms, so the passive vehicle scores about -1 per step there. The
# derailment term includes the static Q/P of the centred wheelset (0.005 per wheel, the
# tilt of the normal force at the tread contact): a constant -0.014 per step.
SPATIAL_TASK = TaskSpec(
    name="spatial",
    terms=(
        RewardTerm("reward_ride_lateral", "w_ride_lateral", "ride_lateral_reference",
                   "ride_lateral", "Wd-weighted lateral car-body acceleration^2 (3 points)"),
        RewardTerm("reward_ride_vertical", "w_ride_vertical", "ride_reference",
                   "ride_vertical", "Wb-weighted vertical car-body acceleration^2 (3 points)"),
        RewardTerm("reward_derailment", "w_derailment", "derailment_reference", "derailment",
                   "(Q/P)^2 of the flange-side ratio of the eight wheels"),
        RewardTerm("reward_wheel_load", "w_wheel_load", "wheel_load_reference", "wheel_load",
                   "((P - P0) / P0)^2 of the eight wheels"),
        RewardTerm("reward_axle_force", "w_axle_force", "axle_force_reference", "axle_force",
                   "(H / H_lim)^2 of the four wheelsets, H_lim Prud'homme's 10 + P0/3 kN"),
        RewardTerm("reward_effort", "w_effort", None, "effort", "(u / u_max)^2"),
        RewardTerm("reward_stroke", "w_stroke", None, "stroke",
                   "vertical and lateral stroke beyond 80 % of their bump-stop travel"),
    ),
    ride_vertical=("carbody_acc", "carbody_acc_front", "carbody_acc_rear"),
    ride_lateral=("carbody_lateral_acc",),
    derailment="derailment_coefficient",
    axle_force="axle_lateral_force",
    strokes=("secondary_stroke",),
    lateral_strokes=("secondary_lateral_stroke",),
    defaults={"w_ride_lateral": 0.4, "w_ride_vertical": 0.3, "w_derailment": 0.1,
              "w_wheel_load": 0.1, "w_axle_force": 0.1, "w_effort": 0.02, "w_stroke": 1.0,
              # spread over the 8 episodes: 0.87-1.39e-3, 0.91-1.20e-3, 1.70-1.86e-4,
              # 5.18-5.51e-3, 1.11-1.24e-3
              "ride_lateral_reference": 1.14e-3, "ride_reference": 1.02e-3,
              "derailment_reference": 1.79e-4, "wheel_load_reference": 5.37e-3,
              "axle_force_reference": 1.18e-3},
    curve_preview=True,
)

TASKS = {"vertical": VERTICAL_TASK, "spatial": SPATIAL_TASK}


def task_for_model(model_name: str) -> TaskSpec:
    """The task of a registered model (by the model's name)."""
    if model_name not in TASKS:
        raise KeyError(f"no task is defined for model {model_name!r}; tasks exist for "
                       f"{', '.join(TASKS)}")
    return TASKS[model_name]


def nadal_limit(flange_angle_deg: float, friction: float) -> float:
    """Nadal's flange-climb limit (tan d - mu) / (1 + mu tan d) of Q/P."""
    t = math.tan(math.radians(flange_angle_deg))
    return (t - friction) / (1.0 + friction * t)


def prudhomme_limit_N(axle_load_N) -> np.ndarray:
    """Prud'homme's wheelset lateral force limit 10 kN + P0 / 3 (P0 the static axle load)."""
    return 1.0e4 + np.asarray(axle_load_N, float) / 3.0


# ----------------------------------------------------------------------------- kernel
@njit(cache=True, _nrt=False)  # no reference counting: see step_kernels
def task_signals(rec, ch, sos_v, sos_l, state_v, state_l, P0, H_lim, stroke_limit, climb_qp,
                 out):
    """The signals and flags (module doc) of every run over one control step's samples.

    rec: (n_envs, n_sub, n_channels) recorded channels; ``ch``: :data:`TaskChannels`;
    state_v / state_l: (n_envs, n_sections, n_points, 2) streaming weighting states; P0:
    (n_envs, n_wheels) static wheel loads; H_lim: (n_envs, n_wheelsets); stroke_limit:
    per stroke channel; climb_qp: the Nadal limit of Q/P. out: (n_envs, N_OUT).
    """
    n_env, n_sub, _ = rec.shape
    n_rv = ch.ride_vertical.shape[0]
    n_rl = ch.ride_lateral.shape[0]
    n_wheel = ch.wheel_force.shape[0]
    n_qp = ch.derailment.shape[0]
    n_axle = ch.axle_force.shape[0]
    n_stroke = ch.stroke.shape[0]
    for b in range(n_env):
        ride_v = 0.0
        ride_l = 0.0
        load = 0.0
        derail = 0.0
        axle = 0.0
        excess = 0.0
        unload = 0.0
        qp_max = 0.0
        h_max = 0.0
        bump = 0.0
        climb = 0.0
        weighting_v, weighting_l = state_v[b], state_l[b]  # run b's filter states
        for n in range(n_sub):
            for c in range(n_rv):
                y = sos_sample(sos_v, weighting_v, c, rec[b, n, ch.ride_vertical[c]])
                ride_v += y * y
            for c in range(n_rl):
                y = sos_sample(sos_l, weighting_l, c, rec[b, n, ch.ride_lateral[c]])
                ride_l += y * y
            for i in range(n_wheel):
                r = (rec[b, n, ch.wheel_force[i]] - P0[b, i]) / P0[b, i]
                load += r * r
                if -r > unload:
                    unload = -r
            for i in range(n_qp):
                q = rec[b, n, ch.derailment[i]]
                if q > 0.0:
                    derail += q * q
                    if q > qp_max:
                        qp_max = q
                    if q > climb_qp:
                        climb = 1.0
            for i in range(n_axle):
                h = abs(rec[b, n, ch.axle_force[i]]) / H_lim[b, i]
                axle += h * h
                if h > h_max:
                    h_max = h
            for j in range(n_stroke):
                s = abs(rec[b, n, ch.stroke[j]]) / stroke_limit[j]
                if s > 0.8:
                    excess += ((s - 0.8) / 0.2) ** 2
                if s >= 1.0:
                    bump = 1.0
        air = 0.0
        for i in range(n_wheel):
            if rec[b, n_sub - 1, ch.wheel_force[i]] <= 0.0:
                air = 1.0
        out[b, S_RIDE_V] = ride_v / (n_rv * n_sub) if n_rv else 0.0
        out[b, S_RIDE_L] = ride_l / (n_rl * n_sub) if n_rl else 0.0
        out[b, S_LOAD] = load / (n_wheel * n_sub)
        out[b, S_DERAIL] = derail / (n_qp * n_sub) if n_qp else 0.0
        out[b, S_AXLE] = axle / (n_axle * n_sub) if n_axle else 0.0
        out[b, S_STROKE] = excess / (n_stroke * n_sub)
        out[b, F_UNLOAD] = unload
        out[b, F_QP] = qp_max
        out[b, F_AXLE] = h_max
        out[b, F_AIR] = air
        out[b, F_BUMP] = bump
        out[b, F_CLIMB] = climb


@njit(cache=True, _nrt=False)  # no reference counting: see step_kernels
def task_step(rec, ch, sos_v, sos_l, state_v, state_l, P0, H_lim, stroke_limit, u, force_limit,
              X, term_signal, term_scale, limits, airborne_s, climb_s, steps, signals, terms,
              out):
    """Reward terms, reward, cost and flags of every run after a control step.

    ``terms[b, k] = -term_scale[b, k] * signal[term_signal[k]]`` (scale = weight /
    reference, per run: the references may depend on the run's spectrum);
    ``limits``: :data:`LIMITS` (unloading, Q/P, H / H_lim, Nadal Q/P, the control period);
    ``out[b]``: :data:`OUTCOME` (reward, cost, finite); ``airborne_s`` / ``climb_s`` count
    how long a wheel has been off the rail / above the Nadal limit.
    """
    task_signals(rec, ch, sos_v, sos_l, state_v, state_l, P0, H_lim, stroke_limit,
                 limits[L_NADAL], signals)
    n_act = u.shape[1]
    for b in range(rec.shape[0]):
        finite = 1.0
        for i in range(X.shape[1]):
            if not math.isfinite(X[b, i]):
                finite = 0.0
                break
        effort = 0.0
        for j in range(n_act):
            effort += (u[b, j] / force_limit) ** 2
        signals[b, S_EFFORT] = effort / n_act if n_act else 0.0
        reward = 0.0
        for k in range(term_signal.shape[0]):
            terms[b, k] = -term_scale[b, k] * signals[b, term_signal[k]]
            reward += terms[b, k]
        out[b, O_REWARD] = reward if finite else -10.0
        over = (signals[b, F_AIR] + signals[b, F_BUMP] + signals[b, F_CLIMB]
                + (1.0 if signals[b, F_UNLOAD] > limits[L_UNLOAD] else 0.0)
                + (1.0 if signals[b, F_QP] > limits[L_QP] else 0.0)
                + (1.0 if signals[b, F_AXLE] > limits[L_AXLE] else 0.0))
        out[b, O_COST] = 1.0 if over > 0 else 0.0
        out[b, O_FINITE] = finite
        dt = limits[L_DT]
        airborne_s[b] = airborne_s[b] + dt if signals[b, F_AIR] > 0 else 0.0
        climb_s[b] = climb_s[b] + dt if signals[b, F_CLIMB] > 0 else 0.0
        steps[b] += 1
