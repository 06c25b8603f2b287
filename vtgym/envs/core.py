"""Task layer of the active-suspension environments, batched: one core serves the single
env (a batch of one), the native vector env and the SB3 adapter, for any registered model.

Physics (a :class:`~vtgym.physics.base.CoupledModel`, found by ``scenario.model``) | task
(this module: actuator, observation, termination; ``tasks.py``: each model's reward terms
and the kernel that scores them; both use only the names the model declares: channels,
actuators, sensors) | interface (``suspension.py``: gymnasium envs; ``sb3.py``).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields
from time import perf_counter

import numpy as np

from ..arrays import (
    as_finite_number,
    as_float_array,
    as_whole_number,
    check_state_array,
    controller_forces,
    describe_value,
)
from ..config import (
    ConfigError,
    CurveConfig,
    ScenarioConfig,
    check_speed_kmh,
    load_scenario,
    whole_steps,
)
from ..control import (
    OBS_BOUND,
    ActuatorLaw,
    CurvePreview,
    LeakyIntegrator,
    ObservationLayout,
    finalise_observation,
)
from ..metrics import weighting_sos
from ..physics import CoupledModel, make_model, model_class
from ..physics.bundle import BundleSlot
from ..runtime import (
    KernelCall,
    ParallelChoice,
    compile_notice,
    parallel_allowed,
    single_blas_thread,
)
from .divergence import DivergenceWatch
from .step_kernels import INFO_SOURCES, env_step, env_step_parallel
from .tasks import (
    F_AIR,
    F_AXLE,
    F_BUMP,
    F_CLIMB,
    F_QP,
    F_UNLOAD,
    LIMITS,
    N_OUT,
    O_FINITE,
    O_REWARD,
    OUTCOME,
    SIGNALS,
    TaskSpec,
    nadal_limit,
    prudhomme_limit_N,
    task_for_model,
)

__all__ = ["EnvConfig", "SuspensionCore", "VerticalSuspensionCore", "OBS_BOUND",
           "RIDE_REFERENCE_M2_S4", "WHEEL_LOAD_REFERENCE", "select_actuators"]

# The vertical task's normalisers (the passive vehicle's values on the default scenario;
# every task's are in vtgym/envs/tasks.py).
RIDE_REFERENCE_M2_S4 = 1.0e-3
WHEEL_LOAD_REFERENCE = 2.8e-3
# profile a reset builds ahead of a run (the rest as it goes): ~1 ms instead of ~6 ms for a
# 60 s episode at 300 km/h
PROFILE_LEAD_M = 100.0
PRIVILEGED_POSITION_SCALE = 200.0  # 1/m (1/rad): 5 mm -> 1
PRIVILEGED_RATE_SCALE = 20.0  # s/m (s/rad)
WEIGHT_FIELDS = ("w_ride", "w_ride_vertical", "w_ride_lateral", "w_wheel_load",
                 "w_derailment", "w_axle_force", "w_effort", "w_stroke")
REFERENCE_FIELDS = ("ride_reference", "ride_lateral_reference", "wheel_load_reference",
                    "derailment_reference", "axle_force_reference")


@dataclass(frozen=True)
class EnvConfig:
    """Options of the active suspension tasks (all reachable as ``gym.make`` kwargs).

    Scenario: ``scenario`` (preset, YAML path, mapping or config), then the shortcuts
    ``model``, ``vehicle``, ``track``, ``speed_kmh``, ``spectrum``, ``spectrum_class``,
    ``defects``, ``support_defects``, and ``overrides`` (dotted keys, e.g.
    ``{"numerics.dt_s": 5e-5}``). ``control_dt_s`` is the one control rate: the resolved
    scenario's ``control.control_rate_hz`` is set to ``1 / control_dt_s``, so every
    controller built for the env's scenario is designed for the rate it is stepped at.
    Domain randomisation, drawn at every reset from the env's seeded generator:
    ``speed_range_kmh`` (lo, hi), ``spectrum_class_choices`` (FRA classes), and
    ``vehicle_ranges`` {parameter: (lo, hi)} over the masses, inertias, stiffnesses and
    dampings of the vehicle config (uniform), ``curve_radius_range_m`` (lo, hi) of the
    scenario's curve (spatial model), ``contact_choices`` (wheel/rail variants, i.e.
    equivalent conicity; spatial model). ``reset(options=...)`` sets exact values:
    ``speed_kmh``, ``profile_seed``, ``spectrum_class``, ``vehicle`` ({parameter: value}),
    ``curve_radius_m``, ``contact`` (an index into ``contact_choices``).

    ``actuators``: the enabled actuators, by name or group (``("lateral",)``: the
    lateral ones of the spatial model); the others stay passive (zero force).
    Reward weights and normalisers (``w_*``, ``*_reference``): ``None`` takes the model's
    task default (vtgym/envs/tasks.py); a field the model's task has no term for is refused.
    """

    scenario: object = "default"
    vehicle: object = None
    track: object = None
    speed_kmh: float | None = None
    speed_range_kmh: tuple | None = None
    spectrum_class_choices: tuple | None = None  # e.g. (4, 5, 6) with spectrum="fra"
    spectrum_choices: tuple | None = None  # e.g. ("china_hsr", "german_low"), one per reset
    vehicle_ranges: dict | None = None  # e.g. {"carbody_mass_kg": (30000, 40000)}
    spectrum: str | None = "__scenario__"
    spectrum_class: int | None = None
    defects: tuple | None = None
    support_defects: tuple | None = None
    overrides: dict = field(default_factory=dict)
    model: str | None = None  # a registered model (default: the scenario's, e.g. vertical)
    control_dt_s: float = 0.002  # 500 Hz: also the scenario's control.control_rate_hz
    episode_s: float = 10.0
    force_limit_N: float | None = None  # default: the scenario's control.actuator_force_limit_N
    actuator: str = "lag"  # "ideal" or "lag" (first order, with a rate limit)
    actuator_bandwidth_hz: float = 15.0
    actuator_rate_limit_N_per_s: float = 1.0e6
    obs_noise: float = 0.0  # std of Gaussian noise on each scaled observation
    obs_delay_steps: int = 0  # observations reach the agent this many steps late
    # append the vehicle's state: its positions (but a wheelset's spin angle, which nothing
    # restores: it grows as the wheel rolls) and all its rates; vertical 10 + 10
    privileged_obs: bool = False
    velocity_estimates: bool = False  # append leaky-integrated accelerometers (4 channels)
    velocity_highpass_hz: float = 0.2
    # residual control: the action adds to a built-in skyhook command -c v_est (N s/m per
    # bogie, on the car-body velocity estimates above the bogies); 0 = the action alone
    base_skyhook_Ns_per_m: float = 0.0
    # residual control on any classical controller: the action adds to its command (a name
    # in configs/agents/controllers.yaml or a spec mapping, built for the env's scenario)
    base_controller: object = None
    # residual control: the action's share of the force limit, up to 2: a residual that
    # can override a base saturated the other way (the sum is clipped to the limit)
    residual_scale: float = 1.0
    # residual control: append the base controller's current command (force / limit) to the
    # observation, so the residual can shape the base's command (e.g. back off where it
    # saturates) without reconstructing it from the sensors
    observe_base_command: bool = False
    # residual control: append the base controller's state estimate (its ``estimate()``,
    # order one; e.g. the LQG's Kalman estimate): the filter's memory, which one frame of
    # sensors does not carry (../shared/reference/control.md section 7)
    observe_base_state: bool = False
    # a controller with a filter (e.g. "lqg") run beside the policy as an observer: its
    # estimate, predicted with the command actually sent, appended to the observation
    # (its own command unused); any base, or none
    estimator: object = None
    preview_m: float = 0.0  # append the rail profile ahead of the leading wheel
    preview_points: int = 10
    curve_preview_m: tuple = (0.0, 100.0, 200.0)  # curvature and cant ahead (spatial)
    actuators: tuple | None = None  # enabled actuators: names or groups
    curve_radius_range_m: tuple | None = None
    contact_choices: tuple | None = None  # e.g. ({"wheel_profile": "S1002"}, {})
    # reward weights (None: the task's default; see vtgym/envs/tasks.py)
    w_ride: float | None = None  # vertical task: Wb vertical ride
    w_ride_vertical: float | None = None  # spatial task: Wb vertical ride
    w_ride_lateral: float | None = None  # spatial task: Wd lateral ride
    w_wheel_load: float | None = None
    w_derailment: float | None = None  # spatial: Q/P
    w_axle_force: float | None = None  # spatial: H / H_lim
    w_effort: float | None = None
    w_stroke: float | None = None
    ride_weighting: str = "Wb"
    lateral_ride_weighting: str = "Wd"
    ride_reference: float | None = None
    # per-spectrum normalisers, e.g. {"german_low": {"ride_reference": 1.6e-2}}: each
    # spectrum's passive vehicle then scores about -1 per step (with spectrum_choices)
    references_by_spectrum: dict | None = None
    ride_lateral_reference: float | None = None
    wheel_load_reference: float | None = None
    derailment_reference: float | None = None
    axle_force_reference: float | None = None
    stroke_limit_m: float = 0.035  # secondary bump stops (about +-30-40 mm)
    lateral_stroke_limit_m: float | None = None  # None: the vehicle's lateral bump-stop gap
    unloading_limit: float = 0.8  # cost when (P0 - P) / P0 exceeds this
    derailment_limit: float = 0.8  # cost when Q/P exceeds this
    axle_force_limit: float = 1.0  # cost when H exceeds this fraction of Prud'homme's
    flange_angle_deg: float = 70.0  # Nadal's flange-climb limit (with the scenario's mu)
    max_flange_climb_s: float = 0.05  # terminate when Q/P stays above Nadal's longer
    max_airborne_s: float = 0.02  # terminate when a wheel stays off the rail longer
    terminate_on_bump_stop: bool = False

    def validate(self) -> None:
        def need(cond, msg):
            if not cond:
                raise ConfigError(msg)

        need(self.control_dt_s > 0, f"control_dt_s = {self.control_dt_s} must be > 0")
        need(self.episode_s > 0, f"episode_s = {self.episode_s} must be > 0")
        need(self.actuator in ("ideal", "lag"), f"actuator = {self.actuator!r}; allowed: "
                                                  "'ideal', 'lag'")
        need(self.actuator_bandwidth_hz > 0, "actuator_bandwidth_hz must be > 0")
        need(self.actuator_rate_limit_N_per_s > 0, "actuator_rate_limit_N_per_s must be > 0")
        need(self.base_skyhook_Ns_per_m >= 0 and math.isfinite(self.base_skyhook_Ns_per_m),
             f"base_skyhook_Ns_per_m = {self.base_skyhook_Ns_per_m} must be >= 0")
        need(self.velocity_highpass_hz > 0, "velocity_highpass_hz must be > 0")
        need(0 < self.residual_scale <= 2, f"residual_scale = {self.residual_scale} must be "
                                           "in (0, 2]")
        need(self.base_controller is None or self.base_skyhook_Ns_per_m == 0,
             "base_controller and base_skyhook_Ns_per_m are two residual bases: give one")
        need(self.base_controller is None or isinstance(self.base_controller, (str, dict)),
             f"base_controller = {self.base_controller!r} must be a controller name "
             "(configs/agents/controllers.yaml) or a spec mapping with 'type'")
        need(not self.observe_base_command or self.base_controller is not None,
             "observe_base_command needs a base_controller (the command it observes)")
        need(not self.observe_base_state or self.base_controller is not None,
             "observe_base_state needs a base_controller (the estimate it observes)")
        need(self.estimator is None or isinstance(self.estimator, (str, dict)),
             f"estimator = {self.estimator!r} must be a controller name "
             "(configs/agents/controllers.yaml) or a spec mapping with 'type'")
        need(self.obs_noise >= 0, f"obs_noise = {self.obs_noise} must be >= 0")
        need(int(self.obs_delay_steps) == self.obs_delay_steps and self.obs_delay_steps >= 0,
             "obs_delay_steps must be a whole number >= 0")
        need(self.preview_m >= 0 and self.preview_points >= 1, "preview_m >= 0 and "
                                                                "preview_points >= 1 required")
        need(self.stroke_limit_m > 0, "stroke_limit_m must be > 0")
        need(self.lateral_stroke_limit_m is None or self.lateral_stroke_limit_m > 0,
             f"lateral_stroke_limit_m = {self.lateral_stroke_limit_m} must be > 0")
        for n in REFERENCE_FIELDS:
            v = getattr(self, n)
            need(v is None or (v > 0 and math.isfinite(v)), f"{n} = {v} must be > 0")
        for spec, refs in (self.references_by_spectrum or {}).items():
            need(isinstance(refs, dict) and all(k in REFERENCE_FIELDS for k in refs),
                 f"references_by_spectrum[{spec!r}] = {refs!r}: a mapping of "
                 f"{', '.join(REFERENCE_FIELDS)}")
            need(all(isinstance(v, (int, float)) and v > 0 and math.isfinite(v)
                     for v in refs.values()),
                 f"references_by_spectrum[{spec!r}]: references must be > 0")
        for n in WEIGHT_FIELDS:
            v = getattr(self, n)
            need(v is None or (v >= 0 and math.isfinite(v)), f"{n} = {v} must be >= 0")
        for n in ("unloading_limit", "derailment_limit", "axle_force_limit",
                  "max_flange_climb_s", "max_airborne_s"):
            need(getattr(self, n) > 0, f"{n} = {getattr(self, n)} must be > 0")
        need(0 < self.flange_angle_deg < 90, f"flange_angle_deg = {self.flange_angle_deg} "
                                             "must be in (0, 90)")
        need(all(d >= 0 and math.isfinite(d) for d in self.curve_preview_m),
             f"curve_preview_m = {self.curve_preview_m}: distances ahead must be >= 0")
        if self.curve_radius_range_m is not None:
            rr = self.curve_radius_range_m
            need(len(rr) == 2 and 10.0 <= rr[0] <= rr[1] <= 1e6,
                 f"curve_radius_range_m = {rr} must be (lo, hi) with 10 <= lo <= hi <= 1e6")
        if self.contact_choices is not None:
            need(len(self.contact_choices) >= 1 and all(isinstance(c, dict)
                                                        for c in self.contact_choices),
                 "contact_choices must be a non-empty list of mappings (wheel_profile, "
                 "rail_profile, rail_inclination, track_gauge_m, back_to_back_m)")
        if self.actuators is not None:
            need(len(self.actuators) >= 1 and all(isinstance(a, str) for a in self.actuators),
                 f"actuators = {self.actuators} must name at least one actuator or group")
        if self.speed_range_kmh is not None:
            need(isinstance(self.speed_range_kmh, (tuple, list))
                 and len(self.speed_range_kmh) == 2,
                 f"speed_range_kmh = {self.speed_range_kmh!r} must be (lo, hi) in km/h")
            lo, hi = (check_speed_kmh(v, f"speed_range_kmh[{i}]")  # the config's rule
                      for i, v in enumerate(self.speed_range_kmh))
            need(lo <= hi, f"speed_range_kmh = {self.speed_range_kmh} must have lo <= hi")
        if self.spectrum_choices is not None:
            from ..spectra import list_spectra

            names = [n for n in list_spectra() if n != "fra"]  # fra needs its class
            need(len(self.spectrum_choices) >= 1 and all(c in names
                                                          for c in self.spectrum_choices),
                 f"spectrum_choices = {self.spectrum_choices}: each one of "
                 f"{', '.join(names)} (FRA classes: spectrum='fra', spectrum_class_choices)")
        if self.spectrum_class_choices is not None:
            need(all(int(c) == c and 1 <= c <= 6 for c in self.spectrum_class_choices),
                 f"spectrum_class_choices = {self.spectrum_class_choices}: classes 1..6")
        for name, rng in (self.vehicle_ranges or {}).items():
            need(len(rng) == 2 and 0 <= rng[0] <= rng[1],
                 f"vehicle_ranges[{name!r}] = {rng} must be (lo, hi) with 0 <= lo <= hi")

    @classmethod
    def from_kwargs(cls, **kw) -> EnvConfig:
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(kw) - names)
        if unknown:
            raise ConfigError(f"unknown env option(s) {', '.join(unknown)}; allowed: "
                              f"{', '.join(sorted(names))}")
        for k in ("defects", "support_defects", "speed_range_kmh", "spectrum_class_choices",
                  "spectrum_choices",
                  "curve_preview_m", "actuators", "curve_radius_range_m", "contact_choices"):
            if kw.get(k) is not None:
                kw[k] = (tuple(kw[k]) if not isinstance(kw[k], str) else (kw[k],))
        # numbers must be numbers (a YAML "1.0e6" read by plain PyYAML is a string): name
        # the option rather than fail later inside a comparison
        for f in fields(cls):
            v = kw.get(f.name)
            if v is None or f.type not in ("float", "int", "float | None", "int | None"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ConfigError(f"{f.name} = {v!r} must be a number, not "
                                  f"{type(v).__name__}")
        cfg = cls(**kw)
        cfg.validate()
        return cfg

    def resolve_scenario(self) -> ScenarioConfig:
        over = dict(self.overrides)
        if self.model is not None:
            over["model"] = self.model
        over["control.control_rate_hz"] = 1.0 / self.control_dt_s
        if self.vehicle is not None:
            over["vehicle"] = self.vehicle
        if self.track is not None:
            over["track"] = self.track
        if self.speed_kmh is not None:
            over["speed_kmh"] = self.speed_kmh
        if self.speed_range_kmh is not None:
            over["speed_kmh"] = self.speed_range_kmh[1]  # sizes the model for the fastest
        if self.spectrum != "__scenario__":
            over["excitation.spectrum"] = self.spectrum
            over["excitation.spectrum_class"] = (
                self.spectrum_class if self.spectrum_class is not None or
                not self.spectrum_class_choices else int(self.spectrum_class_choices[0]))
        if self.defects is not None:
            over["excitation.defects"] = [dict(d) for d in self.defects]
        if self.support_defects is not None:
            over["excitation.support_defects"] = [dict(d) for d in self.support_defects]
        over["duration_s"] = self.episode_s
        sc = self.scenario
        return sc.replace(**over) if isinstance(sc, ScenarioConfig) else load_scenario(
            sc, overrides=over)


def make_base_controller(spec, scenario, field: str = "base_controller"):
    """The residual's base controller (``EnvConfig.base_controller``; or the observer,
    ``field="estimator"``) for ``scenario``: a name in the shipped controller specs or a
    spec mapping (``vtgym.agents``)."""
    try:
        from ..agents.registry import load_controller_specs, make_controller
    except ImportError as e:  # pragma: no cover - the agents ship with vtgym
        raise ConfigError(f"{field} needs vtgym.agents: {e}") from e
    from ..simulation import check_controller_model

    if isinstance(spec, str):
        specs = load_controller_specs()
        if spec not in specs:
            raise ConfigError(f"{field} = {spec!r} is not in the controller specs; "
                              f"allowed: {', '.join(specs)}")
        name, spec = spec, specs[spec]
    else:
        name = str(spec.get("name", spec.get("type")))
        spec = {k: v for k, v in spec.items() if k != "name"}
    if spec.get("type") == "policy":
        raise ConfigError(f"{field}: a stored policy cannot be the residual's base or an "
                          "estimator")
    ctl = make_controller(name, spec, scenario)
    check_controller_model(ctl, scenario.model)
    return ctl


BASE_DESIGN_STEP_KMH = 10.0  # a base controller or estimator is designed per 10 km/h


def design_speed_kmh(speed_kmh: float) -> float:
    """The speed a run's base controller and estimator are designed for: its own, to the
    nearest BASE_DESIGN_STEP_KMH (the env and PolicyController alike)."""
    return float(BASE_DESIGN_STEP_KMH * round(float(speed_kmh) / BASE_DESIGN_STEP_KMH))


def base_estimate_names(controller, field: str = "observe_base_state") -> tuple:
    """The names of a controller's state estimate (``observe_base_state``, ``estimator``):
    a controller with a filter declares ``estimate_names``, ``estimate()`` and
    ``command_sent(forces)`` (the command its next prediction uses)."""
    names = getattr(controller, "estimate_names", None)
    if not names or not all(callable(getattr(controller, f, None))
                            for f in ("estimate", "command_sent")):
        who = "the base controller" if field == "observe_base_state" else "the controller"
        raise ConfigError(f"{field}: {who} "
                          f"{getattr(controller, 'name', type(controller).__name__)!r} has no "
                          "state estimate to observe (one with a filter has, e.g. lqg, "
                          "lqg_lateral)")
    return tuple(names)


def check_vehicle_ranges(ranges: dict | None, model_cls) -> None:
    """``vehicle_ranges`` names must be the model's randomisable parameters."""
    for name in ranges or {}:
        if name not in model_cls.RANDOMISABLE:
            allowed = ", ".join(model_cls.RANDOMISABLE) or "none on this model"
            raise ConfigError(f"vehicle_ranges: {name!r} cannot be randomised; allowed: "
                              f"{allowed}")


