"""Baseline controllers: measurement dict in, two actuator forces (N) out.

Every controller is a callable ``controller(measurement) -> (u_front, u_rear)`` with a
``reset(seed=None)`` method: the interface of ``vtgym.simulate`` (see its module doc for
the measurement's keys; forces push the car body UP and the bogie down). In the gymnasium
env, :class:`ControllerPolicy` turns any of them into an action policy.

Sign conventions (user convention, positive up): the secondary stroke ``s`` is car body
minus bogie (extension positive); the passive damper pulls the car body with ``-c2 s'``.

* skyhook: ``u = -c_sky v_body``: a damper to an inertial reference above the car body;
* groundhook: ``u = +c_gnd v_bogie``: the same for the bogie (the reaction ``-u`` damps it);
* hybrid: both, and optionally ``+kappa c2 s'``, which cancels the fraction ``kappa`` of
  the passive secondary damper (it transmits the bogie's high-frequency motion);
* LQG: LQR state feedback of a linear half-vehicle design model with a steady-state
  Kalman filter on the vehicle's sensors (:mod:`agents.lqg`).

Absolute velocities are estimated as a real vehicle must, by leaky (high-pass) integration
of the accelerometers, unless ``velocity="privileged"`` takes the simulator's true values.
"""

from __future__ import annotations

import math

import numpy as np

from vtgym.arrays import controller_forces
from vtgym.control import ActuatorLaw, LeakyIntegrator

__all__ = ["PassiveController", "HybridController", "SkyhookController", "GroundhookController",
           "LeakyIntegrator", "LaggedActuator", "ControllerPolicy"]


class PassiveController:
    """u = 0: the passive vehicle (any model: as many zeros as it has actuators)."""

    name = "passive"
    models = None  # every model

    def reset(self, seed=None):
        pass

    def __call__(self, measurement) -> np.ndarray:
        return np.zeros_like(np.asarray(measurement["last_action"], float))


