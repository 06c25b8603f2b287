"""Classical controllers of the spatial model: measurement dict in, six actuator forces out.

The spatial model's actuators, in the order of the action vector (``SpatialModel.actuators``):
``lateral_front``, ``lateral_rear`` (N, the car body pushed to the RIGHT +, the reaction on
the bogie), ``vertical_left_front``, ``vertical_right_front``, ``vertical_left_rear``,
``vertical_right_rear`` (N, the car body pushed UP +). Every controller here is a callable
``controller(measurement) -> np.ndarray`` of those six forces with ``reset(seed=None)``,
``name``, ``models = ("spatial",)``, ``control_rate_hz`` and a ``from_scenario`` taking the
control rate and the force limit from ``scenario.control`` (as :mod:`agents.controllers`).

* lateral skyhook (:class:`LateralSkyhookController`): ``u_lat,j = -c_sky v_lat,j``, with
  ``v_lat,j`` the car body's absolute lateral velocity above bogie j: a damper to an inertial
  reference beside the car body;
* modal skyhook (:class:`ModalSkyhookController`): the car body's sway
  ``(v_f + v_r) / 2`` and yaw ``(v_f - v_r) / 2`` (the velocity above the bogies split into
  its symmetric and antisymmetric parts), each damped with its own gain and recombined:
  ``u_f = -(c_sway sway + c_yaw yaw)``, ``u_r = -(c_sway sway - c_yaw yaw)``; with
  ``c_sway = c_yaw`` it is the per-bogie lateral skyhook, exactly;
* vertical skyhook on the spatial model (:class:`SpatialVerticalSkyhookController`): the
  vertical model's per-bogie skyhook ``F_j = -c_sky v_z,j`` (car body above bogie j), split
  equally between the left and the right actuator of that bogie (``F_j / 2`` each);
* combined (:class:`SpatialCombinedController`): the modal lateral skyhook on the lateral
  actuators and the vertical skyhook on the vertical ones (they act on different actuators:
  the force vector is the sum).

Absolute velocities are estimated as a real vehicle must, from the car body's lateral
accelerometers (``velocity="accelerometer"``, the default): what they read
(``carbody_lateral_accelerometer``: a curve's quasi-static a_u and the gravity tilt of the
body's roll included) less what the line's data and the speed predict of it
(``line_lateral_acc``: a_u at each accelerometer, as a tilting train takes it from its track
database) and less the tilt of the car body's steady roll that a_u causes
(``tilt_per_a_u`` times a_u; ``from_scenario`` takes it from the lateral design model's
quasi-static state, 0.19 for hs_passenger), then leaky-integrated
(:class:`vtgym.control.LeakyIntegrator`, corner ``highpass_hz``). ``velocity="estimated"``
integrates the model's track-relative lateral acceleration instead (an idealised sensor
that knows a_u and the body's roll), ``"privileged"`` takes the simulator's true velocity.
On spatial_v1's R 5500 m curve the reading ramps by 0.11 m/s^3 through the transition to
0.68 m/s^2 on the circle, of which the line data carry 0.56 and the tilt 0.11: left in, the
tilt alone would integrate to tau * 0.11 = 35 mm/s at a 0.5 Hz corner, three times the
force limit at the tuned 1e6 N s/m. A high-pass in place of the compensation (a second-order
band-pass, so that a constant reading gives no velocity) was tried and fails: it leads the
velocity by up to 180 degrees below its corner, the skyhook's damping turns negative there,
and the tuned gains rock the car body into the bump stops (Wd 0.04-0.15 m/s^2 against 0.016
compensated, two seeds).

A centring loop (:class:`StrokeCentring`, in every lateral controller here and in the
lateral LQG) keeps the car body off the bump stops where a curve's quasi-static stroke
comes near them, as active lateral suspensions in service do (their "centring" or
"hold-off" control): a spring ``centring_stiffness_N_per_m`` on the measured stroke beyond
``centring_onset_m`` (by default 0.6 of the bump stops' clearance). Within the onset it
gives nothing, so on tangent track and in gentle curves the controllers are as without it;
in the benchmark's curve (R 5500 m at 350 km/h, a passive stroke of 34 mm against 40 mm
stops) it holds the stroke near 26 mm, where the skyhook's swing at the transition's end
cannot reach the stops.

Caveat (the design model of :mod:`agents.lqg_lateral` shows it): a lateral skyhook on the
velocity at the centre of gravity, strong enough to hold it still, leaves the car body free
to roll about it on the primary springs and the anti-roll bar with little damping (a 0.9 Hz
mode, zeta ~0.09 at c_sky = 1e6 N s/m against the passive car body's least-damped 0.17);
the sway gain sets it, the yaw gain hardly (the modal skyhook's reason to keep them apart).
"""