def select_actuators(model_cls, wanted) -> list[int]:
    """Indices of the enabled actuators: every one for ``None``, else those named in
    ``wanted`` or of a group it names (``Actuator.group``: "lateral" takes lateral_front
    and lateral_rear). Unknown entries are refused."""
    names = [a.name for a in model_cls.actuators]
    if wanted is None:
        return list(range(len(names)))
    picked = []
    for w in wanted:
        hit = [i for i, a in enumerate(model_cls.actuators) if w in (a.name, a.group)]
        if not hit:
            groups = sorted({a.group for a in model_cls.actuators if a.group})
            raise ConfigError(f"actuators: {w!r} names no actuator of model "
                              f"{model_cls.name!r}; allowed: {', '.join(names)} or the groups "
                              f"{', '.join(groups)}")
        picked += [i for i in hit if i not in picked]
    return sorted(picked)


def task_settings(cfg: EnvConfig, task: TaskSpec) -> dict:
    """The weights and normalisers of ``task`` with the config's overrides; a weight or
    normaliser field the task has no term for is refused when set."""
    used = set(task.weight_fields) | set(task.reference_fields)
    for n in WEIGHT_FIELDS + REFERENCE_FIELDS:
        if getattr(cfg, n) is not None and n not in used:
            raise ConfigError(f"{n} has no reward term on the {task.name} task; its fields: "
                              f"{', '.join(sorted(used))}")
    return {n: (getattr(cfg, n) if getattr(cfg, n) is not None else task.defaults[n])
            for n in sorted(used)}


