"""A gain-scheduled controller: two classical controllers blended by a measured level.

No one linear law is best everywhere. On the vertical model ``skyhook_acc`` leaves 3.5-6
times less car-body acceleration than the LQG on smooth track, while where the 10 kN
actuator saturates (the German low-disturbance spectrum at 300-350 km/h) the LQG is the
better law; on the spatial model the lateral LQG with the strokes among its sensors is the
best law on tangent track and the modal skyhook in a curve. A railway engineer schedules
them, as a flight controller schedules its gains with the dynamic pressure:

    u = (1 - w) u_smooth + w u_rough,
    w = clip((level - zero_below) / (full_at - zero_below), 0, 1)

with ``level`` the running RMS of one measurement channel over ``window_s`` (all its
elements' mean square; an exponential window, its mean over the samples so far until the
window has filled), or with ``window_s: 0`` the channel's largest absolute element now (the
line's lateral acceleration a_u, known from the line data). Both controllers run at every
step, and one with a filter (``command_sent``) is told the blended command, so its
prediction follows what drove the actuators. Used as a residual's base in an env, the
controller passes on the command the env sent (its own plus the residual).

A spec in ``configs/agents/controllers.yaml``::

    skyhook_acc_lqg_scheduled:
      type: scheduled
      smooth: skyhook_acc          # a controller name of the specs file, or a spec mapping
      rough: lqg
      schedule: {channel: bogie_acc, window_s: 1.0, zero_below: 1.0, full_at: 1.6}
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ScheduledController", "SCHEDULE_KEYS", "inline_parts", "check_scheduled_specs"]

SCHEDULE_KEYS = ("channel", "window_s", "zero_below", "full_at")


def check_schedule(schedule) -> dict:
    """``schedule`` checked: a mapping of ``channel`` (a measurement name), ``window_s`` >= 0,
    0 <= ``zero_below`` < ``full_at`` (the channel's units); clear errors naming the key."""
    if not isinstance(schedule, dict) or set(schedule) != set(SCHEDULE_KEYS):
        raise ValueError(f"schedule = {schedule!r} must be a mapping of exactly "
                         f"{', '.join(SCHEDULE_KEYS)}")
    if not isinstance(schedule["channel"], str) or not schedule["channel"]:
        raise ValueError(f"schedule.channel = {schedule['channel']!r} must be a measurement "
                         "channel's name (e.g. bogie_acc, line_lateral_acc)")
    out = {"channel": schedule["channel"]}
    for key in ("window_s", "zero_below", "full_at"):
        try:
            out[key] = float(schedule[key])
        except (TypeError, ValueError):
            raise ValueError(f"schedule.{key} = {schedule[key]!r} must be a number") from None
        if not math.isfinite(out[key]):
            raise ValueError(f"schedule.{key} = {schedule[key]!r} must be finite")
    if out["window_s"] < 0:
        raise ValueError(f"schedule.window_s = {schedule['window_s']} must be >= 0 (0: the "
                         "channel's level now, no window)")
    if not 0 <= out["zero_below"] < out["full_at"]:
        raise ValueError(f"schedule: need 0 <= zero_below ({out['zero_below']}) < full_at "
                         f"({out['full_at']}), in the channel's units")
    return out


def inline_parts(specs: dict) -> dict:
    """``specs`` with each scheduled spec's ``smooth`` and ``rough`` given by name replaced by
    that name's spec in ``specs`` itself: a specs file of one's own (``vtgym benchmark
    --controllers-file``) may schedule its own controllers. Names it lacks stay, for
    :meth:`ScheduledController.from_scenario`'s error."""
    out = dict(specs)
    for name, spec in specs.items():
        if isinstance(spec, dict) and spec.get("type") == "scheduled":
            out[name] = {**spec, **{role: specs[spec[role]] for role in ("smooth", "rough")
                                    if isinstance(spec.get(role), str)
                                    and isinstance(specs.get(spec[role]), dict)}}
    return out


def check_scheduled_specs(specs: dict, names) -> None:
    """The scheduled specs among ``names`` checked before any run: their keys, their
    ``schedule``, and each part a classical spec (after :func:`inline_parts`); a clear error
    naming the controller and the key."""
    for name in names:
        spec = specs.get(name)
        if not (isinstance(spec, dict) and spec.get("type") == "scheduled"):
            continue
        extra = set(spec) - {"type", "description", "smooth", "rough", "schedule"}
        if extra or "schedule" not in spec:
            raise ValueError(f"scheduled controller {name!r}: keys smooth, rough, schedule "
                             f"(and description); got {sorted(spec)}")
        try:
            check_schedule(spec["schedule"])
        except ValueError as e:
            raise ValueError(f"scheduled controller {name!r}: {e}") from None
        for role in ("smooth", "rough"):
            part = spec.get(role)
            if not (isinstance(part, dict) and "type" in part):
                raise ValueError(f"scheduled controller {name!r}: {role} = {part!r} is not a "
                                 "controller of the specs (a name or a spec mapping)")
            if part["type"] in ("policy", "scheduled"):
                raise ValueError(f"scheduled controller {name!r}: {role} must be a classical "
                                 f"controller, not {part['type']!r}")


class ScheduledController:
    """``(1 - w) smooth(m) + w rough(m)``, w scheduled by a measured level (module doc)."""

    def __init__(self, smooth, rough, schedule: dict, control_rate_hz: float,
                 name: str = "scheduled"):
        self.smooth, self.rough = smooth, rough
        self.schedule = check_schedule(schedule)
        if not (math.isfinite(control_rate_hz) and control_rate_hz > 0):
            raise ValueError(f"control_rate_hz = {control_rate_hz} must be > 0")
        self.control_rate_hz = float(control_rate_hz)
        self.name = name
        window = self.schedule["window_s"]
        if 0 < window < 1.0 / self.control_rate_hz:
            raise ValueError(f"schedule.window_s = {window} must be 0 or >= the control "
                             f"step ({1.0 / self.control_rate_hz:g} s)")
        self._alpha = 1.0 / (window * self.control_rate_hz) if window > 0 else 1.0
        own = [set(getattr(c, "models", ())) for c in (smooth, rough)]
        if all(own):
            self.models = tuple(sorted(own[0] & own[1]))
            if not self.models:
                raise ValueError(f"scheduled controller {name!r}: smooth drives the "
                                 f"{sorted(own[0])} model(s), rough the {sorted(own[1])}")
        self._filtered = [c for c in (smooth, rough) if hasattr(c, "estimate_names")]
        self.reset()

    @classmethod
    def from_scenario(cls, scenario, smooth, rough, schedule, name: str = "scheduled"):
        """Both controllers built for ``scenario`` from their names in the shipped specs or
        their spec mappings."""
        from .registry import load_controller_specs, make_controller

        specs = None
        parts = []
        for role, spec in (("smooth", smooth), ("rough", rough)):
            if isinstance(spec, str):
                specs = specs if specs is not None else load_controller_specs()
                if spec not in specs:
                    raise ValueError(f"scheduled controller {name!r}: {role} = {spec!r} is "
                                     f"not in the controller specs; allowed: "
                                     f"{', '.join(specs)}")
                role_name, spec = spec, specs[spec]
            elif isinstance(spec, dict) and "type" in spec:
                role_name = f"{name}.{role}"
            else:
                raise ValueError(f"scheduled controller {name!r}: {role} = {spec!r} must be "
                                 "a controller name or a spec mapping with a type")
            if spec.get("type") in ("policy", "scheduled"):
                raise ValueError(f"scheduled controller {name!r}: {role} must be a classical "
                                 f"controller, not {spec['type']!r}")
            parts.append(make_controller(role_name, spec, scenario))
        return cls(*parts, schedule=schedule,
                   control_rate_hz=scenario.control.control_rate_hz, name=name)

    # ------------------------------------------------------------------ the filters' state
    @property
    def estimate_names(self) -> tuple:
        """The estimates of the controllers with a filter (``observe_base_state``), each
        named by its role where both have one."""
        if len(self._filtered) == 2:
            return tuple(f"{role}:{n}" for role, c in zip(("smooth", "rough"), self._filtered,
                                                          strict=True)
                         for n in c.estimate_names)
        return tuple(self._filtered[0].estimate_names) if self._filtered else ()

    def estimate(self) -> np.ndarray:
        return (np.concatenate([c.estimate() for c in self._filtered]) if self._filtered
                else np.zeros(0))

    def command_sent(self, forces) -> None:
        """The command the env sent (this controller's plus a residual), for the filters."""
        for c in (self.smooth, self.rough):
            if callable(getattr(c, "command_sent", None)):
                c.command_sent(forces)

    def reset(self, seed=None):
        for c in (self.smooth, self.rough):
            if callable(getattr(c, "reset", None)):
                c.reset(seed)
        self._mean_square = 0.0
        self._samples = 0
        self.weight = 0.0  # the rough controller's share in the last command

    # ------------------------------------------------------------------ the command
    def level(self, m) -> float:
        """The schedule's level from this measurement (updates the running window)."""
        key = self.schedule["channel"]
        if key not in m:
            raise ValueError(f"schedule.channel = {key!r} is not in the measurement; it has "
                             f"{', '.join(sorted(k for k in m if not k.startswith('_')))}")
        x = np.asarray(m[key], float).reshape(-1)
        if self.schedule["window_s"] == 0:
            return float(np.max(np.abs(x)))
        self._samples += 1
        alpha = max(self._alpha, 1.0 / self._samples)  # the plain mean until the window fills
        self._mean_square += alpha * (float(np.mean(x * x)) - self._mean_square)
        return math.sqrt(self._mean_square)

    def __call__(self, m) -> np.ndarray:
        s = self.schedule
        w = min(1.0, max(0.0, (self.level(m) - s["zero_below"])
                         / (s["full_at"] - s["zero_below"])))
        u_smooth = np.asarray(self.smooth(m), float)
        u_rough = np.asarray(self.rough(m), float)
        u = (1.0 - w) * u_smooth + w * u_rough
        self.weight = w
        self.command_sent(u)
        return u