from __future__ import annotations

import math

import numpy as np

from vtgym.control import LeakyIntegrator
from vtgym.physics.spatial.model import SpatialModel

__all__ = ["LateralSkyhookController", "ModalSkyhookController", "StrokeCentring",
           "SpatialVerticalSkyhookController", "SpatialCombinedController", "N_ACTUATORS",
           "LATERAL", "VERTICAL"]

# the spatial model's action vector, by its declared actuator groups
N_ACTUATORS = len(SpatialModel.actuators)
LATERAL = SpatialModel.actuator_group("lateral")  # lateral_front, lateral_rear
VERTICAL = SpatialModel.actuator_group("vertical")  # vertical left/right front, left/right rear
# "accelerometer": the car body's lateral accelerometers, as a vehicle has them (a curve's
# a_u and the gravity tilt in), less the line data's a_u and the tilt it causes, then
# leaky-integrated; "estimated": the model's lateral acceleration relative to the track's
# own motion, leaky-integrated (an idealised sensor); "privileged": the true velocity
VELOCITY_MODES = ("accelerometer", "estimated", "privileged")


def check_gain(name: str, value) -> float:
    """A damping gain: finite and >= 0 (else ValueError naming ``name``)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} must be a number >= 0") from None
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value} must be >= 0 and finite")
    return v


def check_positive(name: str, value, allow_inf: bool = False) -> float:
    """A rate, corner frequency or limit: > 0 (finite unless ``allow_inf``)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} must be a number > 0") from None
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ValueError(f"{name} = {value} must be > 0" + ("" if allow_inf else " and finite"))
    return v


def check_velocity(velocity: str) -> str:
    if velocity not in VELOCITY_MODES:
        raise ValueError(f"velocity = {velocity!r}; allowed: "
                         f"{', '.join(map(repr, VELOCITY_MODES))}")
    return velocity


# the centring loop's defaults: onset as a share of the bump stops' clearance, stiffness
CENTRING_ONSET_SHARE = 0.6
CENTRING_STIFFNESS_N_PER_M = 2.0e6
DEFAULT_BUMP_STOP_CLEARANCE_M = 0.04  # without a scenario (hs_passenger's)


class StrokeCentring:
    """The centring loop of an active lateral suspension: per bogie, a force
    ``-k sign(s) (|s| - onset)`` on the measured secondary lateral stroke s beyond
    ``onset_m`` (m, > 0), none within it; ``stiffness_N_per_m`` k >= 0 (0: off). It acts on
    the displacement transducers' reading (the bodies' relative displacement in the curve),
    so a curve's quasi-static stroke is what it limits."""

    def __init__(self, onset_m: float = CENTRING_ONSET_SHARE * DEFAULT_BUMP_STOP_CLEARANCE_M,
                 stiffness_N_per_m: float = CENTRING_STIFFNESS_N_PER_M):
        self.onset_m = check_positive("centring_onset_m", onset_m)
        self.stiffness = check_gain("centring_stiffness_N_per_m", stiffness_N_per_m)

    @staticmethod
    def onset_for(scenario) -> float:
        """The default onset for a scenario's vehicle: 0.6 of its bump stops' clearance."""
        spatial = getattr(scenario.vehicle, "spatial", None)
        clearance = (spatial.lateral_bump_stop_clearance_m if spatial is not None
                     else DEFAULT_BUMP_STOP_CLEARANCE_M)
        return CENTRING_ONSET_SHARE * float(clearance)

    def __call__(self, m) -> np.ndarray:
        """The two lateral actuators' centring forces (front, rear), N."""
        s = np.asarray(m["secondary_lateral_stroke"], float)
        beyond = np.maximum(np.abs(s) - self.onset_m, 0.0)
        return -self.stiffness * np.sign(s) * beyond