class InfoBuilder:
    """One run's info dict from its info row, or the batch's from its rows, as a single
    dict display, keys in the order of ``info_cols`` ((key, first column, last column + 1,
    kind: 0 scalar, 1 vector, 2 shaped, 3 flag)):

    * ``build(row, values, force_shape)``: ``row`` one run's row, an array the dict may keep
      views of, ``values`` the row as Python floats; scalars and flags from ``values``,
      arrays as views of ``row``;
    * ``build_batch(rows, flags, force_shape)``: ``rows`` (n_envs, width), ``flags`` the
      flag columns as booleans (``flag_cols``: each flag key's column of ``flags``), all as
      views.

    The functions are generated once per layout (the generic loop over the columns cost
    ~3 us a step, a quarter of the single env's Python; the batch's, with a numpy
    comparison per flag, 6.7 us at 8 envs) and again after unpickling."""

    __slots__ = ("info_cols", "flag_cols", "build", "build_batch")

    def __init__(self, info_cols, flag_cols=None):
        self.info_cols = list(info_cols)
        self.flag_cols = dict(flag_cols or {})
        items, batch_items = [], []
        for key, lo, hi, kind in self.info_cols:
            value = {0: f"values[{lo}]", 1: f"row[{lo}:{hi}]",
                     2: f"row[{lo}:{hi}].reshape(force_shape)", 3: f"values[{lo}] > 0"}[kind]
            items.append(f"{key!r}: {value}")
            if kind == 3:
                batch_value = f"flags[:, {self.flag_cols[key]}]"
            else:
                batch_value = {0: f"rows[:, {lo}]", 1: f"rows[:, {lo}:{hi}]",
                               2: f"rows[:, {lo}:{hi}].reshape(force_shape)"}[kind]
            batch_items.append(f"{key!r}: {batch_value}")
        source = ("def info_of_row(row, values, force_shape):\n"
                  "    return {" + ", ".join(items) + "}\n"
                  "def info_of_rows(rows, flags, force_shape):\n"
                  "    return {" + ", ".join(batch_items) + "}\n")
        namespace: dict = {}
        exec(compile(source, "<vtgym info row>", "exec"), namespace)  # noqa: S102
        self.build = namespace["info_of_row"]
        self.build_batch = namespace["info_of_rows"]

    def __reduce__(self):
        return InfoBuilder, (self.info_cols, self.flag_cols)