class HybridController:
    """Skyhook + groundhook + passive-damper compensation, per bogie:

        u_j = -c_sky v_body,j - m_a a_body,j + c_gnd v_bogie,j + kappa c2 s'_j

    ``c_sky_Ns_per_m``, ``c_gnd_Ns_per_m`` >= 0; ``acc_feedback_kg`` (m_a >= 0: the car
    body's measured acceleration above the bogie fed back, an added "sky mass": with the
    skyhook the PD on the car body's absolute motion); ``damper_compensation`` (kappa) in [0, 1]
    with ``secondary_damping_Ns_per_m`` the passive damper's c2 (per bogie, half vehicle);
    ``velocity``: "estimated" (leaky-integrated accelerometers) or "privileged" (true);
    ``control_rate_hz``: the rate the controller is called at (the estimator's step);
    ``force_limit_N``: saturation (the simulator saturates again at its actuator limit).
    """

    kind = "hybrid"
    models = ("vertical",)  # reads the vertical model's measurement keys

    def __init__(self, c_sky_Ns_per_m: float = 0.0, c_gnd_Ns_per_m: float = 0.0,
                 damper_compensation: float = 0.0, secondary_damping_Ns_per_m: float = 0.0,
                 velocity: str = "estimated", highpass_hz: float = 0.2,
                 control_rate_hz: float = 500.0, force_limit_N: float = math.inf,
                 name: str | None = None, acc_feedback_kg: float = 0.0):
        for n, v in (("c_sky_Ns_per_m", c_sky_Ns_per_m), ("c_gnd_Ns_per_m", c_gnd_Ns_per_m),
                     ("secondary_damping_Ns_per_m", secondary_damping_Ns_per_m),
                     ("acc_feedback_kg", acc_feedback_kg)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{n} = {v} must be >= 0 and finite")
        if not 0.0 <= damper_compensation <= 1.0:
            raise ValueError(f"damper_compensation = {damper_compensation} must be in [0, 1]")
        if velocity not in ("estimated", "privileged"):
            raise ValueError(f"velocity = {velocity!r}; allowed: 'estimated', 'privileged'")
        if not highpass_hz > 0:
            raise ValueError(f"highpass_hz = {highpass_hz} must be > 0")
        if not control_rate_hz > 0:
            raise ValueError(f"control_rate_hz = {control_rate_hz} must be > 0")
        if not force_limit_N > 0:
            raise ValueError(f"force_limit_N = {force_limit_N} must be > 0")
        self.c_sky = float(c_sky_Ns_per_m)
        self.c_gnd = float(c_gnd_Ns_per_m)
        self.c_comp = float(damper_compensation) * float(secondary_damping_Ns_per_m)
        self.m_acc = float(acc_feedback_kg)
        self.velocity = velocity
        self.limit = float(force_limit_N)
        self.control_rate_hz = float(control_rate_hz)
        self._body = LeakyIntegrator(highpass_hz, 1.0 / control_rate_hz)
        self._bogie = LeakyIntegrator(highpass_hz, 1.0 / control_rate_hz)
        self.name = name or f"{self.kind}_{velocity}"
        self.reset()

    def reset(self, seed=None):
        self._body.reset()
        self._bogie.reset()

    @property
    def v_est(self) -> np.ndarray:
        """The car-body velocity estimate above the bogies, m/s."""
        return self._body.state

    def velocities(self, m) -> tuple[np.ndarray, np.ndarray]:
        """(car body above each bogie, bogie) absolute velocities, m/s."""
        if self.velocity == "privileged":
            return np.asarray(m["carbody_vel"], float), np.asarray(m["bogie_vel"], float)
        return (self._body(np.asarray(m["carbody_acc"], float)[1:3]),
                self._bogie(m["bogie_acc"]))

    def __call__(self, m) -> np.ndarray:
        v_body, v_bogie = self.velocities(m)
        u = (-self.c_sky * v_body + self.c_gnd * v_bogie
             + self.c_comp * np.asarray(m["secondary_stroke_rate"], float))
        if self.m_acc:
            u = u - self.m_acc * np.asarray(m["carbody_acc"], float)[1:3]
        return np.clip(u, -self.limit, self.limit)

    @classmethod
    def from_scenario(cls, scenario, **gains):
        """With c2, the control rate and the force limit taken from a ``ScenarioConfig``."""
        gains.setdefault("secondary_damping_Ns_per_m",
                         scenario.vehicle.secondary_damping_Ns_per_m)
        gains.setdefault("control_rate_hz", scenario.control.control_rate_hz)
        gains.setdefault("force_limit_N", scenario.control.actuator_force_limit_N)
        return cls(**gains)


class SkyhookController(HybridController):
    """Karnopp skyhook ``u_j = -c_sky v_body,j`` (optionally with passive-damper
    compensation, ``damper_compensation``): see :class:`HybridController`."""

    kind = "skyhook"

    def __init__(self, c_sky_Ns_per_m: float = 5.0e4, velocity: str = "estimated", **kw):
        super().__init__(c_sky_Ns_per_m=c_sky_Ns_per_m, velocity=velocity, **kw)


class GroundhookController(HybridController):
    """Groundhook ``u_j = +c_gnd v_bogie,j``: the actuator's reaction damps the bogie's
    absolute motion, which lowers the dynamic wheel load: see :class:`HybridController`."""

    kind = "groundhook"

    def __init__(self, c_gnd_Ns_per_m: float = 5.0e4, velocity: str = "estimated", **kw):
        super().__init__(c_gnd_Ns_per_m=c_gnd_Ns_per_m, velocity=velocity, **kw)


class LaggedActuator:
    """An actuator model around a controller: the env's law (:class:`vtgym.control.ActuatorLaw`:
    saturation at ``force_limit_N``, then per control period the exact first-order-lag
    fraction ``1 - exp(-2 pi f_bw dt)``, at most ``rate_limit * dt``). ``bandwidth_hz=None``
    is an ideal actuator."""

    def __init__(self, controller, force_limit_N: float, control_rate_hz: float,
                 bandwidth_hz: float | None = 15.0, rate_limit_N_per_s: float = 1.0e6):
        if not control_rate_hz > 0:
            raise ValueError(f"control_rate_hz = {control_rate_hz} must be > 0")
        self.law = ActuatorLaw(force_limit_N, 1.0 / control_rate_hz, bandwidth_hz,
                               rate_limit_N_per_s)
        self.controller = controller
        self.limit = float(force_limit_N)
        self.control_rate_hz = float(control_rate_hz)
        self.name = getattr(controller, "name", type(controller).__name__)
        self.models = getattr(controller, "models", None)
        self.force = None

    def reset(self, seed=None):
        self.force = None
        if hasattr(self.controller, "reset"):
            self.controller.reset(seed=seed)

    def __call__(self, m) -> np.ndarray:
        # the inner controller's command checked as simulate() checks a controller's (one
        # finite force per actuator): a NaN never becomes an actuator command
        out = self.controller(m)
        if "last_action" in m:  # a model's measurement: one force per actuator
            n_act = len(m["last_action"])
        elif self.force is not None:  # as many as the first command had
            n_act = self.force.shape[1]
        else:
            n_act = max(np.size(out), 1) if np.ndim(out) == 1 else 1
        names = [f"actuator {j}" for j in range(n_act)]
        cmd = controller_forces(self.controller, out, names,
                                m.get("t", math.nan)).reshape(1, -1)
        if self.force is None:
            self.force = np.zeros_like(cmd)
        self.law.step(cmd, self.force)
        return self.force[0].copy()


class ControllerPolicy:
    """A measurement-dict controller as a policy of the gymnasium env: ``policy(env) ->
    action``, reading the env's model measurement (``env.unwrapped.core.model``) and scaling
    the commanded forces to actions in [-1, 1].

    The controller must be designed for the env's control rate (``1 / control_dt_s``; a
    controller built for ``env.unwrapped.core.scenario`` is): one with a different
    ``control_rate_hz`` is refused, naming both rates.
    """

    def __init__(self, controller):
        self.controller = controller

    def reset(self, seed=None):
        if hasattr(self.controller, "reset"):
            self.controller.reset(seed=seed)

    def _check(self, core):
        from vtgym.simulation import check_controller_model

        check_controller_model(self.controller, core.scenario.model)
        rate = getattr(self.controller, "control_rate_hz", None)
        env_rate = 1.0 / core.control_dt
        if rate is not None and abs(rate - env_rate) > 1e-6 * env_rate:
            raise ValueError(
                f"controller {getattr(self.controller, 'name', '?')!r} is designed for "
                f"{rate:g} Hz but the env steps at {env_rate:g} Hz (control_dt_s = "
                f"{core.control_dt:g} s): build it for env.unwrapped.core.scenario")

    def __call__(self, env) -> np.ndarray:
        core = env.unwrapped.core
        if getattr(self, "_checked", None) is not core:
            self._check(core)
            self._checked = core
        m = core.model.measurement(0)
        m["last_action"] = core.u[0].copy()
        return np.asarray(self.controller(m), float) / core.force_limit