class _SpatialController:
    """Shared: the velocity mode, the control rate, the force limit and ``from_scenario``."""

    kind = "spatial"
    models = ("spatial",)  # reads the spatial model's measurement keys, six actuators
    centres = False  # drives the lateral actuators, with a centring loop

    def _setup(self, velocity, control_rate_hz, force_limit_N, name):
        self.velocity = check_velocity(velocity)
        self.control_rate_hz = check_positive("control_rate_hz", control_rate_hz)
        self.limit = check_positive("force_limit_N", force_limit_N, allow_inf=True)
        self.name = name or f"{self.kind}_{velocity}"

    def _clip(self, u: np.ndarray) -> np.ndarray:
        return np.clip(u, -self.limit, self.limit)

    @classmethod
    def from_scenario(cls, scenario, **gains):
        """With the control rate and the force limit taken from a ``ScenarioConfig`` (and a
        lateral controller's centring onset from its vehicle's bump stops)."""
        gains.setdefault("control_rate_hz", scenario.control.control_rate_hz)
        gains.setdefault("force_limit_N", scenario.control.actuator_force_limit_N)
        if cls.centres:
            gains.setdefault("centring_onset_m", StrokeCentring.onset_for(scenario))
            if gains.get("velocity") == "accelerometer" and scenario.curve is not None:
                from .lqg_lateral import quasi_static_tilt

                gains.setdefault("tilt_per_a_u", quasi_static_tilt(scenario))
        return cls(**gains)