class SuspensionCore:
    """The batched task on ``n_envs`` runs of a coupled model: actuators, sensors, rewards
    and terminations. Actions are (n_envs, n_enabled_actuators) in [-1, 1], in the model's
    actuator order. ``model``: an already built model for the resolved scenario (the Physics
    of dm_control's Physics/Task split); default: the one ``scenario.model`` names. The task
    (reward terms, channels) is the model's (:mod:`vtgym.envs.tasks`)."""

    @single_blas_thread  # set-up numbers independent of the BLAS thread count
    def __init__(self, cfg: EnvConfig, n_envs: int = 1, model: CoupledModel | None = None):
        self.cfg = cfg
        self.n_envs = int(n_envs)
        self.scenario = cfg.resolve_scenario()
        sc = self.scenario
        model_cls = model_class(sc.model) if model is None else type(model)
        self.task = task = task_for_model(model_cls.name)
        settings = task_settings(cfg, task)
        check_vehicle_ranges(cfg.vehicle_ranges, model_cls)
        self.active = select_actuators(model_cls, cfg.actuators)
        self._check_randomisation(model_cls)
        self._init_model(model_cls, model)
        self._init_actuators(model_cls)
        self._init_task_signals()
        self._init_observation(model_cls)
        self._init_reward(settings)
        self._init_step_buffers()

    def _init_model(self, model_cls, model) -> None:
        """The model (built for the runs unless given), its control step, the profile lead."""
        cfg, sc, v_max = self.cfg, self.scenario, self.scenario.speed_m_per_s
        if model is None:
            compile_notice("environment", *model_cls.KERNELS,
                           env_step_parallel if self.n_envs >= 2 else env_step)
            # a model that can build its profile as the runs go builds ~100 m per reset,
            # not a whole episode's (extend_profiles in step)
            lazy = ({"profile_lead_m": PROFILE_LEAD_M + cfg.preview_m}
                    if model_cls.supports_profile_lead else {})
            model = make_model(sc, n_envs=self.n_envs,
                               distance_m=v_max * cfg.episode_s + 2 * v_max * cfg.control_dt_s
                               + cfg.preview_m + 5.0, **lazy)
        elif model.n_envs != self.n_envs:
            raise ConfigError(f"the model has {model.n_envs} runs, the task {self.n_envs}")
        self.model = model
        if cfg.contact_choices is not None:
            model.set_contact_variants([dict(c) for c in cfg.contact_choices])
        dt = self.model.dt
        self.n_sub = whole_steps(cfg.control_dt_s, dt)
        if self.n_sub is None:
            raise ConfigError(f"control_dt_s = {cfg.control_dt_s} must be a whole multiple of "
                              f"the physics step numerics.dt_s = {dt}")
        self.control_dt = self.n_sub * dt
        # what replays a run's last control steps once its state goes non-finite
        self._divergence = DivergenceWatch(model, self.n_sub)
        self.divergence = {}  # run -> the diagnosis of its divergence in the last step
        # a lazily built profile (profile_lead_m) must reach past the wheels and the
        # preview over the coming control step: extend_profiles when a run could get near
        self._profile_ahead_m = cfg.preview_m + 2.0 * v_max * self.control_dt + 1.0
        self._profile_step_m = max(v_max * self.control_dt, 1e-9)
        self._profile_steps_left = 0
        self.episode_steps = int(round(cfg.episode_s / self.control_dt))

    def _init_actuators(self, model_cls) -> None:
        """The force limit, the actuator law and the enabled actuators' names."""
        cfg, sc, model = self.cfg, self.scenario, self.model
        self.force_limit = float(cfg.force_limit_N if cfg.force_limit_N is not None
                                 else sc.control.actuator_force_limit_N)
        if not self.force_limit > 0:
            raise ConfigError(f"force_limit_N = {self.force_limit} must be > 0")
        self.n_actuators = len(self.active)
        self._single_action_shape = (self.n_actuators,)
        self._batch_action_shape = (self.n_envs, self.n_actuators)
        # who is named when an input is refused (the gymnasium envs set their own name)
        self.interface_name = f"SuspensionCore(model={model_cls.name!r})"
        self.actuator_names = [model.actuator_names[i] for i in self.active]
        self.actuator = ActuatorLaw(
            self.force_limit, self.control_dt,
            None if cfg.actuator == "ideal" else cfg.actuator_bandwidth_hz,
            cfg.actuator_rate_limit_N_per_s)

    def _init_task_signals(self) -> None:
        """The task's channels, ride-weighting filters, stroke limits, static loads and counters."""
        cfg, sc, model, task, dt = self.cfg, self.scenario, self.model, self.task, self.model.dt
        layout = model.channels
        self._ch = task.channels(layout)
        self._force_shape = layout["wheel_rail_force"].shape
        self._carbody_idx = layout.indices(*task.ride_vertical)
        self._lateral_idx = layout.indices(*task.ride_lateral) if task.ride_lateral else None
        lat_limit = cfg.lateral_stroke_limit_m
        if lat_limit is None and task.lateral_strokes:
            lat_limit = float(sc.vehicle.spatial.lateral_bump_stop_clearance_m)
        self._stroke_limit = np.array(
            [cfg.stroke_limit_m] * sum(layout[n].size for n in task.strokes)
            + [lat_limit] * sum(layout[n].size for n in task.lateral_strokes))
        self.sos_v = weighting_sos(cfg.ride_weighting, 1.0 / dt)
        self.sos_l = weighting_sos(cfg.lateral_ride_weighting, 1.0 / dt)
        self.wstate = np.zeros((self.n_envs, self.sos_v.shape[0], len(self._ch.ride_vertical),
                                2))
        self.wstate_l = np.zeros((self.n_envs, self.sos_l.shape[0],
                                  len(self._ch.ride_lateral), 2))
        self.rec = np.zeros((self.n_envs, self.n_sub, layout.size))
        self.u = np.zeros((self.n_envs, self.n_actuators))  # actual actuator forces, N
        self.last_action = np.zeros((self.n_envs, self.n_actuators))
        self.P0 = np.zeros((self.n_envs, len(self._ch.wheel_force)))
        n_axle = len(self._ch.axle_force)
        self.H_lim = np.ones((self.n_envs, max(n_axle, 1)))
        for b in range(self.n_envs):
            self._set_static_loads(b)
        self.steps = np.zeros(self.n_envs, dtype=np.int64)
        self.airborne_s = np.zeros(self.n_envs)
        self.climb_s = np.zeros(self.n_envs)

    def _init_observation(self, model_cls) -> None:
        """The observation's layout and parts: sensors, curve preview, privileged state,
        the residual base and the observer, their estimates."""
        cfg, sc, model, task = self.cfg, self.scenario, self.model, self.task
        self.obs_layout = ObservationLayout(model_cls, cfg.velocity_estimates,
                                            actuators=self.actuator_names)
        self.sensor_dim = self.obs_layout.dim
        n_vehicle = len(model.vehicle_dof_names)
        # the positions a privileged observation holds: the DOFs with a restoring
        # stiffness (the model's static DOFs). One without (a wheelset's spin angle, the
        # rotation about the axle beyond the nominal rolling V t / r0) drifts without
        # bound wherever the wheel rolls at a radius other than r0 (~0.07 rad/s on the
        # spatial default: the box's bound at 7.3 s) and no force depends on it: its rate
        # is observed, the angle is not
        self._privileged_pos = np.array([i for i in model.static_dofs if i < n_vehicle],
                                        dtype=np.int64)
        self._curve_ahead = (np.asarray(cfg.curve_preview_m, float) if task.curve_preview
                             else np.zeros(0))
        self.curve_preview = CurvePreview(self._curve_ahead, model.distance_m, self.n_envs)
        self._base = (None if cfg.base_controller is None else
                      [make_base_controller(cfg.base_controller, sc) for _ in range(self.n_envs)])
        self.base_estimate_names = (base_estimate_names(self._base[0])
                                    if cfg.observe_base_state else ())
        # a base with a filter predicts with the command sent (its own plus the residual)
        self._base_hears_command = (self._base is not None
                                    and callable(getattr(self._base[0], "command_sent", None)))
        self._estimators = (None if cfg.estimator is None else
                            [make_base_controller(cfg.estimator, sc, "estimator")
                             for _ in range(self.n_envs)])
        self.estimator_names = (base_estimate_names(self._estimators[0], "estimator")
                                if self._estimators else ())
        self.obs_dim = (self.sensor_dim + 2 * len(self._curve_ahead)
                        + (len(self._privileged_pos) + n_vehicle if cfg.privileged_obs
                           else 0)
                        + (cfg.preview_points if cfg.preview_m > 0 else 0)
                        + (self.n_actuators if cfg.observe_base_command else 0)
                        + len(self.base_estimate_names) + len(self.estimator_names))
        # velocity estimates: v' = a - v / tau, sampled at the control rate
        self.velocity = LeakyIntegrator(cfg.velocity_highpass_hz, self.control_dt,
                                        n=len(self.obs_layout.velocity_idx), n_envs=self.n_envs)
        names = self.obs_layout.all_velocity_names
        self._skyhook_velocity = np.array([names.index(model.actuators[i].velocity_estimate)
                                           for i in self.active], dtype=np.int64)
        self.history = np.zeros((self.n_envs, int(cfg.obs_delay_steps) + 1, self.obs_dim))
        self.rngs = [np.random.default_rng(i) for i in range(self.n_envs)]
        self._all = np.arange(self.n_envs)
        self._signals = np.zeros((self.n_envs, N_OUT))
        self._terms = np.zeros((self.n_envs, len(task.terms)))
        self._out = np.zeros((self.n_envs, len(OUTCOME)))
        self.term_keys = [t.key for t in task.terms]

    def _init_reward(self, settings) -> None:
        """The reward terms' plan, scales and limits, and the compiled step calls."""
        cfg, sc, task = self.cfg, self.scenario, self.task
        self._plan_info()
        # the step's compiled calls, their argument types resolved once (vtgym.runtime)
        self._env_step = KernelCall(env_step)
        self._env_step_parallel = KernelCall(env_step_parallel)
        # serial or parallel control steps, by their measured speed (vtgym.runtime)
        self._parallel_possible = self.model.parallel_for(self.n_envs)
        self._parallel_choice = ParallelChoice()
        self._term_signal = np.array([SIGNALS.index(t.signal) for t in task.terms], np.int64)
        self.reward_settings = settings
        for spec, refs in (cfg.references_by_spectrum or {}).items():
            bad = sorted(set(refs) - set(task.reference_fields))
            if bad:
                raise ConfigError(f"references_by_spectrum[{spec!r}]: {', '.join(bad)} has no "
                                  f"reward term on the {task.name} task; its references: "
                                  f"{', '.join(task.reference_fields)}")
        self._term_scale = np.tile(self._scales_for(sc.excitation.spectrum), (self.n_envs, 1))
        self.flange_climb_limit = nadal_limit(cfg.flange_angle_deg,
                                              sc.contact.friction_coefficient)
        limits = {"unloading": cfg.unloading_limit, "derailment": cfg.derailment_limit,
                  "axle_force": cfg.axle_force_limit, "flange_climb": self.flange_climb_limit,
                  "control_dt_s": self.control_dt}
        self._limits = np.array([limits[k] for k in LIMITS])
        self._speed_nominal = sc.speed_m_per_s
        self._static_X = np.zeros((self.n_envs, len(self.model.vehicle_dof_names)))
        self._curves = [sc.curve] * self.n_envs  # each run's curve (radius randomised)
        self.run_spectrum = [sc.excitation.spectrum] * self.n_envs  # each run's, drawn
        self._curve_set = np.zeros(self.n_envs, dtype=bool)
        self._contact = np.zeros(self.n_envs, dtype=np.int64)

    def _init_step_buffers(self) -> None:
        """The compiled step's settings and buffers (vtgym/envs/step_kernels.py)."""
        cfg, model = self.cfg, self.model
        # the base's command for the coming step, from the latest measurement (N)
        self._base_cmd = np.zeros((self.n_envs, self.n_actuators))
        # the compiled step's settings and buffers (vtgym/envs/step_kernels.py)
        self._residual = cfg.base_skyhook_Ns_per_m > 0 or self._base is not None
        self._update_velocity = bool(cfg.velocity_estimates or cfg.base_skyhook_Ns_per_m > 0)
        self._active = np.asarray(self.active, dtype=np.int64)
        self._actuator_alpha = self.actuator.alpha
        self._actuator_max_du = self.actuator.max_du
        self._raw = np.zeros((self.n_envs, self.obs_dim))
        self._obs32 = np.zeros((self.n_envs, self.obs_dim), dtype=np.float32)
        # the task's samples need no track channel: record the vehicle's alone (-1)
        read = set(np.concatenate([np.ravel(np.asarray(i, np.int64)) for i in self._ch]
                                  + [np.ravel(self.obs_layout.velocity_idx)]).tolist())
        track = set(model.channels.indices(*model.TRACK_CHANNELS).tolist())
        self._record_every = 1 if read & track else -1
        # the observation is the sensors alone: the compiled call finishes it
        self._sensors_only = bool(self.obs_dim == self.sensor_dim and cfg.obs_noise == 0
                                  and self.history.shape[1] == 1)


    def _scales_for(self, spectrum) -> np.ndarray:
        """weight / reference of every term for a run on ``spectrum``: the task's settings,
        the references replaced by ``references_by_spectrum[spectrum]`` where given."""
        ref = dict(self.reward_settings)
        ref.update((self.cfg.references_by_spectrum or {}).get(spectrum, {}))
        return np.array([ref[t.weight] / (ref[t.reference] if t.reference else 1.0)
                         for t in self.task.terms])

    def _check_randomisation(self, model_cls) -> None:
        cfg = self.cfg
        if cfg.curve_radius_range_m is not None and self.scenario.curve is None:
            raise ConfigError("curve_radius_range_m needs a scenario with a curve section "
                              "(e.g. scenario='curve' on the spatial model)")
        if cfg.curve_radius_range_m is not None and not self.task.curve_preview:
            raise ConfigError(f"curve_radius_range_m: the {model_cls.name} model runs no "
                              f"curves")
        if cfg.contact_choices is not None and not model_cls.has_contact_variants:
            raise ConfigError(f"contact_choices: the {model_cls.name} model has no wheel-rail "
                              f"contact profiles to vary")

    def _set_static_loads(self, b: int) -> None:
        """Static wheel loads of run b and, where the task has H, Prud'homme's limits."""
        self.P0[b] = self.model.nominal_wheel_loads(b).ravel()
        n_axle = len(self._ch.axle_force)
        if n_axle:
            axle = self.P0[b].reshape(n_axle, -1).sum(axis=1)
            self.H_lim[b] = prudhomme_limit_N(axle)

    @property
    def v_est(self) -> np.ndarray:
        """Estimated absolute velocities (n_envs, k), m/s (``model.estimated_velocities``)."""
        return self.velocity.state

    # ------------------------------------------------------------------ observations
    def _raw_obs(self, envs) -> np.ndarray:
        """Unclipped float64 observations of runs ``envs`` (sensors, then the extras)."""
        envs = np.asarray(envs, dtype=np.int64)
        m = self.model
        raw = np.empty((len(envs), self.obs_dim))
        raw[:, :self.sensor_dim] = self.obs_layout.assemble(
            m.last[envs], m.speed[envs], self.last_action[envs], self.v_est[envs])
        self._observe_extras(envs, raw)
        return raw

    def _observe_extras(self, envs, raw) -> None:
        """The observation's parts after the sensors, into ``raw[:, sensor_dim:]``."""
        m = self.model
        col = self.sensor_dim
        parts = []
        if len(self._curve_ahead):
            parts.append(self.curve_preview.rows(envs, m.x_lead[envs]))
        if self.cfg.privileged_obs:
            pos, rate = m.privileged_state(envs)
            held = self._privileged_pos  # not the spin angles (see __init__)
            parts += [(pos[:, held] - self._static_X[envs][:, held])
                      * PRIVILEGED_POSITION_SCALE, rate * PRIVILEGED_RATE_SCALE]
        if self.cfg.preview_m > 0:
            ahead = np.linspace(0.0, self.cfg.preview_m, self.cfg.preview_points)
            parts.append(m.profile_ahead(envs, ahead) * 1e3)  # mm, up +
        if self.cfg.observe_base_command:
            parts.append(self._base_cmd[envs] / self.force_limit)
        if self.base_estimate_names:
            parts.append(np.stack([self._base[b].estimate() for b in envs]))
        if self.estimator_names:
            parts.append(np.stack([self._estimators[b].estimate() for b in envs]))
        for part in parts:
            raw[:, col:col + part.shape[1]] = part
            col += part.shape[1]

    def _finish_observation(self, envs, raw) -> np.ndarray:
        """Noise, delay line, clip and float32 of the raw observations of runs ``envs``."""
        n_noisy = self.obs_layout.n_sensors
        if self.cfg.obs_noise > 0:
            for r, b in enumerate(envs):
                # sensors only: not speed nor last action
                raw[r, :n_noisy] += self.cfg.obs_noise * self.rngs[b].standard_normal(n_noisy)
        if self.history.shape[1] == 1:  # no delay
            self.history[envs, 0] = raw
            out = raw
        else:
            h = self.history[envs]
            h[:, :-1] = h[:, 1:]
            h[:, -1] = raw
            self.history[envs] = h
            out = h[:, 0]
        return finalise_observation(out)

    def _observe(self, envs) -> np.ndarray:
        return self._finish_observation(envs, self._raw_obs(envs))

    # ------------------------------------------------------------------ reset
    RESET_OPTIONS = ("speed_kmh", "profile_seed", "spectrum", "spectrum_class", "vehicle",
                     "curve_radius_m", "contact")

    @single_blas_thread
    def reset_envs(self, envs, rngs=None, options=None) -> np.ndarray:
        envs = list(envs)
        options = self.check_reset_options(options)
        m = self.model
        cfg = self.cfg
        for j, b in enumerate(envs):
            if rngs is not None:
                self.rngs[b] = rngs[j]
            rng = self.rngs[b]
            if "speed_kmh" in options:
                v = options["speed_kmh"] / 3.6
            elif cfg.speed_range_kmh is not None:
                lo, hi = cfg.speed_range_kmh
                v = rng.uniform(lo, hi) / 3.6
            else:
                v = self._speed_nominal
            m.speed[b] = v
            if self._base is not None or self._estimators is not None:
                self._designed_for_speed(b, v)
            values = {name: rng.uniform(lo, hi)
                      for name, (lo, hi) in sorted((cfg.vehicle_ranges or {}).items())}
            values.update(options.get("vehicle", {}))
            m.set_vehicle(b, **values)
            if cfg.contact_choices is not None or options.get("contact") is not None:
                k = options.get("contact")  # checked by check_reset_options
                if k is None:
                    k = int(rng.integers(len(cfg.contact_choices)))
                n_var = len(cfg.contact_choices or ())
                if n_var:
                    m.set_contact(b, int(k))
                self._contact[b] = int(k)
            cls = options.get("spectrum_class")
            if cls is None and cfg.spectrum_class_choices:
                cls = int(rng.choice(np.asarray(cfg.spectrum_class_choices)))
            spectrum = options.get("spectrum")
            if spectrum is None and cfg.spectrum_choices:
                spectrum = str(rng.choice(np.asarray(cfg.spectrum_choices)))
            radius = options.get("curve_radius_m")
            if radius is None and cfg.curve_radius_range_m is not None:
                radius = rng.uniform(*cfg.curve_radius_range_m)
            # drawn profile seeds are >= 2**32, so the validation and benchmark seeds
            # (below 2**32) are never met in training
            seed = int(options.get("profile_seed", rng.integers(2**32, 2**63 - 1)))
            sc = self._scenario_for(cls, radius, spectrum)
            self.run_spectrum[b] = sc.excitation.spectrum
            if self.cfg.references_by_spectrum:
                self._term_scale[b] = self._scales_for(sc.excitation.spectrum)
            if len(self._curve_ahead) and (sc.curve is not self._curves[b]
                                           or not self._curve_set[b]):
                self._curves[b] = sc.curve
                self.curve_preview.set_curve(b, sc.curve)
                self._curve_set[b] = True
            m.set_excitation(sc, seed, env=b)
        m.reset(envs)
        self._profile_steps_left = 0  # a new run's profile is built ~100 m ahead
        for b in envs:  # after the static solve: the spatial model's P0 come from it
            self._set_static_loads(b)
        self._static_X[envs] = m.privileged_state(envs)[0]  # (pre-rolled) static state
        self._divergence.restart(envs)
        self.wstate[envs] = 0.0
        self.wstate_l[envs] = 0.0
        self.velocity.reset(envs)
        self.u[envs] = 0.0
        self.last_action[envs] = 0.0
        if self._base is not None:
            for b in envs:
                self._base[b].reset()
            self._update_base_command(envs)
        if self._estimators is not None:
            for b in envs:
                self._estimators[b].reset()
            self._update_estimators(envs)
        self.steps[envs] = 0
        self.airborne_s[envs] = 0.0
        self.climb_s[envs] = 0.0
        self.history[envs] = 0.0
        obs = None
        for _ in range(self.history.shape[1]):
            obs = self._observe(envs)  # fill the delay line with the start state
        return obs

    def check_reset_options(self, options) -> dict:
        """``reset(options=...)`` checked whole before any run is touched: known keys, each
        value of its type and range (the ranges the scenario config enforces for the same
        parameters: a speed in (0, the env's speed], a whole FRA class, a curve radius the
        curve config accepts, a contact variant's index...). Returns the options with their
        values converted (speed_kmh a float, indices ints); ValueError naming the option."""
        who = f"{self.interface_name}.reset(options=...)"
        if options is None:
            return {}
        if not isinstance(options, dict):
            raise ValueError(f"{who}: options must be a dict, got {describe_value(options)}")
        options = dict(options)
        unknown = sorted(map(str, set(options) - set(self.RESET_OPTIONS)))
        if unknown:
            raise ValueError(f"{who}: unknown reset option(s) {unknown}; allowed: "
                             f"{', '.join(self.RESET_OPTIONS)}")
        if "speed_kmh" in options:
            top = self._speed_nominal * 3.6
            try:  # the config's rule for a speed (finite, > 0, ...)
                v = check_speed_kmh(options["speed_kmh"], "speed_kmh")
            except ConfigError as exc:
                raise ValueError(f"{who}: {exc}") from None
            if v > top + 1e-9:
                raise ValueError(f"{who}: speed_kmh = {v:g} must be in (0, {top:g}] km/h "
                                 f"(the env's speed is its maximum: the profile and episode "
                                 f"are built for it)")
            options["speed_kmh"] = v
        if "profile_seed" in options:
            options["profile_seed"] = as_whole_number(options["profile_seed"], who,
                                                      "profile_seed", 0, 2**63 - 1)
        vehicle = options.get("vehicle", {})
        if not isinstance(vehicle, dict):
            raise ValueError(f"{who}: vehicle must be a dict {{parameter: value}}, got "
                             f"{describe_value(vehicle)}")
        allowed = list(self.model.RANDOMISABLE)
        for name, value in vehicle.items():
            if name not in allowed:
                raise ValueError(f"{who}: vehicle parameter {name!r} cannot be set per run; "
                                 f"allowed: {', '.join(allowed)}")
            value = vehicle[name] = as_finite_number(value, who, f"vehicle[{name!r}]")
            if not (value >= 0.0 if "damping" in name else value > 0.0):
                raise ValueError(f"{who}: vehicle[{name!r}] = {value:g} must be "
                                 f"{'>= 0' if 'damping' in name else '> 0'}")
        if "vehicle" in options:
            options["vehicle"] = dict(vehicle)
        if options.get("contact") is not None:
            n_var = len(self.cfg.contact_choices or ())
            options["contact"] = as_whole_number(options["contact"], who,
                                                 "contact (an index into contact_choices)",
                                                 0, max(n_var, 1) - 1)
        if options.get("spectrum") is not None and not isinstance(options["spectrum"], str):
            raise ValueError(f"{who}: spectrum must be a spectrum's name, got "
                             f"{describe_value(options['spectrum'])}")
        if options.get("spectrum_class") is not None:
            options["spectrum_class"] = as_whole_number(options["spectrum_class"], who,
                                                        "spectrum_class", 1, 6)
        if options.get("curve_radius_m") is not None:
            options["curve_radius_m"] = as_finite_number(options["curve_radius_m"], who,
                                                         "curve_radius_m")
        try:  # the scenario config checks the spectrum, its class and the radius
            self._scenario_for(options.get("spectrum_class"), options.get("curve_radius_m"),
                               options.get("spectrum"))
        except ValueError as exc:  # ConfigError, or an option this scenario has no part for
            raise ValueError(f"{who}: {exc}") from None
        return options

    def _scenario_for(self, cls, radius_m=None, spectrum=None):
        """The scenario of a run with spectrum class ``cls``, curve radius ``radius_m`` and
        irregularity ``spectrum`` (None: the env's)."""
        sc = self.scenario
        over = {}
        if spectrum is not None and spectrum != sc.excitation.spectrum:
            over["excitation.spectrum"] = str(spectrum)
        if cls is not None and cls != sc.excitation.spectrum_class:
            if sc.excitation.spectrum != "fra":
                raise ValueError("spectrum_class applies to the 'fra' spectrum only")
            over["excitation.spectrum_class"] = int(cls)
        if radius_m is not None:
            if sc.curve is None:
                raise ValueError("reset option curve_radius_m needs a scenario with a curve")
            over["curve.radius_m"] = float(radius_m)
        if not over:
            return sc
        cache = self.__dict__.setdefault("_run_scenarios", {})
        key = tuple(sorted(over.items()))
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = sc.replace(**over)
        return cache[key]

    def info_spec(self) -> list[tuple]:
        """The step's info dict, in its order: (key, source, indices, kind) per entry, the
        source one of :data:`~vtgym.envs.step_kernels.INFO_SOURCES` (a reward term, the
        cost, channels of the last state, the actuator forces, a task signal, x_lead, t),
        ``indices`` into that source, kind scalar | vector | shaped | flag. The info row,
        its compiled fill and the dict all follow it."""
        def channels(idx):  # an index array gives (n, k) columns, a scalar index (n,)
            return list(np.atleast_1d(idx)), "vector" if np.ndim(idx) else "scalar"

        lateral = self._lateral_idx is not None
        carbody, carbody_kind = channels(self._carbody_idx)
        spec = [(key, "term", [k], "scalar") for k, key in enumerate(self.term_keys)]
        spec += [
            ("cost", "cost", [0], "scalar"),
            ("carbody_acc", "last", carbody, carbody_kind),
            # (n_wheelsets, 2) per run on the spatial model; the vertical model's (4,)
            ("wheel_rail_force", "last", list(np.atleast_1d(self._ch.wheel_force)),
             "shaped" if len(self._force_shape) > 1 else "vector"),
            ("actuator_force", "force", list(range(self.n_actuators)), "vector"),
            ("wheel_unloading", "signal", [F_UNLOAD], "scalar"),
            ("airborne", "signal", [F_AIR], "flag"),
            ("bump_stop", "signal", [F_BUMP], "flag"),
            ("x_lead", "x_lead", [0], "scalar"),
            ("t", "t", [0], "scalar"),
        ]
        if lateral:
            lat, lat_kind = channels(self._lateral_idx)
            spec += [("carbody_lateral_acc", "last", lat, lat_kind),
                     ("derailment_coefficient", "signal", [F_QP], "scalar"),
                     ("axle_force_ratio", "signal", [F_AXLE], "scalar"),
                     ("flange_climb", "signal", [F_CLIMB], "flag")]
        return spec

    def _plan_info(self) -> None:
        """The step's info dict (:meth:`info_spec`) as views of one row per run, which the
        compiled :func:`episode_info` fills (one copy per step instead of a dozen
        gathers)."""
        kinds = {"scalar": 0, "vector": 1, "shaped": 2, "flag": 3}  # compared per step
        cols, source, index, flags = [], [], [], []
        for key, src, idx, kind in self.info_spec():
            lo = len(source)
            source += [INFO_SOURCES.index(src)] * len(idx)
            index += idx
            cols.append((key, lo, len(source), kinds[kind]))
            if kind == "flag":
                flags.append((key, idx[0]))
        self._info_cols = cols
        # each flag's column of the booleans episode_info writes
        self._info_of_row = InfoBuilder(cols, {key: k for k, (key, _) in enumerate(flags)})
        self._info_source = np.array(source, dtype=np.int64)
        self._info_index = np.array(index, dtype=np.int64)
        self._info_flag_signals = np.array([i for _, i in flags], dtype=np.int64)
        self._info_row = np.zeros((self.n_envs, len(source)))
        self._info_flags = np.zeros((self.n_envs, len(flags)), dtype=np.bool_)
        self._n_done = np.zeros(1, dtype=np.int64)  # runs that ended in the last step
        self._terminated = np.zeros(self.n_envs, dtype=np.bool_)
        self._truncated = np.zeros(self.n_envs, dtype=np.bool_)

    def _info_of_run(self, b: int) -> dict:
        """Run b's info dict from its info row (what the single env returns): scalars as
        Python floats and bools (one conversion of the row), arrays as views of one copy."""
        row = self._info_row[b].copy()
        return self._info_of_row.build(row, row.tolist(), self._force_shape)

    def _info_views(self) -> dict:
        """The info dict over the batch: views of one copy of its info rows (and of its
        flags)."""
        return self._info_of_row.build_batch(self._info_row.copy(), self._info_flags.copy(),
                                             (self.n_envs,) + self._force_shape)

    @property
    def n_done(self) -> int:
        """How many runs ended (terminated or truncated) in the last step."""
        return self._n_done.item(0)

    def _extend_profiles(self) -> None:
        """Build the runs' profiles on (a no-op for a model holding them whole) and count
        the control steps until one could be needed again."""
        margin = self.model.extend_profiles(self._profile_ahead_m)
        self._profile_steps_left = (int(min(margin / self._profile_step_m, 1e9))
                                    if margin > 0 else 0)

    # ------------------------------------------------------------------ state
    _STATE_CORE = ("u", "last_action", "P0", "H_lim", "steps", "airborne_s", "climb_s",
                   "history", "wstate", "wstate_l", "_static_X", "v_est", "_contact",
                   "_term_scale", "_base_cmd")

    def get_state(self, b: int) -> dict:
        """Everything that determines run b's future (for planners): a dict of copies."""
        st = {f"model.{k}": v for k, v in self.model.get_state(b).items()}
        st.update({f"core.{k}": np.copy(getattr(self, k)[b]) for k in self._STATE_CORE})
        st["core.curve"] = self._curves[b]
        st["rng"] = self.rngs[b].bit_generator.state
        if self._base is not None:  # a classical base controller's own state (observers)
            st["core.base_controller"] = copy.deepcopy(self._base[b])
        if self._estimators is not None:
            st["core.estimator"] = copy.deepcopy(self._estimators[b])
        return st

    # the task's state arrays that must be finite in a snapshot (its counters are integers)
    _STATE_FINITE = frozenset({"u", "last_action", "P0", "H_lim", "airborne_s", "climb_s",
                               "history", "wstate", "wstate_l", "_static_X", "v_est",
                               "_term_scale", "_base_cmd"})

    def check_state(self, b: int, state, who: str) -> None:
        """Refuse a snapshot that is not one of this env's (:meth:`get_state`): another
        model's, another batch's or configuration's, a key missing or unknown, an array of
        another shape or dtype, a non-finite value, a foreign generator state. Raises
        ValueError naming the key; nothing is set."""
        if not isinstance(state, dict):
            raise ValueError(f"{who}: the state must be a dict from get_state(), got "
                             f"{describe_value(state)}")
        model_state = {k[len("model."):]: v for k, v in state.items()
                       if isinstance(k, str) and k.startswith("model.")}
        self.model.check_state(b, model_state, who, prefix="model.")
        expected = set(self.get_state_keys(b))
        missing = sorted(expected - set(state))
        unknown = sorted(set(map(str, state)) - expected)
        if missing or unknown:
            raise ValueError(f"{who}: the state does not match this env's get_state() "
                             + (f"(missing: {', '.join(missing)})" if missing else "")
                             + (f" (unknown: {', '.join(unknown)})" if unknown else ""))
        for k in self._STATE_CORE:
            check_state_array(state[f"core.{k}"], getattr(self, k)[b], who, f"core.{k}",
                              finite=k in self._STATE_FINITE)
        curve = state["core.curve"]
        if not (curve is None or isinstance(curve, CurveConfig)):
            raise ValueError(f"{who}: state['core.curve'] must be a curve config or None, "
                             f"got {describe_value(curve)}")
        rng_state = state["rng"]
        own = self.rngs[b].bit_generator.state
        if not (isinstance(rng_state, dict)
                and rng_state.get("bit_generator") == own["bit_generator"]):
            raise ValueError(f"{who}: state['rng'] must be a {own['bit_generator']} state "
                             f"(numpy bit_generator.state), got {describe_value(rng_state)}")

    def get_state_keys(self, b: int) -> list[str]:
        """The keys of :meth:`get_state` (without copying the arrays)."""
        keys = [f"model.{k}" for k in self.model.get_state_keys(b)]
        keys += [f"core.{k}" for k in self._STATE_CORE] + ["core.curve", "rng"]
        if self._base is not None:
            keys.append("core.base_controller")
        if self._estimators is not None:
            keys.append("core.estimator")
        return keys

    def set_state(self, b: int, state: dict) -> None:
        who = f"{self.interface_name}.set_state"
        b = self.model.check_run_index(b, who)
        self.check_state(b, state, who)
        self.model.set_state(b, {k[len("model."):]: v for k, v in state.items()
                                 if k.startswith("model.")})
        for k in self._STATE_CORE:
            getattr(self, k)[b] = state[f"core.{k}"]
        self._curves[b] = state["core.curve"]
        if len(self._curve_ahead):
            self.curve_preview.set_curve(b, self._curves[b])
            self._curve_set[b] = True
        self.rngs[b].bit_generator.state = state["rng"]
        if self._base is not None:
            self._base[b] = copy.deepcopy(state["core.base_controller"])
        if self._estimators is not None:
            self._estimators[b] = copy.deepcopy(state["core.estimator"])
        self._profile_steps_left = 0  # its profile may be built less far
        self._divergence.restart([b])  # a replay starts from the state set

    # ------------------------------------------------------------------ step
    def _check_actions(self, a: np.ndarray) -> None:
        bad = ~np.isfinite(a)
        if bad.any():
            b, j = (int(i) for i in np.argwhere(bad)[0])
            raise ValueError(
                f"{self.interface_name}.step: non-finite action {a[b, j]} for env {b}, "
                f"action index {j} "
                f"({self.actuator_names[j]} actuator): a diverged policy? Actions must "
                f"be finite, in [-1, 1]")

    def measurements(self, envs) -> dict:
        """Each run's latest measurement (``{run: measurement dict}``), what the base
        controller was last called on: for observers beside the env (a teacher labelling
        the states a policy visits, ``agents.behaviour_cloning``)."""
        return self._measurements(envs)

    @property
    def base_command(self) -> np.ndarray:
        """The base controller's command (N, (n_envs, n_act), the active actuators) for the
        coming step; zeros without a base."""
        return self._base_cmd.copy()

    def _measurements(self, envs) -> dict:
        """Each run's latest measurement as ``vtgym.simulate`` gives a controller (with the
        applied forces as ``last_action``), built once for the base and the observer."""
        out = {}
        for b in envs:
            m = self.model.measurement(b)
            m["last_action"] = self.model.actuator_force[b].copy()
            out[b] = m
        return out

    def _update_base_command(self, envs, sent: bool = False, measurements=None) -> None:
        """The base controller's command (N) for runs ``envs`` from each run's latest
        measurement (the one ``vtgym.simulate`` gives a controller), for the coming step;
        each base is called once per control step, as in ``simulate``. ``sent`` (after a
        step): a base with a filter (``command_sent``) first learns the command actually
        sent, its own plus the residual, which its prediction then uses."""
        ms = self._measurements(envs) if measurements is None else measurements
        for b in envs:
            if sent and self._base_hears_command:
                forces = np.zeros(len(self.model.actuator_names))
                forces[self._active] = self.last_action[b] * self.force_limit
                self._base[b].command_sent(forces)
            m = dict(ms[b])
            u = controller_forces(self._base[b], self._base[b](m), self.model.actuator_names,
                                  m["t"])
            self._base_cmd[b] = u[self.active]

    def _designed_for_speed(self, b: int, speed_m_per_s: float) -> None:
        """Run b's base controller and estimator as designed for its speed (rounded to
        BASE_DESIGN_STEP_KMH), as the benchmark builds a controller for its case's speed:
        an LQG designed for another speed is another controller. Built once per speed."""
        kmh = design_speed_kmh(3.6 * speed_m_per_s)
        cache = self.__dict__.setdefault("_designs", {})
        for spec_field, own in (("base_controller", self._base), ("estimator", self._estimators)):
            if own is None:
                continue
            key = (spec_field, kmh)
            if key not in cache:
                sc = self.scenario.replace(speed_kmh=float(kmh))
                cache[key] = make_base_controller(getattr(self.cfg, spec_field), sc, spec_field)
            own[b] = copy.deepcopy(cache[key])

    def _update_estimators(self, envs, sent: bool = False, measurements=None) -> None:
        """The observers' update from each run's latest measurement, their prediction made
        with the command just sent (``sent``: after a step; its ``last_action``)."""
        ms = self._measurements(envs) if measurements is None else measurements
        for b in envs:
            est = self._estimators[b]
            if sent:
                forces = np.zeros(len(self.model.actuator_names))
                forces[self._active] = self.last_action[b] * self.force_limit
                est.command_sent(forces)
            est(dict(ms[b]))

    # ------------------------------------------------------------------ the compiled step
    # attributes set on every step that no bundled argument holds (vtgym.physics.bundle)
    _UNBUNDLED = frozenset({"_profile_steps_left", "_step_slot"})

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name not in self._UNBUNDLED:  # it may have rebound a bundled argument
            slot = self.__dict__.get("_step_slot")
            if slot is not None:
                slot.clear()

    def _step_args(self) -> tuple:
        """:func:`vtgym.envs.step_kernels.env_step`'s bundled arguments: those of
        ``apply_actions`` (after the actions), ``after_physics`` and ``episode_info``."""
        cfg, m, ol, vel = self.cfg, self.model, self.obs_layout, self.velocity
        actuator = (self._residual, float(cfg.residual_scale),
                    float(cfg.base_skyhook_Ns_per_m), vel.state, self._skyhook_velocity,
                    self._base_cmd, self.force_limit, self.last_action, self.u,
                    float(self._actuator_alpha), float(self._actuator_max_du), self._active,
                    m.actuator_force)
        after = (self.rec, self._ch, self.sos_v, self.sos_l, self.wstate, self.wstate_l,
                 self.P0, self.H_lim, self._stroke_limit, self.u, self.force_limit, m.X,
                 self._term_signal, self._term_scale, self._limits, self.airborne_s,
                 self.climb_s, self.steps, self._signals, self._terms, self._out,
                 self._update_velocity, vel.state, ol.velocity_idx, float(vel.decay),
                 float(vel.gain), len(ol.velocity_names), m.last, ol.sensor_idx,
                 ol.sensor_scale, m.speed, self.last_action, ol.velocity_scale, self._raw,
                 self._sensors_only, self._obs32)
        info = (self._out, self._signals, self.airborne_s, self.climb_s, self.steps,
                float(cfg.max_airborne_s), float(cfg.max_flange_climb_s),
                F_BUMP if cfg.terminate_on_bump_stop else -1, self.episode_steps,
                self._terminated, self._truncated, self._terms, m.last, self.u, m.x_lead,
                m.t, self._info_source, self._info_index, self._info_row,
                self._info_flag_signals, self._info_flags, self._n_done)
        return actuator, after, info

    def step_bundles(self):
        """(the env's bundle, the model's): what the compiled step is given. The env's is
        rebuilt when the env rebinds one of its arguments (any attribute set but
        ``_UNBUNDLED``) or the model rebuilt its own (it rebound one of its arrays)."""
        physics = self.model.args_bundle()
        slot = self.__dict__.get("_step_slot")
        if slot is None:
            slot = self._step_slot = BundleSlot()
        return slot.get(self._step_args, physics), physics

    def _compiled_step(self, a: np.ndarray) -> int:
        """:func:`~vtgym.envs.step_kernels.env_step` or its parallel form on the bundles,
        whichever runs faster here now (:class:`vtgym.runtime.ParallelChoice`: on a busy
        machine, or beside a learner's threads, the parallel one can be the slower), straight
        through the machine code resolved for their types and the action's (float32 or
        float64); those entries are noted in the env's bundle slot (``call``: the model's
        bundle slot and bundle, {(parallel, action dtype): entry}) for as long as both
        bundles stand, so a steady step skips the look-ups."""
        parallel = self._parallel_choice.choose() if self._parallel_possible else False
        # a parallel entry only while parallel launches are still allowed (not in a forked
        # child of an OpenMP process: vtgym.runtime)
        parallel = parallel and parallel_allowed()
        t0 = perf_counter()
        bad = self._call_step(a, parallel)
        if self._parallel_possible:
            self._parallel_choice.record(parallel, perf_counter() - t0)
        return bad

    def _call_step(self, a: np.ndarray, parallel: bool) -> int:
        slot = self.__dict__.get("_step_slot")
        key = (parallel, a.dtype.char)
        if slot is not None and slot.bundle is not None:
            noted = slot.call
            # the model's bundle as it stands (a look-up of its slot, not a rebuild)
            if noted is not None and noted[0].bundle is noted[1]:
                entry = noted[2].get(key)
                if entry is not None:
                    return entry(slot.bundle, noted[1], a, self.n_sub, self._record_every)
        task, physics = self.step_bundles()
        call = self._env_step_parallel if parallel else self._env_step
        kernel_key = (task._type, physics._type, a.dtype.char)
        bad = call(kernel_key, task, physics, a, self.n_sub, self._record_every)
        entry = call._entry.get(kernel_key)
        noted = self._step_slot.call
        if noted is None or noted[1] is not physics:
            noted = self._step_slot.call = (self.model._args_slot, physics, {})
        if entry is not None:
            noted[2][key] = entry
        return bad

    def _advance(self, action) -> np.ndarray:
        """The control step of every run (the compiled step, then what needs Python); its
        observation, (n_envs, obs_dim) float32 (the env's buffer when the compiled step
        made it: copy before the next step)."""
        a = action
        watch = self._divergence
        watch.before_step()
        if self._compiled_step(a) >= 0:
            self._check_actions(a)  # raises; nothing was stepped
        watch.after_step()
        if self.divergence:
            self.divergence.clear()
        if self._n_done[0]:
            for b in np.flatnonzero(self._out[:, O_FINITE] <= 0):  # a non-finite state
                self.divergence[int(b)] = watch.diagnose(int(b))
        # an unbundled counter: set past __setattr__'s check of the bundled arguments
        left = self.__dict__["_profile_steps_left"] = self._profile_steps_left - 1
        if left <= 0:
            self._extend_profiles()
        if self._base is not None or self._estimators is not None:
            ms = self._measurements(self._all)
            if self._base is not None:
                self._update_base_command(self._all, sent=True, measurements=ms)
            if self._estimators is not None:
                self._update_estimators(self._all, sent=True, measurements=ms)
        if self._sensors_only:  # the compiled call has made the observation (no delay line)
            return self._obs32
        self._observe_extras(self._all, self._raw)
        return self._finish_observation(self._all, self._raw)

    def _actions(self, action, shape: tuple) -> np.ndarray:
        """``action`` checked for the compiled step: a C-contiguous float32 array (what a
        policy gives) or float64 of exactly ``shape`` as it is (the compiled step is
        resolved per action type, KernelCall, and refuses non-finite values itself);
        anything else through :func:`vtgym.arrays.as_float_array` (exact shape, real
        numbers, finite), so that no array of another size reaches the unchecked kernel."""
        a = action
        if (type(a) is np.ndarray and a.shape == shape and a.dtype.char in "fd"
                and a.flags.c_contiguous):
            return a
        names = ", ".join(self.actuator_names)
        held = (f"one per enabled actuator: {names}" if len(shape) == 1
                else f"{self.n_envs} runs x {self.n_actuators} actuators ({names})")
        return as_float_array(a, shape, f"{self.interface_name}.step", "action",
                              hint=held)

    def step(self, action: np.ndarray, info_of_run: int | None = None):
        """One control step of every run: (obs, reward, terminated, truncated, info), info
        over the batch (arrays, one row per run), or run ``info_of_run``'s alone; each
        array a new one (reward float64). ``action``: (n_envs, n_enabled_actuators)."""
        obs = self._advance(self._actions(action, self._batch_action_shape))
        info = self._info_views() if info_of_run is None else self._info_of_run(info_of_run)
        if self.divergence:
            self._add_divergence(info, info_of_run)
        return (obs.copy(), self._out[:, O_REWARD].copy(), self._terminated.copy(),
                self._truncated.copy(), info)

    def step_single(self, action: np.ndarray):
        """:meth:`step` of a batch of one, as the single env returns it: (obs (obs_dim,),
        reward, terminated, truncated, info) with Python scalars."""
        a = self._actions(action, self._single_action_shape)
        obs = self._advance(a.reshape(self._batch_action_shape))  # a view: (1, n)
        info = self._info_of_run(0)
        if self.divergence:
            self._add_divergence(info, 0)
        # ndarray.item(0): a Python scalar straight from the buffer (a numpy scalar's
        # .item() costs ~0.4 us more, a tenth of the step's Python)
        return (obs[0].copy(), self._out.item(0), self._terminated.item(0),
                self._truncated.item(0), info)

    def _add_divergence(self, info: dict, run: int | None) -> None:
        """A diverged run's diagnosis in the step's info (:meth:`_advance`): the single
        run's ``divergence`` (its message) and ``divergence_cause`` (step, physics,
        contact, input...); over a batch, object arrays of them with gymnasium's
        ``_divergence`` mask."""
        if run is not None:
            d = self.divergence.get(run)
            if d is not None:
                info["divergence"], info["divergence_cause"] = d["message"], d["cause"]
            return
        message = np.full(self.n_envs, "", dtype=object)
        cause = np.full(self.n_envs, "", dtype=object)
        for b, d in self.divergence.items():
            message[b], cause[b] = d["message"], d["cause"]
        info["divergence"], info["divergence_cause"] = message, cause
        info["_divergence"] = message != ""

    def observation_names(self) -> list[str]:
        names = list(self.obs_layout.names)
        for kind in ("curvature", "cant"):
            names += [f"{kind}_ahead_{d:g}m" for d in self._curve_ahead]
        if self.cfg.privileged_obs:
            dof_names = self.model.vehicle_dof_names
            names += [f"{dof_names[i]}_disp" for i in self._privileged_pos]
            names += [f"{n}_vel" for n in dof_names]
        if self.cfg.preview_m > 0:
            names += [f"preview_{i}" for i in range(self.cfg.preview_points)]
        if self.cfg.observe_base_command:
            names += [f"base_command_{n}" for n in self.actuator_names]
        names += [f"base_estimate_{n}" for n in self.base_estimate_names]
        names += [f"estimate_{n}" for n in self.estimator_names]
        return names


# the vertical model's task (the name the vertical env has always used)
VerticalSuspensionCore = SuspensionCore
