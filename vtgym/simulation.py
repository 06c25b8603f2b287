"""Scripted simulation: ``vtgym.simulate(scenario, duration=..., controller=..., seed=...)``.

A controller is any callable ``controller(measurement) -> forces`` returning one force per
actuator of the scenario's model (``model.actuators``, in order; N): for the vertical model
the two secondary actuators (positive pushing the car body UP, acting between car body and
bogie j = front, rear). It is called at ``control.control_rate_hz`` and held between calls
(zero-order hold); forces are saturated at ``control.actuator_force_limit_N``. If the
callable has a ``reset(seed=...)`` method it is called first; a controller that declares
``models`` (a tuple of model names) is refused on any other model. The measurement
(``model.measurement()``) is a dict of floats and small arrays, user convention (SI,
positive up); for the vertical model:

=========================  =====  ===============================================
key                        shape  meaning
=========================  =====  ===============================================
``t``                      ()     time since the start, s
``x_lead``                 ()     leading wheel's distance from its start, m
``speed``                  ()     m/s
``carbody_acc``            (3,)   car-body acceleration: centre, above front bogie,
                                  above rear bogie, m/s^2
``bogie_acc``              (2,)   bogie-frame accelerations, m/s^2
``secondary_stroke``       (2,)   car body minus bogie displacement at each
                                  secondary suspension (extension positive), m
``secondary_stroke_rate``  (2,)   its rate, m/s
``carbody_vel``            (2,)   absolute car-body velocity above each bogie, m/s
                                  (privileged: a real vehicle must estimate it)
``bogie_vel``              (2,)   absolute bogie velocity, m/s (privileged)
``last_action``            (2,)   actuator forces applied over the last period, N
``channels``               (k,)   the model's whole recorded row (``model.channels``)
=========================  =====  ===============================================
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .arrays import controller_forces
from .config import ConfigError, ScenarioConfig, load_scenario, record_steps, whole_steps
from .excitation import read_profile_csv
from .physics import CoupledModel, make_model, model_class
from .runtime import compile_notice, single_blas_thread
from .streaming_indices import RIDE_HZ, StreamingIndices

__all__ = ["simulate", "SimulationResult", "SimulationDivergedError", "diagnose_divergence",
           "configure_excitation", "format_metrics_table", "result_arrays",
           "check_controller_model"]


# runs longer than this hold their rail profile as a window of PROFILE_WINDOW_M
LONG_RUN_M = 20_000.0
PROFILE_WINDOW_M = 2_000.0
# physics-rate rows gathered for the on-the-fly indices before they are reduced: long
# enough that the reductions' per-call costs fade (measured on the default run: 0.05 s of
# rows cost 23 % of its stepping time, 0.5 s 5 %), short enough to stay small (1.4 MB
# vertical, 3.7 MB spatial)
BUFFER_S = 0.5


class SimulationDivergedError(RuntimeError):
    """The state became non-finite (an unstable setting or an absurd input). ``diagnosis``:
    a dict of what :func:`diagnose_divergence` found (None where it could not replay)."""

    def __init__(self, message: str, diagnosis: dict | None = None):
        super().__init__(message)
        self.diagnosis = diagnosis


def _dof_label(model, i: int) -> str:
    names = getattr(model, "dof_names", None)
    return str(names[i]) if names is not None and i < len(names) else f"DOF {i}"


# per-run state arrays at most this large are what a replay snapshot copies (the dynamic
# state; a long run's rail profile, 4e6 values, stays: stepping reads it, never writes it)
SNAPSHOT_MAX_SIZE = 1 << 16


def replay_snapshot(model: CoupledModel, b: int = 0) -> dict:
    """Copies of run ``b``'s small state arrays (``STATE_ARRAYS`` up to
    ``SNAPSHOT_MAX_SIZE`` values, not ``profile_built``): what a step changes, for
    :func:`diagnose_divergence` (a few microseconds where ``get_state`` of a 120 s
    spatial run copies 80 MB)."""
    out = {}
    for k in model.STATE_ARRAYS:
        a = getattr(model, k)[b]
        if k != "profile_built" and np.size(a) <= SNAPSHOT_MAX_SIZE:
            out[k] = np.copy(a)
    return out


def diagnose_divergence(model: CoupledModel, snapshot: dict, n_steps: int, b: int = 0,
                        forces: np.ndarray | None = None, steps_per_force: int = 1) -> dict:
    """Replay run ``b`` from ``snapshot`` (:func:`replay_snapshot` or ``get_state``, at
    most ``n_steps`` steps before it went non-finite) one step at a time and say what went
    wrong first (issue 33). ``forces`` (k, n_actuators): the actuator forces the run was
    given, each held for ``steps_per_force`` steps (an env's control steps); None: the
    snapshot's held throughout. Every run of the model is stepped: a caller with other
    runs in the batch keeps their state (:class:`vtgym.envs.divergence.DivergenceWatch`).

    * ``t``: the first step with a non-finite state; ``nonfinite``: the DOFs non-finite
      there; ``wheels_off_table``: wheels whose contact force went non-finite (the contact
      kernels mark a wheel beyond its contact table, flange climbing or derailment, so);
    * ``grew``: the DOF whose mass-weighted motion about its mean grew most over the
      replay, with its growth rate (1/s) and frequency (Hz, from its zero crossings);
    * ``cause``: "contact" (a wheel left its table: physics, not the step), "step" (the
      growing motion oscillates near 1/(2 dt): Zhai's explicit step is unstable there,
      a smaller numerics.dt_s cures it), "physics" (a growing mode well below 1/(2 dt): a
      smaller step will not cure it) or "input" (non-finite at once, no growth).
    The model's run ``b`` is left at the replay's last (non-finite) state."""
    if not all(np.all(np.isfinite(snapshot[k])) for k in ("X", "V", "A")):
        # non-finite before the chunk: the reset's static start and pre-roll
        bad = np.flatnonzero(~np.isfinite(snapshot["X"]))
        return {"t": float(snapshot["t"]), "cause": "start",
                "nonfinite": [_dof_label(model, int(i)) for i in bad[:6]],
                "n_nonfinite": int(bad.size)}
    for k, v in snapshot.items():
        if k in model.STATE_ARRAYS and k != "profile_built":
            getattr(model, k)[b] = v
    dt = float(model.dt)
    m = np.sqrt(np.asarray(model.mass_of(b), float))
    L = model.channels
    P_cols = L.indices("wheel_rail_force") if "wheel_rail_force" in L else None
    hist = [model.X[b].copy()]
    rows = [model.last[b].copy()]
    k_bad = None
    for k in range(n_steps):
        if forces is not None:
            model.actuator_force[b] = forces[min(k // steps_per_force, len(forces) - 1)]
        model.step(1)
        if not np.all(np.isfinite(model.X[b])):
            k_bad = k
            break
        hist.append(model.X[b].copy())
        rows.append(model.last[b].copy())
    out = {"t": float(model.t[b]), "steps_replayed": len(hist)}
    if k_bad is None:
        out["cause"] = "unreproduced"
        return out
    bad = np.flatnonzero(~np.isfinite(model.X[b]))
    out["nonfinite"] = [_dof_label(model, int(i)) for i in bad[:6]]
    out["n_nonfinite"] = int(bad.size)
    rows.append(model.last[b].copy())
    wheels = []
    out["last_wheel_forces_kN"] = None
    if P_cols is not None:
        labels = wheel_labels(len(P_cols) // 2) if len(P_cols) % 2 == 0 else None
        # the first row with a wheel's force non-finite, and the row before it
        Ps = np.array([r[P_cols] for r in rows])
        first = next((j for j in range(len(Ps)) if not np.all(np.isfinite(Ps[j]))), None)
        if first is not None:
            for j in np.flatnonzero(~np.isfinite(Ps[first])):
                wheels.append(labels[j] if labels else f"wheel {j}")
            if first > 0:
                out["last_wheel_forces_kN"] = np.round(Ps[first - 1] / 1e3, 1).tolist()
    out["wheels_off_table"] = wheels
    H = np.array(hist)
    g = None
    if H.shape[0] >= 8:
        Hw = (H - H.mean(axis=0)) * m[None, :]
        q = max(3, H.shape[0] // 5)
        early = np.sqrt(np.mean(Hw[:q] ** 2, axis=0))
        late = np.sqrt(np.mean(Hw[-q:] ** 2, axis=0))
        ratio = late / np.maximum(early, 1e-300)
        ratio[late < 1e-9 * max(late.max(), 1e-300)] = 0.0
        i = int(np.argmax(ratio))
        span = (H.shape[0] - q) * dt
        rate = float(np.log(max(ratio[i], 1e-300)) / span) if ratio[i] > 0 else 0.0
        half = H[H.shape[0] // 2:, i]
        seg = np.diff(half)  # the motion's steps: their sign alternates at 1/(2 dt)
        seg = seg - seg.mean()
        crossings = int(np.sum(np.signbit(seg[1:]) != np.signbit(seg[:-1])))
        freq = crossings / (2.0 * max(seg.size - 1, 1) * dt)
        g = {"dof": _dof_label(model, i), "growth_1_per_s": rate, "frequency_hz": freq,
             "ratio": float(ratio[i])}
    out["grew"] = g
    if g is not None and g["ratio"] > 10.0 and g["frequency_hz"] > 0.3 / dt:
        out["cause"] = "step"
    elif wheels:
        out["cause"] = "contact"
    elif g is not None and g["ratio"] > 10.0:
        out["cause"] = "physics"
    else:
        out["cause"] = "input"
    return out


def divergence_message(model: CoupledModel, info: dict | None, t: float) -> str:
    """The SimulationDivergedError's text from :func:`diagnose_divergence`'s dict."""
    limit = model.stability["dt_limit_s"] if getattr(model, "stability", None) else None
    lim = f"{limit:.4g} s" if limit is not None else "not checked: check_stability=False"
    dt = float(model.dt)
    if info is None or info.get("cause") == "unreproduced":
        return (f"state became non-finite at t = {t:.5f} s (not reproduced step by step); "
                f"check numerics.dt_s = {dt:g} s (limit at the static position {lim}) and the "
                f"excitation")
    if info.get("cause") == "start":
        return (f"state non-finite from the start (the reset's static start and pre-roll of "
                f"numerics.preroll_s), first in {', '.join(info['nonfinite'])}: numerics.dt_s "
                f"= {dt:g} s is likely beyond the step's limit (at the static position "
                f"{lim}), or a parameter is absurd")
    head = f"state became non-finite at t = {info['t']:.5f} s"
    first = ", ".join(info.get("nonfinite", []))
    if info.get("n_nonfinite", 0) > 6:
        first += f" (+{info['n_nonfinite'] - 6} more)"
    g = info.get("grew")
    grew = ""
    if g:
        grew = (f"; the largest growth before it: {g['dof']} (x{g['ratio']:.3g}, "
                f"{g['growth_1_per_s']:.3g} 1/s, oscillating at {g['frequency_hz']:.4g} Hz)")
    cause = info["cause"]
    if cause == "contact":
        why = (f"wheel(s) {', '.join(info['wheels_off_table'])} left the contact table "
               f"(beyond its lateral range: flange climbing or derailment; wheel loads just "
               f"before, kN: {info['last_wheel_forces_kN']}): the physics of the run, not "
               f"the step")
    elif cause == "step":
        why = (f"it oscillates near 1/(2 dt) = {0.5 / dt:.4g} Hz: Zhai's explicit step is "
               f"unstable there: reduce numerics.dt_s = {dt:g} s (limit at the static "
               f"position {lim}; the contact state reached may need less)")
        if info.get("wheels_off_table"):
            why += (f"; wheel(s) {', '.join(info['wheels_off_table'])} then left the contact "
                    f"table")
    elif cause == "physics":
        why = (f"the growing mode lies well below 1/(2 dt) = {0.5 / dt:.4g} Hz: a physical "
               f"(or modelling) instability of the state reached, which a smaller "
               f"numerics.dt_s will not cure")
    else:
        why = ("non-finite without a growing motion before it: a non-finite or absurd input "
               "(excitation, controller, parameters)")
    return f"{head}, first in {first}{grew}; {why}"


def result_arrays(model: CoupledModel, rows: np.ndarray) -> dict:
    """The saved channels of a model's recorded rows ``(n, size)``: ``{name: (n, *shape)}``,
    views into ``rows`` (no second copy of a long run's record)."""
    return {ch.name: model.channels.extract(rows, ch.name) for ch in model.channels
            if ch.saved}


def check_controller_model(controller, model_name: str) -> None:
    """Refuse a controller that declares ``models`` on another model, naming both."""
    inner = getattr(controller, "controller", None)  # e.g. behind an actuator model
    for c in (controller, inner):
        models = getattr(c, "models", None)
        if models is not None and model_name not in models:
            raise ConfigError(f"controller {getattr(c, 'name', type(c).__name__)!r} supports "
                              f"the model(s) {', '.join(models)}, not model = {model_name!r}")


@dataclass
class SimulationResult:
    """Signals of one run (SI units; accelerations/displacements up +, forces compression +).

    Arrays are ``(n,)`` or ``(n, *shape)`` over the recorded samples; ``metadata`` holds the
    resolved scenario and run information, ``metadata["channels"]`` each array's unit and
    meaning (the model's channel layout).
    """

    arrays: dict
    static_wheel_force: np.ndarray
    metadata: dict = field(default_factory=dict)
    # a run recorded below the physics rate: what its indices are computed from
    # (vtgym.streaming_indices: ride_* at 1 kHz, peak_* the samples at the force extremes)
    indices: dict | None = None
    # the wheel-rail forces at every physics step beside a record below it (the option
    # record_forces_at_physics_rate): "t" and the force channels
    physics_rate: dict | None = None

    @property
    def model_name(self) -> str:
        """The coupled model that ran (``metadata["model"]["model"]``; a result built by
        hand without it: inferred from its arrays' shapes)."""
        described = self.metadata.get("model")
        if isinstance(described, dict) and isinstance(described.get("model"), str):
            return described["model"]
        return "spatial" if is_spatial_arrays(self.arrays) else "vertical"

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def actuator_power(self) -> np.ndarray:
        """Mechanical power the actuators deliver (n, n_actuators), W: force times the
        stroke rate it acts along. Spatial model: the lateral actuators' exactly (lateral
        stroke rate per bogie); the vertical ones' with the bogie's mean vertical stroke rate
        (the per-side rate, which adds the car body's roll against the bogie, is not
        recorded)."""
        a = self.arrays
        if "secondary_lateral_stroke_rate" not in a:
            return a["actuator_force"] * a["secondary_stroke_rate"]
        lat, vert = a["secondary_lateral_stroke_rate"], a["secondary_stroke_rate"]
        rate = np.stack([lat[:, 0], lat[:, 1], vert[:, 0], vert[:, 0], vert[:, 1],
                         vert[:, 1]], axis=1)
        return a["actuator_force"] * rate

    def summary(self) -> dict:
        a = self.arrays
        # the physics-rate extremes where the record is decimated (they hold max and min)
        P = a["wheel_rail_force"] if self.indices is None else self.indices[
            "peak_wheel_rail_force"]
        P0 = self.static_wheel_force
        acc = a["carbody_acc"]
        out = {
            "duration_s": float(a["t"][-1]) if len(a["t"]) else 0.0,
            "distance_m": float(a["x_lead"][-1]) if len(a["t"]) else 0.0,
            "carbody_acc_max_abs_m_s2": float(np.max(np.abs(acc))) if acc.size else 0.0,
            "carbody_acc_rms_m_s2": float(np.sqrt(np.mean(acc**2))) if acc.size else 0.0,
            "carbody_acc_ends_max_abs_m_s2": float(max(
                np.max(np.abs(a["carbody_acc_front"])), np.max(np.abs(a["carbody_acc_rear"])))
            ) if acc.size else 0.0,
            "wheel_rail_force_max_N": float(P.max()) if P.size else 0.0,
            "wheel_rail_force_min_N": float(P.min()) if P.size else 0.0,
            "static_wheel_force_N": float(np.mean(P0)),
            "wheel_unloading_max": float(np.max(1 - P.min(axis=0) / P0)) if P.size else 0.0,
            "secondary_stroke_max_abs_m": float(np.max(np.abs(a["secondary_stroke"])))
            if P.size else 0.0,
        }
        if self.model_name == "spatial":
            if self.indices is not None:
                i = self.indices
                a = dict(a, wheel_rail_force=P,
                         lateral_wheel_rail_force=i["peak_lateral_wheel_rail_force"],
                         axle_lateral_force=i["peak_axle_lateral_force"])
            out.update(_spatial_summary(a, P0))
        out.update({k: self.metadata[k] for k in ("wall_time_s", "real_time_factor")
                    if k in self.metadata})
        return out

    def wheel_lift(self):
        """The run's first loss of wheel-rail contact (:class:`vtgym.metrics.WheelLift`:
        time, wheel, every wheel that lifted), or None when every wheel stayed on its rail;
        found at the physics rate where the record is decimated (the kept force samples
        hold each wheel's first zero of every chunk)."""
        from .metrics import wheel_lift

        if self.indices is not None:
            return wheel_lift(self.indices["peak_t"], self.indices["peak_wheel_rail_force"])
        return wheel_lift(self.arrays["t"], self.arrays["wheel_rail_force"])

    def metrics(self, skip_s: float = 0.0) -> dict:
        """Ride and safety indices with limits (``{name: vtgym.metrics.Metric}``). A wheel
        off the rail gives the contact-force safety indices the verdict ``wheel off rail``
        (and Q/P no value: ``Metric.value`` None, ``Metric.undefined`` says why)."""
        from .metrics import evaluate_run

        a = self.arrays
        force_t = None
        if self.indices is not None:  # recorded below the physics rate: the on-the-fly data
            i = self.indices
            a = {k[len("ride_"):]: v for k, v in i.items() if k.startswith("ride_")}
            a.update({k[len("peak_"):]: v for k, v in i.items()
                      if k.startswith("peak_") and k != "peak_t"})
            force_t = i["peak_t"]
        ends = np.column_stack([a["carbody_acc_front"], a["carbody_acc_rear"]])
        if self.model_name == "spatial":
            from .metrics import evaluate_spatial_run

            return evaluate_spatial_run(
                a["t"], a["carbody_acc"], a["carbody_lateral_acc"], a["wheel_rail_force"],
                a["lateral_wheel_rail_force"], self.static_wheel_force, a["x_lead"],
                skip_s=skip_s, carbody_acc_ends=ends, speed_kmh=self.metadata.get("speed_kmh"),
                bogie_lateral_acc=a.get("bogie_lateral_acc"), force_t=force_t)
        return evaluate_run(a["t"], a["carbody_acc"], a["wheel_rail_force"],
                            self.static_wheel_force, a["x_lead"], skip_s=skip_s,
                            carbody_acc_ends=ends, speed_kmh=self.metadata.get("speed_kmh"),
                            force_t=force_t)

    def format_metrics(self, skip_s: float = 0.0) -> str:
        return format_metrics_table(self.metrics(skip_s))

    def format_summary(self) -> str:
        s = self.summary()
        lines = [
            f"scenario            {self.metadata.get('scenario', {}).get('name', '?')}: "
            f"{self.metadata.get('vehicle', '?')} on {self.metadata.get('track', '?')}, "
            f"{self.metadata.get('speed_kmh', 0):.0f} km/h",
            f"simulated           {s['duration_s']:.3f} s, {s['distance_m']:.1f} m",
            f"car-body acc        max |a| {s['carbody_acc_max_abs_m_s2']:.4f} m/s^2, "
            f"RMS {s['carbody_acc_rms_m_s2']:.4f} m/s^2 (centre); ends max "
            f"{s['carbody_acc_ends_max_abs_m_s2']:.4f} m/s^2",
            f"wheel-rail force    max {s['wheel_rail_force_max_N'] / 1e3:.2f} kN, min "
            f"{s['wheel_rail_force_min_N'] / 1e3:.2f} kN (static "
            f"{s['static_wheel_force_N'] / 1e3:.2f} kN; max unloading "
            f"{100 * s['wheel_unloading_max']:.1f} %)",
            f"secondary stroke    max |s| {1e3 * s['secondary_stroke_max_abs_m']:.2f} mm",
        ]
        lift = self.wheel_lift()
        if lift is not None:  # after the force line: the zero minimum it explains
            lines.insert(4, f"verdict             {lift.describe()}")
        if "derailment_coefficient_max" in s:
            lines[-1] += (f"; lateral max |s| "
                          f"{1e3 * s['secondary_lateral_stroke_max_abs_m']:.2f} mm")
            qp = s["derailment_coefficient_max"]
            qp_text = f"{qp:.3f}" if qp is not None else "undefined (a wheel off the rail)"
            lines[3:3] = [
                f"car-body lat. acc   max |a| {s['carbody_lateral_acc_max_abs_m_s2']:.4f} m/s^2,"
                f" RMS {s['carbody_lateral_acc_rms_m_s2']:.4f} m/s^2 (centre); ends max "
                f"{s['carbody_lateral_acc_ends_max_abs_m_s2']:.4f} m/s^2"]
            lines += [
                f"lateral forces      max |Q| {s['lateral_wheel_rail_force_max_abs_N'] / 1e3:.2f}"
                f" kN, Q/P max {qp_text} (limit 0.8); wheelset "
                f"|H| max {s['wheelset_lateral_force_max_abs_N'] / 1e3:.2f} kN (limit "
                f"{s['wheelset_lateral_force_limit_N'] / 1e3:.1f} kN)",
                f"wheelset lateral    max |y| {1e3 * s['wheelset_lateral_disp_max_abs_m']:.2f} mm",
            ]
        if "wall_time_s" in s:
            lines.append(f"wall time           {s['wall_time_s']:.2f} s "
                         f"(real-time factor {s['real_time_factor']:.1f}x)")
        return "\n".join(lines)

    def __str__(self) -> str:  # pragma: no cover - convenience
        return self.format_summary()

    # -------------------------------------------------------------- persistence
    def save(self, path) -> Path:
        """Save to ``.npz`` (the arrays, ``static_wheel_force`` and a ``metadata`` JSON)."""
        path = Path(path)
        extra = {f"indices__{k}": v for k, v in (self.indices or {}).items()}
        extra.update({f"physics_rate__{k}": v for k, v in (self.physics_rate or {}).items()})
        np.savez_compressed(path, **self.arrays, **extra,
                            static_wheel_force=self.static_wheel_force,
                            metadata=np.array(json.dumps(self.metadata, default=float)))
        return path

    @classmethod
    def load(cls, path) -> SimulationResult:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files if k not in ("metadata",
                                                                  "static_wheel_force")
                      and not k.startswith(("indices__", "physics_rate__"))}
            indices = {k[len("indices__"):]: data[k] for k in data.files
                       if k.startswith("indices__")}
            full = {k[len("physics_rate__"):]: data[k] for k in data.files
                    if k.startswith("physics_rate__")}
            return cls(arrays=arrays, static_wheel_force=data["static_wheel_force"],
                       metadata=json.loads(str(data["metadata"])), indices=indices or None,
                       physics_rate=full or None)

    def plot(self, path=None, show: bool = False):
        """Car-body acceleration, wheel-rail forces, rail deflection and strokes vs time."""
        import matplotlib
        if path is not None and not show:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        a = self.arrays
        t = a["t"]
        if self.model_name == "spatial":
            return _finish_figure(plt, _plot_spatial(plt, a, self.static_wheel_force,
                                                     self.metadata, self.physics_rate),
                                  path, show)
        fig, ax = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
        ax[0].plot(t, a["carbody_acc"], label="centre", lw=0.8)
        ax[0].plot(t, a["carbody_acc_front"], label="above front bogie", lw=0.6)
        ax[0].plot(t, a["carbody_acc_rear"], label="above rear bogie", lw=0.6)
        ax[0].set_ylabel("car-body acc. [m/s²]")
        # the forces at the physics rate where the run kept them so
        full = self.physics_rate
        tf, P = (t, a["wheel_rail_force"]) if full is None else (full["t"],
                                                                   full["wheel_rail_force"])
        for i in range(4):
            ax[1].plot(tf, P[:, i] / 1e3, lw=0.6, label=f"wheel {i + 1}")
        ax[1].axhline(np.mean(self.static_wheel_force) / 1e3, color="k", ls=":", lw=0.8)
        ax[1].set_ylabel("wheel–rail force [kN]")
        ax[2].plot(t, a["rail_disp"][:, 0] * 1e3, lw=0.7, label="under wheel 1")
        ax[2].plot(t, a["rail_disp"][:, 3] * 1e3, lw=0.7, label="under wheel 4")
        ax[2].set_ylabel("rail displacement [mm]")
        ax[3].plot(t, a["secondary_stroke"][:, 0] * 1e3, lw=0.7, label="front")
        ax[3].plot(t, a["secondary_stroke"][:, 1] * 1e3, lw=0.7, label="rear")
        ax[3].set_ylabel("secondary stroke [mm]")
        ax[3].set_xlabel("time [s]")
        for x in ax:
            x.grid(alpha=0.3)
            x.legend(loc="upper right", fontsize=7)
        md = self.metadata
        fig.suptitle(f"{md.get('vehicle', '')} on {md.get('track', '')} at "
                     f"{md.get('speed_kmh', 0):.0f} km/h")
        fig.tight_layout()
        return _finish_figure(plt, fig, path, show)


def is_spatial_arrays(arrays: dict) -> bool:
    """Whether a run's arrays are a spatial model's: per-wheel (n, n_wheelsets, 2) vertical
    and lateral wheel-rail forces."""
    P = arrays.get("wheel_rail_force")
    return ("lateral_wheel_rail_force" in arrays and "carbody_lateral_acc" in arrays
            and P is not None and P.ndim == 3 and P.shape[-1] == 2)


def wheel_labels(n_wheelsets: int = 4) -> list[str]:
    """``["1L", "1R", "2L", ...]``: wheelset number (1 leads) and side, in the order of a
    spatial run's (n, n_wheelsets, 2) arrays flattened to (n, 2 n_wheelsets)."""
    return [f"{i + 1}{side}" for i in range(n_wheelsets) for side in "LR"]


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _spatial_summary(a: dict, P0) -> dict:
    """The lateral part of a spatial run's summary (see ``SimulationResult.summary``)."""
    from .metrics import derailment_coefficient, outward_lateral_forces

    lat = a["carbody_lateral_acc"]
    Q = a["lateral_wheel_rail_force"]
    P = a["wheel_rail_force"]
    n = len(a["t"])
    axle_load = 2.0 * float(np.mean(P0))
    out = {
        "carbody_lateral_acc_max_abs_m_s2": float(np.max(np.abs(lat[:, 0]))) if n else 0.0,
        "carbody_lateral_acc_rms_m_s2": float(np.sqrt(np.mean(lat[:, 0] ** 2))) if n else 0.0,
        "carbody_lateral_acc_ends_max_abs_m_s2": float(np.max(np.abs(lat[:, 1:])))
        if n else 0.0,
        "lateral_wheel_rail_force_max_abs_N": float(np.max(np.abs(Q))) if n else 0.0,
        # |Q| / P of each wheel, as the Q/P index of ``metrics()``: None (no value) where a
        # wheel left the rail (P = 0)
        "derailment_coefficient_max": _finite_or_none(derailment_coefficient(
            np.abs(Q).reshape(len(Q), -1), P.reshape(len(P), -1)).max()) if n else 0.0,
        "wheelset_lateral_force_max_abs_N": float(np.max(np.abs(a["axle_lateral_force"])))
        if n else 0.0,
        "static_axle_load_N": axle_load,
        "wheelset_lateral_force_limit_N": 10e3 + axle_load / 3.0,  # Prud'homme, kN form
        "wheelset_lateral_disp_max_abs_m": float(np.max(np.abs(a["wheelset_lateral_disp"])))
        if n else 0.0,
        "secondary_lateral_stroke_max_abs_m": float(np.max(np.abs(
            a["secondary_lateral_stroke"]))) if n else 0.0,
    }
    if n and "axle_lateral_force" not in a:  # pragma: no cover - older files
        ql, qr = outward_lateral_forces(Q)
        out["wheelset_lateral_force_max_abs_N"] = float(np.max(np.abs(ql - qr)))
    return out


def _plot_spatial(plt, a: dict, P0, md: dict, full: dict | None = None):
    """Time traces of a spatial run: car-body vertical and lateral accelerations, vertical
    and lateral wheel-rail forces, Q/P and wheelset lateral force, wheelset lateral
    displacements, secondary strokes."""
    t = a["t"]
    labels = wheel_labels(a["wheel_rail_force"].shape[1])
    fig, ax = plt.subplots(4, 2, figsize=(14, 11), sharex=True)
    ax = ax.T.ravel()
    for key, lab, lw in (("carbody_acc", "centre", 0.8), ("carbody_acc_front",
                         "above front bogie", 0.6), ("carbody_acc_rear", "above rear bogie",
                                                     0.6)):
        ax[0].plot(t, a[key], lw=lw, label=lab)
    ax[0].set_ylabel("car-body vertical acc. [m/s²]")
    for j, lab in enumerate(("centre", "above front bogie", "above rear bogie")):
        ax[1].plot(t, a["carbody_lateral_acc"][:, j], lw=0.8 if j == 0 else 0.6, label=lab)
    ax[1].set_ylabel("car-body lateral acc. [m/s²]")
    # the forces at the physics rate where the run kept them so (record_forces_at_physics_rate)
    tf, forces = (t, a) if full is None else (full["t"], full)
    P = forces["wheel_rail_force"].reshape(len(tf), -1) / 1e3
    Q = forces["lateral_wheel_rail_force"].reshape(len(tf), -1) / 1e3
    for k, lab in enumerate(labels):
        ax[2].plot(tf, P[:, k], lw=0.5, label=lab)
        ax[3].plot(tf, Q[:, k], lw=0.5, label=lab)
    ax[2].axhline(np.mean(P0) / 1e3, color="k", ls=":", lw=0.8)
    ax[2].set_ylabel("vertical wheel–rail force [kN]")
    ax[3].set_ylabel("lateral wheel–rail force [kN]\n(towards the right rail +)")
    with np.errstate(divide="ignore", invalid="ignore"):
        qp = np.where(P > 0, np.abs(Q) / P, np.nan)
    for k, lab in enumerate(labels):
        ax[4].plot(tf, qp[:, k], lw=0.5, label=lab)
    ax[4].axhline(0.8, color="r", ls="--", lw=0.8, label="limit 0.8")
    ax[4].set_ylabel("derailment coefficient |Q|/P")
    H = a["axle_lateral_force"] / 1e3
    h_lim = 10.0 + 2.0 * float(np.mean(P0)) / 3e3
    for i in range(H.shape[1]):
        ax[5].plot(t, H[:, i], lw=0.6, label=f"wheelset {i + 1}")
    for sgn in (-1, 1):
        ax[5].axhline(sgn * h_lim, color="r", ls="--", lw=0.8,
                      label=f"Prud'homme ±{h_lim:.1f} kN" if sgn > 0 else None)
    ax[5].set_ylabel("wheelset lateral force H [kN]")
    for i in range(a["wheelset_lateral_disp"].shape[1]):
        ax[6].plot(t, a["wheelset_lateral_disp"][:, i] * 1e3, lw=0.6, label=f"wheelset {i + 1}")
    ax[6].set_ylabel("wheelset lateral disp. [mm]")
    for j, lab in enumerate(("front", "rear")):
        ax[7].plot(t, a["secondary_stroke"][:, j] * 1e3, lw=0.7, label=f"vertical {lab}")
        ax[7].plot(t, a["secondary_lateral_stroke"][:, j] * 1e3, lw=0.7, ls="--",
                   label=f"lateral {lab}")
    ax[7].set_ylabel("secondary stroke [mm]")
    for x in (ax[3], ax[7]):
        x.set_xlabel("time [s]")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend(loc="upper right", fontsize=6, ncol=2)
    fig.suptitle(f"{md.get('vehicle', '')} on {md.get('track', '')} at "
                 f"{md.get('speed_kmh', 0):.0f} km/h (spatial model)")
    fig.tight_layout()
    return fig


def _finish_figure(plt, fig, path, show):
    """Save (if ``path``), show or close, and return the figure."""
    if path is not None:
        fig.savefig(path, dpi=110)
    if show:
        plt.show()
    else:
        plt.close(fig)
    return fig


def format_metrics_table(metrics: dict) -> str:
    """A plain-text table of indices: value, limit, utilisation, verdict (pass, FAIL, or
    ``wheel off rail`` on the contact-force safety indices of a run in which a wheel left
    the rail, with the lift and the indices left without a value said below the table)."""
    lines = [f"{'index':28s} {'value':>12s} {'limit':>10s} {'use':>6s}  verdict"]
    off_rail, undefined = "", []
    for m in metrics.values():
        scale, unit = (1e-3, "kN") if m.unit == "N" else (1.0, m.unit)
        if m.value is None:
            val = "undefined"
            undefined.append(f"{m.name} undefined: {m.undefined or 'no value'}")
        else:
            val = f"{m.value * scale:.4g} {unit}" if unit != "-" else f"{m.value:.4g}"
        off_rail = off_rail or m.wheel_off_rail
        if m.limit is None and not m.wheel_off_rail:
            lines.append(f"{m.name:28s} {val:>12s}")
            continue
        lim = "" if m.limit is None else f"{m.limit * scale:.4g}"
        use = "" if m.utilisation is None else f"{100 * m.utilisation:5.0f}%"
        lines.append(f"{m.name:28s} {val:>12s} {lim:>10s} {use:>6s}  {m.verdict}")
    if off_rail:
        lines.append(f"verdict: {off_rail}")
        lines.append("  (the limits of the wheel-rail force indices presume every wheel on its "
                     "rail)")
    lines += [f"{u}" for u in undefined]
    return "\n".join(lines)


def configure_excitation(model: CoupledModel, cfg: ScenarioConfig, seed, profile=None,
                         random: bool = True, env=None) -> None:
    """Load a scenario's excitation into a model (``model.set_excitation``): rail profile
    (random from ``seed``, measured, defects), wheel flats and support defects. ``env``:
    one run of a batch."""
    model.set_excitation(cfg, seed, profile=profile, random=random, env=env)


def _resolve_scenario(scenario, overrides) -> ScenarioConfig:
    if isinstance(scenario, ScenarioConfig):
        return scenario.replace(**overrides) if overrides else scenario
    return load_scenario(scenario, overrides=overrides)


def record_decimation(record_hz, dt: float) -> int:
    """Physics steps per recorded sample for a recording rate ``record_hz`` asked for (the
    ``record_hz`` argument; ``"physics"``: every step): the scenario config's rule for
    ``numerics.record_hz`` (:func:`vtgym.config.record_steps`), whatever the route."""
    if record_hz == "physics":
        return 1
    if isinstance(record_hz, str):
        try:
            record_hz = float(record_hz)
        except ValueError:
            raise ConfigError(f"record_hz = {record_hz!r} must be a number (Hz) or 'physics' "
                              f"(every physics step)", parameter="record_hz") from None
    return record_steps(record_hz, dt, name="record_hz")


def preset_decimation(record_hz: float | None, dt: float) -> int:
    """Physics steps per recorded sample for a scenario's ``numerics.record_hz``: every n-th
    step, n the largest that keeps the rate at or above it (exactly it where it divides
    1/dt; ``None``: every step), so any time step works with the presets' 2 kHz."""
    if record_hz is None:
        return 1
    return max(1, int(math.floor(1.0 / (dt * record_hz) + 1e-9)))


@single_blas_thread
def simulate(scenario="default", duration: float | None = None, controller=None, seed: int = 0,
             *, overrides: dict | None = None, irregularity_file=None, profile=None,
             speed_kmh: float | None = None, progress: bool = False,
             model: CoupledModel | None = None,
             record_hz: float | str | None = None,
             record_forces_at_physics_rate: bool | None = None) -> SimulationResult:
    """Run one scenario and return its signals.

    Parameters
    ----------
    scenario : str | path | dict | ScenarioConfig
        A preset name (``"default"``), a YAML file, a mapping or a config object.
    duration : float, optional
        Simulated time in s (default: the scenario's ``duration_s``).
    controller : callable, optional
        ``controller(measurement) -> forces`` in N, one per actuator; see the module doc.
    seed : int
        Seeds the random irregularity (``numpy.random.SeedSequence(seed)``) and the
        controller (``controller.reset(seed=...)``).
    overrides : dict, optional
        Dotted-key overrides, e.g. ``{"track": "slab", "numerics.dt_s": 5e-5}``.
    irregularity_file : path, optional
        CSV ``distance_m,elevation_mm`` (positive up) replacing the scenario's random and
        measured profiles (its local defects still apply).
    profile : (distance_m, elevation_m) arrays, optional
        A profile given directly (positive up, metres), replacing them likewise.
    speed_kmh : float, optional
        Overrides the scenario's speed.
    progress : bool
        Print progress to stderr.
    record_hz : float or "physics", optional
        Recording rate of the channels; must divide the physics rate 1/dt (``"physics"``:
        every physics step). Default: the scenario's ``numerics.record_hz``, 2 kHz in the
        presets but for ``dipped_joint`` (every n-th step, n the largest that keeps the rate
        at or above it). Memory falls with it (an hour at 200 Hz fits in
        1 GB). Below the physics rate the indices (``metrics()``, the force extremes of
        ``summary()``) are computed on the fly (:mod:`vtgym.streaming_indices`): the force
        indices exactly at the physics rate, the ride indices from the accelerations
        anti-aliased to 1 kHz (within 0.1 %; the 2 m statistics, whose band-pass has end
        transients, within 1 %), so they lose nothing; the record itself keeps every n-th
        sample as it is (no filter), so its plots miss what lies above record_hz / 2 (a
        joint's P1 impact at 2 kHz; P2 and sleeper passing need >= 1 kHz; car-body ride
        content lies below 100 Hz).
    record_forces_at_physics_rate : bool, optional
        Below the physics rate, keep the wheel-rail forces (and the spatial model's lateral
        ones) at every physics step as well, in ``result.physics_rate`` (``t`` and the force
        channels; default: the scenario's ``numerics.record_forces_at_physics_rate``).
        Memory: 5 (vertical: t, 4 wheels) or 17 (spatial: t, 8 vertical, 8 lateral)
        columns of 8 bytes per physics step, 1.4 / 4.9 GB an hour at 1e-4 s.
    """
    overrides = dict(overrides or {})
    if duration is not None:
        overrides["duration_s"] = duration
    if speed_kmh is not None:
        overrides["speed_kmh"] = speed_kmh
    cfg = _resolve_scenario(scenario, overrides)
    plan = _RunPlan.of(cfg, record_hz, record_forces_at_physics_rate, controller)
    if model is None:
        model = _build_model(cfg)
    if profile is None and irregularity_file is not None:
        profile = read_profile_csv(irregularity_file)
    model.set_excitation(cfg, seed, profile, random=irregularity_file is None and profile is None)
    if controller is not None and hasattr(controller, "reset"):
        controller.reset(seed=seed)
    static_P = model.static_wheel_forces()
    model.reset()
    recorder = _Recorder(model, plan)
    wall = _run(model, controller, cfg, plan, recorder, progress)
    return recorder.result(model, static_P, _metadata(cfg, model, plan, seed, controller,
                                                      irregularity_file, wall,
                                                      recorder.stream is not None))


@dataclass(frozen=True)
class _RunPlan:
    """A run's step counts: physics steps in all, per control period and per recorded
    sample (the decimation), the chunk each kernel call advances, and whether the forces
    are kept at the physics rate beside a decimated record."""

    dt: float
    duration: float
    n_total: int
    n_ctrl: int
    dec: int
    chunk: int
    forces_full: bool

    @classmethod
    def of(cls, cfg, record_hz, record_forces_at_physics_rate, controller) -> _RunPlan:
        dt = cfg.numerics.dt_s
        dec = (record_decimation(record_hz, dt) if record_hz is not None
               else preset_decimation(cfg.numerics.record_hz, dt))
        forces_full = (cfg.numerics.record_forces_at_physics_rate
                       if record_forces_at_physics_rate is None
                       else bool(record_forces_at_physics_rate))
        ctl = cfg.control
        n_ctrl = whole_steps(1.0 / ctl.control_rate_hz, dt)
        if n_ctrl is None:
            raise ConfigError(
                f"control.control_rate_hz = {ctl.control_rate_hz:g} Hz must divide the physics "
                f"rate 1/dt = {1 / dt:g} Hz into a whole number of steps (e.g. "
                f"{1 / (dt * 50):g} Hz)")
        if controller is not None:
            check_controller_model(controller, cfg.model)
        # without a controller, run in chunks only to report progress and check divergence
        chunk = n_ctrl if controller is not None else max(dec, (int(0.05 / dt) // dec) * dec)
        return cls(dt, cfg.duration_s, int(round(cfg.duration_s / dt)), n_ctrl, dec, chunk,
                   forces_full)


def _build_model(cfg) -> CoupledModel:
    """The scenario's model for one run (its kernels' compile time announced)."""
    cls = model_class(cfg.model)
    compile_notice(f"{cfg.model} model", *cls.KERNELS)
    # a long run holds its rail profile as a moving window (constant memory)
    duration = cfg.duration_s
    window = (getattr(cls, "supports_profile_window", False)
              and cfg.speed_m_per_s * duration > LONG_RUN_M)
    return make_model(cfg, n_envs=1, distance_m=cfg.speed_m_per_s * duration,
                      **({"profile_window_m": PROFILE_WINDOW_M} if window else {}))


class _Recorder:
    """Where a run's physics steps go: straight into the record at its decimation, or,
    below the physics rate, through a buffer of physics-rate rows from which the indices
    are computed on the fly (:mod:`vtgym.streaming_indices`), the record decimated and the
    wheel-rail forces optionally kept at every step."""

    def __init__(self, model, plan: _RunPlan):
        self.plan = plan
        dec, chunk, n_total = plan.dec, plan.chunk, plan.n_total
        self.rec = np.zeros((1, n_total // dec, model.channels.size))
        # below the physics rate, the indices are computed on the fly from physics-rate rows
        # gathered over about BUFFER_S, then decimated into the record
        self.stream = StreamingIndices(model.channels, plan.dt, n_total) if dec > 1 else None
        # the buffer: whole chunks and whole samples of the record (flushed when full)
        unit = math.lcm(chunk, dec)
        self.buf = (np.zeros((1, unit * max(1, int(round(BUFFER_S / plan.dt)) // unit),
                              model.channels.size)) if self.stream is not None else None)
        # the buffer's rows need the track's channels (a modal sum per wheel) only where the
        # record keeps them, every dec-th: where each chunk starts on such a row (chunks of
        # whole samples), the kernel computes them there alone
        self.track_every = dec if chunk % dec == 0 else 1
        self.n_buf = self.n_kept = self.n_full = 0
        # the wheel-rail forces at every physics step beside a record below it (an option)
        self.full_names = ([n for n in ("wheel_rail_force", "lateral_wheel_rail_force")
                            if n in model.channels]
                           if self.stream is not None and plan.forces_full else [])
        self.full_cols = (np.concatenate([[model.channels.offset("t")]]
                                         + [model.channels.indices(n) for n in self.full_names])
                          if self.full_names else None)
        self.full = np.zeros((n_total, len(self.full_cols))) if self.full_names else None

    def step(self, model, done: int, n: int) -> None:
        """Advance the model n physics steps from step ``done``, recording them."""
        dec = self.plan.dec
        if self.stream is not None:
            model.step(n, 1, self.buf[:, self.n_buf:self.n_buf + n],
                       track_every=self.track_every)
            self.n_buf += n
            if (self.n_buf + self.plan.chunk > self.buf.shape[1]
                    or done + n == self.plan.n_total):
                self._flush()
        else:
            start = done // dec
            model.step(n, dec, self.rec[:, start:start + (done + n) // dec - start])

    def _flush(self) -> None:
        rows = self.buf[0, :self.n_buf]
        self.stream.add(rows)
        if self.full is not None:
            self.full[self.n_full:self.n_full + self.n_buf] = rows[:, self.full_cols]
            self.n_full += self.n_buf
        kept = rows[self.plan.dec - 1::self.plan.dec]  # the kernel's own decimation: steps
        self.rec[0, self.n_kept:self.n_kept + len(kept)] = kept  # n with (n+1) % dec == 0
        self.n_kept += len(kept)
        self.n_buf = 0

    def result(self, model, static_P, metadata) -> SimulationResult:
        physics_rate = None
        if self.full is not None:
            physics_rate, col = {"t": self.full[:, 0]}, 1
            for name in self.full_names:
                shape = model.channels[name].shape
                k = int(np.prod(shape))
                physics_rate[name] = self.full[:, col:col + k].reshape(
                    (self.plan.n_total,) + shape)
                col += k
        return SimulationResult(arrays=result_arrays(model, self.rec[0]),
                                static_wheel_force=static_P, metadata=metadata,
                                indices=None if self.stream is None else self.stream.arrays(),
                                physics_rate=physics_rate)


def _run(model, controller, cfg, plan: _RunPlan, recorder: _Recorder, progress: bool) -> float:
    """The run: per chunk, the controller's forces (one call per control period), the
    physics steps, a divergence check (replayed for its diagnosis) and the profile window's
    advance. Returns the wall time (s)."""
    limit = cfg.control.actuator_force_limit_N
    n_total = plan.n_total
    wall0 = time.perf_counter()
    done = 0
    next_report = 0.1
    while done < n_total:
        n = min(plan.chunk, n_total - done)
        snapshot = replay_snapshot(model)  # to replay a divergence (diagnose_divergence)
        if controller is not None:
            u = controller_forces(controller, controller(model.measurement(0)),
                                  model.actuator_names, model.t[0])
            model.actuator_force[0] = np.clip(u, -limit, limit)
        recorder.step(model, done, n)
        done += n
        if not np.all(np.isfinite(model.X[0])):  # before the window moves: the replay's
            t_bad = float(model.t[0])  # profile is the chunk's
            try:
                info = diagnose_divergence(model, snapshot, n)
            except Exception:  # the replay is a diagnosis only: never mask the divergence
                info = None
            raise SimulationDivergedError(divergence_message(model, info, t_bad), info)
        model.advance_profile_window()
        if progress and done / n_total >= next_report:
            el = time.perf_counter() - wall0
            tty = sys.stderr.isatty()
            print(f"{chr(13) if tty else ''}  {100 * done / n_total:5.1f} %  "
                  f"t = {done * plan.dt:7.3f} s  ({done * plan.dt / max(el, 1e-9):.1f}x real "
                  "time)", end="" if tty else "\n", file=sys.stderr, flush=True)
            next_report += 0.1 if tty else 0.25
    wall = time.perf_counter() - wall0
    if progress and sys.stderr.isatty():
        print(file=sys.stderr)
    return wall


def _metadata(cfg, model, plan: _RunPlan, seed, controller, irregularity_file, wall,
              streamed: bool) -> dict:
    ctl = cfg.control
    metadata = {
        "scenario": cfg.to_dict(), "vehicle": cfg.vehicle.name, "track": cfg.track.name,
        "speed_kmh": cfg.speed_kmh, "seed": seed, "dt_s": plan.dt,
        "sample_rate_hz": 1.0 / (plan.dt * plan.dec), "control_rate_hz": ctl.control_rate_hz,
        "controller": None if controller is None else getattr(
            controller, "name", type(controller).__name__),
        "irregularity_file": None if irregularity_file is None else str(irregularity_file),
        "model": model.describe(), "wall_time_s": wall,
        "channels": {ch.name: {"shape": list(ch.shape), "unit": ch.unit, "doc": ch.doc}
                     for ch in model.channels if ch.saved},
        "real_time_factor": plan.duration / wall if wall > 0 else float("inf"),
        "conventions": "SI; accelerations and displacements positive up; contact forces "
                       "positive in compression; actuator force positive pushing the car body up",
    }
    if streamed:
        metadata["indices"] = (f"on the fly: ride from the accelerations at "
                               f"{RIDE_HZ:g} Hz, safety from the physics-rate force extremes")
    return metadata