class ModalSkyhookController(_SpatialController):
    """Modal lateral skyhook (see the module doc): sway and yaw of the car body damped with
    ``c_sway_Ns_per_m`` and ``c_yaw_Ns_per_m`` (N s/m per actuator, >= 0).

    ``velocity``: "accelerometer" (the car body's lateral accelerometers above the bogies,
    ``carbody_lateral_accelerometer``, less the line data's a_u, ``line_lateral_acc``, and
    the tilt it causes, then leaky-integrated), "estimated" (leaky-integrated
    ``carbody_lateral_acc``, relative to the track's motion) or "privileged"
    (``carbody_lateral_vel``); ``highpass_hz``: the estimator's corner;
    ``control_rate_hz``: the rate it is called at (the estimator's step); ``force_limit_N``:
    saturation (the simulator saturates again at its actuator limit);
    ``centring_onset_m``, ``centring_stiffness_N_per_m``: the centring loop
    (:class:`StrokeCentring`); ``tilt_per_a_u`` (>= 0, with "accelerometer"): the car
    body's quasi-static tilt per unit a_u subtracted with the line data's a_u
    (:func:`agents.lqg_lateral.quasi_static_tilt`; ``from_scenario`` sets it on a curve).
    The vertical actuators get zero.
    """

    kind = "modal_skyhook"
    centres = True

    def __init__(self, c_sway_Ns_per_m: float = 1.0e5, c_yaw_Ns_per_m: float = 1.0e5,
                 velocity: str = "accelerometer", highpass_hz: float = 0.2,
                 control_rate_hz: float = 500.0, force_limit_N: float = math.inf,
                 name: str | None = None,
                 centring_onset_m: float = CENTRING_ONSET_SHARE * DEFAULT_BUMP_STOP_CLEARANCE_M,
                 centring_stiffness_N_per_m: float = CENTRING_STIFFNESS_N_PER_M,
                 tilt_per_a_u: float = 0.0):
        self.c_sway = check_gain("c_sway_Ns_per_m", c_sway_Ns_per_m)
        self.tilt_per_a_u = check_gain("tilt_per_a_u", tilt_per_a_u)
        self.c_yaw = check_gain("c_yaw_Ns_per_m", c_yaw_Ns_per_m)
        self.highpass_hz = check_positive("highpass_hz", highpass_hz)
        self.centring = StrokeCentring(centring_onset_m, centring_stiffness_N_per_m)
        self._setup(velocity, control_rate_hz, force_limit_N, name)
        self._body = LeakyIntegrator(self.highpass_hz, 1.0 / self.control_rate_hz)
        self.reset()

    def reset(self, seed=None):
        self._body.reset()

    @property
    def v_est(self) -> np.ndarray:
        """The car-body lateral velocity estimate above the bogies (front, rear), m/s."""
        return self._body.state

    def lateral_velocities(self, m) -> np.ndarray:
        """The car body's absolute lateral velocity above each bogie (front, rear), m/s."""
        if self.velocity == "privileged":
            return np.asarray(m["carbody_lateral_vel"], float)
        if self.velocity == "accelerometer":
            # the reading less the line data's a_u and the tilt of the car body's steady
            # roll it causes (tilt_per_a_u, from_scenario: the design model's)
            line = np.asarray(m["line_lateral_acc"], float)
            acc = (np.asarray(m["carbody_lateral_accelerometer"], float)[1:3] - line[1:3]
                   - self.tilt_per_a_u * line[0])
        else:
            acc = np.asarray(m["carbody_lateral_acc"], float)[1:3]
        return self._body(acc)

    def lateral_forces(self, m) -> np.ndarray:
        v = self.lateral_velocities(m)
        sway = 0.5 * (v[0] + v[1])
        yaw = 0.5 * (v[0] - v[1])
        f_sway = -self.c_sway * sway
        f_yaw = -self.c_yaw * yaw
        return np.array([f_sway + f_yaw, f_sway - f_yaw])

    def __call__(self, m) -> np.ndarray:
        u = np.zeros(N_ACTUATORS)
        u[LATERAL] = self.lateral_forces(m) + self.centring(m)
        return self._clip(u)


class LateralSkyhookController(ModalSkyhookController):
    """Per-bogie lateral skyhook ``u_lat,j = -c_sky v_lat,j`` (``c_sky_Ns_per_m`` >= 0, N s/m
    per actuator): the modal skyhook with equal sway and yaw gains; the other arguments as
    :class:`ModalSkyhookController`."""

    kind = "lateral_skyhook"

    def __init__(self, c_sky_Ns_per_m: float = 1.0e5, velocity: str = "accelerometer", **kw):
        c = check_gain("c_sky_Ns_per_m", c_sky_Ns_per_m)
        super().__init__(c_sway_Ns_per_m=c, c_yaw_Ns_per_m=c, velocity=velocity, **kw)
        self.c_sky = c

    def lateral_forces(self, m) -> np.ndarray:
        return -self.c_sky * self.lateral_velocities(m)


class SpatialVerticalSkyhookController(_SpatialController):
    """Vertical skyhook on the spatial model's four vertical actuators: per bogie
    ``F_j = -c_sky v_z,j`` (``c_sky_Ns_per_m`` >= 0, N s/m per bogie; v_z,j the car body's
    absolute vertical velocity above bogie j), half of it on the left and half on the right
    actuator. ``velocity``: "accelerometer" or "estimated" (the same here: leaky-integrated
    ``carbody_acc`` above the bogies, which reads no quasi-static part) or "privileged"
    (``carbody_vel``); the lateral actuators get zero. Note the unit: the
    vertical model's per-bogie actuator drives half the car body, so its gain corresponds to
    twice that value here (the same force per unit of car-body mass).
    """

    kind = "spatial_vertical_skyhook"

    def __init__(self, c_sky_Ns_per_m: float = 1.0e6, velocity: str = "accelerometer",
                 highpass_hz: float = 0.2, control_rate_hz: float = 500.0,
                 force_limit_N: float = math.inf, name: str | None = None):
        self.c_sky = check_gain("c_sky_Ns_per_m", c_sky_Ns_per_m)
        self.highpass_hz = check_positive("highpass_hz", highpass_hz)
        self._setup(velocity, control_rate_hz, force_limit_N, name)
        self._body = LeakyIntegrator(self.highpass_hz, 1.0 / self.control_rate_hz)
        self.reset()

    def reset(self, seed=None):
        self._body.reset()

    @property
    def v_est(self) -> np.ndarray:
        """The car-body vertical velocity estimate above the bogies (front, rear), m/s."""
        return self._body.state

    def vertical_velocities(self, m) -> np.ndarray:
        if self.velocity == "privileged":
            return np.asarray(m["carbody_vel"], float)
        return self._body(np.asarray(m["carbody_acc"], float)[1:3])

    def vertical_forces(self, m) -> np.ndarray:
        """(left front, right front, left rear, right rear), N."""
        f = -0.5 * self.c_sky * self.vertical_velocities(m)
        return np.array([f[0], f[0], f[1], f[1]])

    def __call__(self, m) -> np.ndarray:
        u = np.zeros(N_ACTUATORS)
        u[VERTICAL] = self.vertical_forces(m)
        return self._clip(u)


class SpatialCombinedController(_SpatialController):
    """Modal lateral skyhook (``c_sway_Ns_per_m``, ``c_yaw_Ns_per_m``, ``lateral_highpass_hz``)
    on the lateral actuators plus the vertical skyhook (``c_sky_vertical_Ns_per_m`` per
    bogie, ``vertical_highpass_hz``) on the vertical ones; see the two classes."""

    kind = "spatial_combined"
    centres = True

    def __init__(self, c_sway_Ns_per_m: float = 1.0e5, c_yaw_Ns_per_m: float = 1.0e5,
                 c_sky_vertical_Ns_per_m: float = 1.0e6, velocity: str = "accelerometer",
                 lateral_highpass_hz: float = 0.2, vertical_highpass_hz: float = 0.2,
                 control_rate_hz: float = 500.0, force_limit_N: float = math.inf,
                 name: str | None = None,
                 centring_onset_m: float = CENTRING_ONSET_SHARE * DEFAULT_BUMP_STOP_CLEARANCE_M,
                 centring_stiffness_N_per_m: float = CENTRING_STIFFNESS_N_PER_M,
                 tilt_per_a_u: float = 0.0):
        # checked here first, so that an error names this class's parameters
        check_gain("c_sway_Ns_per_m", c_sway_Ns_per_m)
        check_gain("c_yaw_Ns_per_m", c_yaw_Ns_per_m)
        check_gain("c_sky_vertical_Ns_per_m", c_sky_vertical_Ns_per_m)
        check_positive("lateral_highpass_hz", lateral_highpass_hz)
        check_positive("vertical_highpass_hz", vertical_highpass_hz)
        self._setup(velocity, control_rate_hz, force_limit_N, name)
        self.lateral = ModalSkyhookController(
            c_sway_Ns_per_m, c_yaw_Ns_per_m, velocity=velocity, highpass_hz=lateral_highpass_hz,
            control_rate_hz=control_rate_hz, force_limit_N=force_limit_N,
            centring_onset_m=centring_onset_m,
            centring_stiffness_N_per_m=centring_stiffness_N_per_m, tilt_per_a_u=tilt_per_a_u)
        self.vertical = SpatialVerticalSkyhookController(
            c_sky_vertical_Ns_per_m, velocity=velocity, highpass_hz=vertical_highpass_hz,
            control_rate_hz=control_rate_hz, force_limit_N=force_limit_N)
        self.reset()

    def reset(self, seed=None):
        self.lateral.reset(seed)
        self.vertical.reset(seed)

    def __call__(self, m) -> np.ndarray:
        u = np.zeros(N_ACTUATORS)
        u[LATERAL] = self.lateral.lateral_forces(m) + self.lateral.centring(m)
        u[VERTICAL] = self.vertical.vertical_forces(m)
        return self._clip(u)
