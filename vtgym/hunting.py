"""Hunting stability of the spatial model: the critical speed found two ways (issue 11).

**Linear** (:func:`linear_stability`, :func:`critical_speed_linear`): at each speed the
model is linearised about its centred running state on perfect tangent track
(:func:`steady_running_state`: static equilibrium at that speed, with the wheelsets' spin
rates that make the longitudinal creep forces vanish), ``J_x = dF/dX`` and ``J_v = dF/dV``
by :meth:`CoupledModel.jacobian` (F = M A, non-symmetric through creep), and the
eigenvalues of the state matrix (:func:`state_matrix`)

    [[0, I], [M^-1 J_x, M^-1 J_v]]

are computed with scipy. The spin angles carry no force (only the spin *rates* enter the
creepages), so their rows and columns are dropped from the displacement part: what would be
four zero eigenvalues is not there to be mistaken for a marginal mode (and any eigenvalue
with ``|lambda| < ZERO_EIGENVALUE`` is left out as well). Yaw dampers with a series
stiffness (Maxwell elements, where the model keeps their forces as a state
``model.damper_force``) add one first-order state each, f' = k_s (v_e - f / c). Each mode
is classified by where its kinetic energy sits (``m_i |v_i|^2``): ``running_gear`` (bogie
frames: lateral, roll, yaw; wheelsets: lateral, yaw: bogie/wheelset hunting), ``carbody``
(car-body lateral, roll, yaw: body hunting), ``vertical`` (bounce, pitch, spin, wheelset
roll on its contact springs), ``track`` (elastic track DOFs). Oscillatory modes have
``|Im lambda| > 2 pi * MIN_OSCILLATION_HZ``. The linear critical speed is where the largest
real part of the vehicle's oscillatory modes crosses zero (sign change between sweep points,
then Brent's method to ``tol_kmh``); the track's modes are reported apart (an unstable one
is a track or contact-model defect, flagged in the summary, not the vehicle's critical
speed). The running state's spin rates start from the contact's rolling radius and its
Newton steps are damped, so that steep cones (tan gamma to 0.3 and beyond) converge; one
that cannot converge is an error naming the DOF and the wheel profile.

**Non-linear** (:func:`nonlinear_sweep`, :func:`critical_speed_nonlinear`): the full model
in the time domain on perfect track. Upwards: every speed from the running state with every
wheelset shifted by ``disturbance_mm`` (with the rigid-contact roll and rise of that shift;
the scenario's ``excitation.lateral_defects``, e.g. a lateral kink, act as well);
downwards: from the limit cycle at the highest speed (the upward run's final state there,
or a run started with ``limit_cycle_disturbance_mm`` if that one decayed), each lower speed
started from the previous speed's final state. The amplitude is the max |y| of any wheelset
over the last ``window_s`` (the leading wheelset's alone is reported as well: it misses a
rear bogie that hunts on its own); the growth rate ln(A_last / A_early) / (their distance),
A_early over the second window (the first holds the disturbance's fast transients). A
sustained limit cycle: amplitude >= ``threshold_mm`` and growth > -``decay_tol_per_s``. A
run is evidence only when it is long enough to judge (:func:`_resolved`: its growth
time constant 1/|g| is no longer than the run, or its amplitude settled away from the
disturbance): near the linear critical speed 1/|Re lambda| is tens of seconds, and a
short run's slow growth from the disturbance is no limit cycle. Runs not judged are listed
in the summary, the downward sweep starts from a large disturbance where the top speed's
run is not judged, and a verdict that would rest on them is ``undetermined (runs too
short ...)``. A
wheelset beyond ``OFF_RAIL_M`` (or a non-finite state) is off the rail: that run is stopped
and flagged. The non-linear critical speed is the lowest speed with a sustained limit
cycle, refined by bisection between it and the next lower swept speed (each trial started
from the limit cycle of the upper bracket); the onset is the lowest speed at which the
small disturbance grows (bisection with fresh starts).
Supercritical Hopf bifurcation: the limit cycle grows from zero amplitude at the linear
critical speed, both branches meet there and the non-linear critical speed equals the
linear one; subcritical: the downward
branch keeps a finite-amplitude limit cycle below the linear critical speed (hysteresis:
there the small disturbance decays, the limit cycle persists), and only the onset from a
small disturbance agrees with the linear critical speed.

:func:`hunting_analysis` runs both and returns a :class:`HuntingResult` (CSV, plot,
summary); ``vtgym hunting`` is its command line. The preset ``hunting``
(``configs/scenarios/hunting.yaml``): S1002 wheels on 60N 1:40 with a degraded yaw damper,
linear critical speed 474.6 km/h (3.63 Hz bogie hunting), flange-contact limit cycle down
to 376 km/h: subcritical.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg

from .config import ConfigError, ScenarioConfig, load_scenario

__all__ = ["Mode", "HuntingResult", "hunting_scenario", "steady_running_state", "state_matrix",
           "linear_modes", "linear_stability",
           "critical_speed_linear", "nonlinear_sweep", "critical_speed_nonlinear",
           "hunting_analysis", "parse_speeds", "MIN_OSCILLATION_HZ"]

MIN_OSCILLATION_HZ = 0.5  # an oscillatory mode: |Im lambda| > 2 pi * this
ZERO_EIGENVALUE = 1e-6  # 1/s: |lambda| below this is a rigid-body/spin zero, not a mode
DEFAULT_SCENARIO = "hunting"
CSV_COLUMNS = ("speed_kmh", "least_damping_ratio", "frequency_hz", "mode", "max_real_1_per_s",
               "hunting_damping_ratio", "hunting_frequency_hz", "amplitude_up_mm",
               "amplitude_down_mm", "growth_up_1_per_s", "growth_down_1_per_s",
               "leading_amplitude_up_mm", "leading_amplitude_down_mm",
               "track_max_real_1_per_s", "track_max_real_frequency_hz", "resolved_up",
               "resolved_down")


# ----------------------------------------------------------------------------- scenario
# the contact-geometry keys of track.spatial: on rigid track (no track.spatial section: no
# elastic rail) they still define the wheel-rail pair, and are applied as the model's contact
# variant (SpatialModel.CONTACT_VARIANT_KEYS)
_CONTACT_TRACK_KEYS = ("rail_profile", "rail_inclination", "track_gauge_m", "gauge_depth_m")
_TRACK_SPATIAL = "track.spatial"


def _hunting_setup(scenario=DEFAULT_SCENARIO, overrides: dict | None = None,
                   keep_lateral_defects: bool = True) -> tuple[ScenarioConfig, dict]:
    """(config, contact) of :func:`hunting_scenario`; ``contact``: the wheel-rail pair's
    track-side keys given for a rigid track (a contact variant, {} for none). On rigid
    track the other track.spatial keys (the elastic rail's) are refused by name, in one
    message, where the config layer would first ask for the whole section and then refuse
    it as unknown (issue 33)."""
    over = dict(overrides or {})
    spatial = {}
    for key in [k for k in over if k == _TRACK_SPATIAL or k.startswith(_TRACK_SPATIAL + ".")]:
        value = over.pop(key)
        if key == _TRACK_SPATIAL:
            if not isinstance(value, dict):
                raise ConfigError(f"{_TRACK_SPATIAL} must be a mapping of parameters, got "
                                  f"{value!r}")
            spatial.update({str(k): v for k, v in value.items()})
        else:
            spatial[key[len(_TRACK_SPATIAL) + 1:]] = value
    contact = {}
    if spatial:
        base = load_scenario(scenario, over)
        if base.track.type == "rigid":
            rail = sorted(k for k in spatial if k not in _CONTACT_TRACK_KEYS)
            if rail:
                raise ConfigError(
                    f"{', '.join(f'{_TRACK_SPATIAL}.{k}' for k in rail)}: the rigid track "
                    f"has no elastic rail; on it only the wheel-rail pair's "
                    f"{', '.join(f'{_TRACK_SPATIAL}.{k}' for k in _CONTACT_TRACK_KEYS)} "
                    f"apply (or --set track=ballasted / slab)")
            contact = dict(spatial)
        else:
            over.update({f"{_TRACK_SPATIAL}.{k}": v for k, v in spatial.items()})
    cfg = load_scenario(scenario, over)
    if cfg.model != "spatial":
        raise ConfigError(f"the hunting analysis needs model = spatial (scenario "
                          f"{cfg.name!r} has model = {cfg.model!r}; --set model=spatial)")
    if cfg.curve is not None:
        raise ConfigError("the hunting analysis runs on tangent track: the scenario has a "
                          "curve (--set curve=null)")
    fix = {"excitation.spectrum": None, "excitation.defects": [],
           "excitation.profile_file": None}
    if not keep_lateral_defects:
        fix["excitation.lateral_defects"] = []
    return cfg.replace(**fix), contact


def hunting_scenario(scenario=DEFAULT_SCENARIO, overrides: dict | None = None,
                     keep_lateral_defects: bool = True) -> ScenarioConfig:
    """The scenario on perfect tangent track: no random profile, no vertical defects (the
    lateral defects are kept as a disturbance unless ``keep_lateral_defects`` is False).
    A rigid track's contact geometry (``track.spatial.track_gauge_m`` etc.) is no part of
    a config (the rigid track has no track.spatial section): :func:`linear_stability`,
    :func:`nonlinear_sweep` and :func:`hunting_analysis` take it in ``overrides`` and
    apply it to the model as its wheel-rail pair."""
    cfg, contact = _hunting_setup(scenario, overrides, keep_lateral_defects)
    if contact:
        raise ConfigError(f"{', '.join(f'{_TRACK_SPATIAL}.{k}' for k in contact)}: the "
                          f"rigid track has no track.spatial section in a config; give "
                          f"these overrides to linear_stability / nonlinear_sweep / "
                          f"hunting_analysis (they set the model's wheel-rail pair)")
    return cfg


def parse_speeds(text: str) -> np.ndarray:
    """``"200:600:20"`` (start:stop:step, stop included) or ``"250,300,350"`` -> km/h."""
    text = str(text).strip()
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            a, b, s = parts
            if not (s > 0 and b >= a):
                raise ValueError
            n = int(math.floor((b - a) / s + 1e-9)) + 1
            v = a + s * np.arange(n)
        else:
            v = np.array([float(p) for p in text.split(",") if p.strip()])
    except ValueError:
        raise ConfigError(f"speeds {text!r}: give START:STOP:STEP (km/h, STOP included, "
                          f"STEP > 0) or a comma-separated list, e.g. 200:600:20") from None
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ConfigError(f"speeds {text!r}: every speed must be a finite number > 0 km/h")
    return np.sort(v)


def _as_speeds(speeds) -> np.ndarray:
    if isinstance(speeds, str):
        return parse_speeds(speeds)
    v = np.sort(np.atleast_1d(np.asarray(speeds, float)))
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ConfigError(f"speeds {speeds!r}: every speed must be a finite number > 0 km/h")
    return v


def _defect_end_m(cfg: ScenarioConfig) -> float:
    end = 0.0
    for d in cfg.excitation.lateral_defects:
        x0 = d.position_m or 0.0
        end = max(end, x0 + (d.length_m or 0.0) + (d.half_length_m or 0.0))
    return end


def _build_model(cfg: ScenarioConfig, n_envs: int = 1, contact: dict | None = None):
    """A spatial model for speed sweeps: the excitation grid only needs to cover the lateral
    defects (beyond its end the perfect track's zero geometry is held). ``contact``: the
    wheel-rail pair's keys not in the config (a rigid track's gauge etc.,
    :func:`_hunting_setup`), set as the model's one contact variant."""
    from .physics import make_model

    span = 2 * (cfg.vehicle.half_bogie_spacing_m + cfg.vehicle.half_wheelbase_m)
    m = make_model(cfg, n_envs=n_envs, distance_m=_defect_end_m(cfg) + span + 50.0,
                   check_stability=False)
    if contact:
        try:
            m.set_contact_variants([contact])
        except ConfigError as exc:
            raise ConfigError(f"{_TRACK_SPATIAL} on rigid track: {exc}") from None
    m.set_excitation(cfg, seed=0)
    return m


def _spin_dofs():
    from .physics.spatial.vehicle import SPIN, WHEELSET1, dof

    return np.array([dof(WHEELSET1 + i, SPIN) for i in range(4)])


# ----------------------------------------------------------------------------- linear
@dataclass(frozen=True)
class Mode:
    """One eigenvalue of the linearised model: lambda (1/s), its frequency |Im|/2pi (Hz),
    damping ratio -Re/|lambda|, kind (running_gear, carbody, vertical) and the kinetic
    energy shares of the groups."""

    eigenvalue: complex
    kind: str
    shares: dict

    @property
    def real(self) -> float:
        return float(self.eigenvalue.real)

    @property
    def frequency_hz(self) -> float:
        return abs(self.eigenvalue.imag) / (2 * math.pi)

    @property
    def damping_ratio(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue)

    @property
    def oscillatory(self) -> bool:
        return self.frequency_hz > MIN_OSCILLATION_HZ


def _dof_groups(n_dof: int):
    """DOF indices of the mode groups: ``running_gear`` (bogie frames: lateral, roll, yaw;
    wheelsets: lateral, yaw), ``carbody`` (lateral, roll, yaw), ``vertical`` (bounce, pitch
    and the wheelsets' roll and spin: a wheelset rolls on its contact springs) and, on an
    elastic track, ``track`` (every DOF after the vehicle's)."""
    from .physics.spatial.vehicle import (
        CARBODY,
        N_BODY_DOF,
        N_VEHICLE_DOF,
        PITCH,
        ROLL,
        WHEELSET1,
        YAW,
        Y,
        Z,
        dof,
    )

    groups = {"running_gear": [], "carbody": [], "vertical": []}
    for b in range(N_VEHICLE_DOF // N_BODY_DOF):
        groups["vertical"] += [dof(b, Z), dof(b, PITCH)]
        if b == CARBODY:
            groups["carbody"] += [dof(b, Y), dof(b, ROLL), dof(b, YAW)]
        elif b < WHEELSET1:  # bogie frames
            groups["running_gear"] += [dof(b, Y), dof(b, ROLL), dof(b, YAW)]
        else:
            groups["running_gear"] += [dof(b, Y), dof(b, YAW)]
            groups["vertical"].append(dof(b, ROLL))
    if n_dof > N_VEHICLE_DOF:
        groups["track"] = list(range(N_VEHICLE_DOF, n_dof))
    return {k: np.array(v, dtype=int) for k, v in groups.items()}


def _rolling_spin_rates(model, speed_m_per_s: float) -> np.ndarray:
    """The spin rates (relative to rolling at the nominal radius) at which a centred
    wheelset rolls without longitudinal creep at its contact's rolling radius."""
    r_contact = model.wheelset_geometry.solve(0.0).main("right").rolling_radius_m
    r0 = float(model.scenario.vehicle.wheel_radius_m)
    return np.full(4, -(speed_m_per_s / r_contact - speed_m_per_s / r0))


def steady_running_state(model, speed_m_per_s: float, env: int = 0, tol_N: float = 1e-3):
    """(X, V) of the centred vehicle running at ``speed`` on perfect tangent track: static
    equilibrium of every DOF but the spins, and the spin rates at which the wheels roll
    without longitudinal creep (Newton on both).

    The spin rates start from the rolling-radius guess (:func:`_rolling_spin_rates`), and
    each Newton step is halved until the residual falls: from zero spin (rolling at the
    nominal radius) a steep cone's rolling-radius offset (4.6 mm at tan gamma 0.15, S1002's
    is ~0) saturates the longitudinal creep, where its slope is nearly zero, and the plain
    Newton step overshot into full slip and a singular Jacobian (issue 33)."""
    model.speed[env] = speed_m_per_s
    if model.damper_force is not None:
        model.damper_force[env] = 0.0  # centred: no damper force
    model.invalidate_statics()
    X = model.static_equilibrium(0.0, env=env)
    V = np.zeros(model.n_dof)
    free = model.static_dofs
    spin = _spin_dofs()
    V[spin] = _rolling_spin_rates(model, speed_m_per_s)
    rows = np.concatenate([free, spin])
    r = model.forces(X, V, 0.0, env=env)[rows]
    for _ in range(40):
        if np.abs(r).max() < tol_N:
            break
        Jx = model.jacobian(X, V, 0.0, env, "x")
        Jv = model.jacobian(X, V, 0.0, env, "v")
        J = np.hstack([Jx[np.ix_(rows, free)], Jv[np.ix_(rows, spin)]])
        try:
            d = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            d = np.linalg.lstsq(J, -r, rcond=None)[0]
        norm = np.linalg.norm(r)
        for _half in range(30):  # backtracking: accept the first step that lowers |r|
            Xt, Vt = X.copy(), V.copy()
            Xt[free] += d[:len(free)]
            Vt[spin] += d[len(free):]
            rt = model.forces(Xt, Vt, 0.0, env=env)[rows]
            if np.all(np.isfinite(rt)) and np.linalg.norm(rt) < norm:
                break
            d *= 0.5
        else:
            break  # no step lowers the residual: reported below
        X, V, r = Xt, Vt, rt
    if not np.abs(r).max() < tol_N:
        from .physics.spatial.vehicle import DOF_NAMES

        k = int(rows[np.argmax(np.abs(r))])
        name = DOF_NAMES[k] if k < len(DOF_NAMES) else f"track DOF {k}"
        sp = model.scenario.vehicle.spatial
        raise RuntimeError(
            f"the centred running state at {speed_m_per_s * 3.6:g} km/h did not converge: "
            f"residual {np.abs(r).max():.3g} N in {name} (wheel profile "
            f"{sp.wheel_profile!r}); the linearisation needs a centred equilibrium of the "
            f"wheel-rail pair with the wheels rolling without longitudinal creep")
    return X, V


def _force_states(model, env: int):
    """The model's force states that are not in (X, V): the yaw dampers with a series
    stiffness (Maxwell elements) keep their forces ``model.damper_force`` as a state,
    f' = k_s (v_e - v_d(f)), v_d = f / c near f = 0 (the damper law's slope there). Returns
    None without them (a plain damper's force is a function of V and in J_v already), else
    (rows (nd, n_dof) of the elongations v_e, k_s, c)."""
    forces = model.damper_force
    sp = model.scenario.vehicle.spatial
    ks = sp.yaw_damper_series_stiffness_N_per_m or 0.0
    c = sp.yaw_damper_damping_Ns_per_m
    if forces is None or ks <= 0.0 or c <= 0.0:
        return None
    rows = np.asarray(model.assembly.yaw_damper_rows, float)
    full = np.zeros((rows.shape[0], model.n_dof))
    full[:, :rows.shape[1]] = rows
    return full, float(ks), float(c)


def state_matrix(model, speed_kmh: float, env: int = 0):
    """The first-order state matrix of the model linearised about its centred running state
    at ``speed_kmh``: states (positions but the spin angles, velocities, force states).

    Returns (A, layout): ``layout`` = {"pos": DOF indices of the position states, "n_pos",
    "n_dof", "n_force": number of force states}."""
    X, V = steady_running_state(model, speed_kmh / 3.6, env)
    n = model.n_dof
    Jx = model.jacobian(X, V, 0.0, env, "x")
    Jv = model.jacobian(X, V, 0.0, env, "v")
    spin = _spin_dofs()
    if np.abs(Jx[:, spin]).max() > 1e-9 * max(np.abs(Jx).max(), 1.0):
        pos = np.arange(n)  # the spin angles carry force after all: keep them
    else:
        pos = np.setdiff1d(np.arange(n), spin)
    fs = _force_states(model, env)
    nf = 0 if fs is None else fs[0].shape[0]
    minv = 1.0 / model.mass
    npos = len(pos)
    A = np.zeros((npos + n + nf, npos + n + nf))
    A[np.arange(npos), npos + pos] = 1.0  # d(x_pos)/dt = v_pos
    A[npos:npos + n, :npos] = minv[:, None] * Jx[:, pos]
    A[npos:npos + n, npos:npos + n] = minv[:, None] * Jv
    if fs is not None:
        rows, ks, c = fs
        f0 = model.damper_force[env].copy()
        h = 1.0  # N: the forces are linear in the damper forces
        for e in range(nf):
            model.damper_force[env] = f0
            model.damper_force[env, e] = f0[e] + h
            fp = model.forces(X, V, 0.0, env=env)
            model.damper_force[env, e] = f0[e] - h
            fm = model.forces(X, V, 0.0, env=env)
            A[npos:npos + n, npos + n + e] = minv * (fp - fm) / (2 * h)
        model.damper_force[env] = f0
        A[npos + n:, npos:npos + n] = ks * rows
        A[npos + n:, npos + n:] = -(ks / c) * np.eye(nf)
    return A, {"pos": pos, "n_pos": npos, "n_dof": n, "n_force": nf}


def linear_modes(model, speed_kmh: float, env: int = 0) -> list[Mode]:
    """The modes of the model linearised about its centred running state at ``speed_kmh``
    (:func:`state_matrix`), least damped (largest real part) first; zero eigenvalues left
    out."""
    A, lay = state_matrix(model, speed_kmh, env)
    npos, n = lay["n_pos"], lay["n_dof"]
    lam, vec = scipy.linalg.eig(A)
    groups = _dof_groups(n)
    modes = []
    for j in range(len(lam)):
        if abs(lam[j]) < ZERO_EIGENVALUE or lam[j].imag < 0:
            continue  # zeros; one of each conjugate pair
        v = vec[npos:npos + n, j]  # velocities: kinetic energy m_i |v_i|^2
        e = model.mass * np.abs(v) ** 2
        tot = e.sum()
        shares = {k: float(e[ix].sum() / tot) if tot > 0 else 0.0 for k, ix in groups.items()}
        kind = max(shares, key=shares.get) if tot > 0 else "force"
        modes.append(Mode(complex(lam[j]), kind, shares))
    modes.sort(key=lambda md: -md.real)
    return modes


def _linear_row(model, speed_kmh: float) -> dict:
    """One speed of the linear sweep. The stability criterion (``max_real_1_per_s``) is
    the vehicle's oscillatory modes' largest real part; the elastic track's modes (kinetic
    energy mostly in the track DOFs) are reported apart (``track_max_real_*``): a track
    mode that went unstable would be a track or contact-model defect, not the vehicle's
    critical speed (issue 33: before 5d82db3 two 680 Hz rail torsion/lateral modes had a
    real part of +0.25 1/s at every speed, the creep forces pumping a rail whose velocity
    was missing from the creepages, and hid the bogie hunting mode at ~447 km/h)."""
    modes = linear_modes(model, speed_kmh)
    osc = [md for md in modes if md.oscillatory]
    track = [md for md in osc if md.kind == "track"]
    vehicle = [md for md in osc if md.kind != "track"]
    lateral = [md for md in vehicle if md.kind in ("running_gear", "carbody")] or vehicle
    least = min(lateral, key=lambda md: md.damping_ratio)
    gear = [md for md in vehicle if md.kind == "running_gear"]
    hunt = min(gear, key=lambda md: md.damping_ratio) if gear else None
    top = vehicle[0] if vehicle else None
    top_track = track[0] if track else None
    return {
        "speed_kmh": float(speed_kmh),
        "least_damping_ratio": least.damping_ratio,
        "frequency_hz": least.frequency_hz,
        "mode": least.kind,
        "max_real_1_per_s": top.real if top else -math.inf,
        "max_real_kind": top.kind if top else "",
        "max_real_frequency_hz": top.frequency_hz if top else math.nan,
        "hunting_damping_ratio": hunt.damping_ratio if hunt else math.nan,
        "hunting_frequency_hz": hunt.frequency_hz if hunt else math.nan,
        "hunting_real_1_per_s": hunt.real if hunt else math.nan,
        "max_real_nonoscillatory_1_per_s": max([md.real for md in modes
                                                if not md.oscillatory], default=-math.inf),
        "track_max_real_1_per_s": top_track.real if top_track else math.nan,
        "track_max_real_frequency_hz": top_track.frequency_hz if top_track else math.nan,
    }


class _Progress:
    """Reports each step of an analysis as it ends, "hunting: <step> ... <s> s" (the
    seconds that step took), to ``report`` (a callable taking the line; None: silent), so
    that a sweep of half a minute is never a silent wait."""

    def __init__(self, report=None):
        self.report = report
        self._t = time.perf_counter()

    def __call__(self, step: str) -> None:
        if self.report is None:
            return
        now = time.perf_counter()
        self.report(f"hunting: {step} ... {now - self._t:.1f} s")
        self._t = now


def _as_progress(progress) -> _Progress:
    return progress if isinstance(progress, _Progress) else _Progress(progress)


def linear_stability(scenario=DEFAULT_SCENARIO, speeds="200:600:20",
                     overrides: dict | None = None, model=None,
                     progress=None) -> list[dict]:
    """One row per speed (km/h): the least-damped lateral oscillatory mode (smallest
    damping ratio of the running-gear and car-body modes: ``least_damping_ratio``,
    ``frequency_hz``, ``mode``; the vertical modes, which creep hardly couples, are left
    out), the largest real part of the vehicle's oscillatory modes (``max_real_1_per_s``,
    with ``max_real_kind`` and ``max_real_frequency_hz``: the stability criterion), the
    running-gear hunting mode (the running-gear mode of the smallest damping ratio:
    ``hunting_*``), the largest real part of the non-oscillatory modes and, on an elastic
    track, of the track's oscillatory modes (``track_max_real_1_per_s``,
    ``track_max_real_frequency_hz``: reported apart, see :func:`_linear_row`).
    ``progress``: a callable given one line per speed as it is done (see
    :func:`hunting_analysis`)."""
    if model is None:
        cfg, contact = _hunting_setup(scenario, overrides, keep_lateral_defects=False)
        model = _build_model(cfg, contact=contact)
    done = _as_progress(progress)
    v = _as_speeds(speeds)
    rows = []
    for i, kmh in enumerate(v):
        rows.append(_linear_row(model, kmh))
        done(f"eigenvalues at {kmh:g} km/h ({i + 1}/{len(v)})")
    return rows


def critical_speed_linear(scenario=DEFAULT_SCENARIO, speeds="200:600:20",
                          overrides: dict | None = None, rows: list[dict] | None = None,
                          tol_kmh: float = 0.1, model=None) -> dict:
    """The linear critical speed: the lowest speed at which the largest real part of the
    vehicle's oscillatory modes crosses zero (the track's modes are not the vehicle's
    critical speed: :func:`_linear_row`) (between two sweep points, refined by Brent's method).

    Returns ``speed_kmh`` (None if no crossing in the range), ``frequency_hz``,
    ``damping_ratio`` (of that mode, ~0), ``mode`` (its kind), ``bracket`` (km/h) and
    ``status`` ("crossing", "stable" over the whole range or "unstable" at its start).
    """
    import scipy.optimize

    if model is None:
        cfg, contact = _hunting_setup(scenario, overrides, keep_lateral_defects=False)
        model = _build_model(cfg, contact=contact)
    if rows is None:
        rows = linear_stability(speeds=speeds, model=model)
    re = np.array([r["max_real_1_per_s"] for r in rows])
    v = np.array([r["speed_kmh"] for r in rows])
    if re[0] >= 0:
        return {"speed_kmh": None, "status": "unstable", "bracket": (None, float(v[0])),
                "frequency_hz": rows[0]["max_real_frequency_hz"], "damping_ratio": None,
                "mode": rows[0]["max_real_kind"]}
    up = np.nonzero((re[:-1] < 0) & (re[1:] >= 0))[0]
    if up.size == 0:
        return {"speed_kmh": None, "status": "stable", "bracket": (float(v[-1]), None),
                "frequency_hz": None, "damping_ratio": None, "mode": None}
    i = int(up[0])

    def g(kmh):
        return _linear_row(model, kmh)["max_real_1_per_s"]

    vc = scipy.optimize.brentq(g, v[i], v[i + 1], xtol=tol_kmh)
    row = _linear_row(model, vc)
    return {"speed_kmh": float(vc), "status": "crossing", "bracket": (float(v[i]),
                                                                      float(v[i + 1])),
            "frequency_hz": row["max_real_frequency_hz"], "damping_ratio": 0.0,
            "mode": row["max_real_kind"]}


# ----------------------------------------------------------------------------- non-linear
OFF_RAIL_M = 0.014  # |wheelset y| beyond this (the contact table spans +-15 mm): off the rail
RECORD_DECIMATION = 10  # record every 10th physics step (1 kHz at dt = 1e-4 s)


def _wheelset_lateral_shift(model, X: np.ndarray, shift_m: float) -> None:
    """Every wheelset shifted by ``shift_m`` with the rigid-contact roll and rise."""
    from .physics.spatial.vehicle import ROLL, WHEELSET1, Y, Z, dof

    st = model.wheelset_geometry.solve(shift_m)
    for i in range(4):
        w = WHEELSET1 + i
        X[dof(w, Y)] += shift_m
        X[dof(w, ROLL)] += st.roll_rad
        X[dof(w, Z)] -= st.rise_m


def _restart_integrator(model, b: int) -> None:
    """Accelerations of run ``b`` at its (changed) state; the next step starts afresh (with
    the creep laws' steady forces: the relaxed ones stored belong to the old state)."""
    if model.creep_state is not None:
        model.creep_state[b, ..., 3] = np.nan
    model.A[b] = model.accelerations(model.X[b], model.V[b], float(model.x_lead[b]),
                                     model.actuator_force[b], b)
    model.Aprev[b] = model.A[b]
    model.first[b] = True


def _set_speed(model, b: int, speed_m_per_s: float) -> None:
    """Change run ``b``'s speed mid-run: the spin rates scale with it."""
    old = float(model.speed[b])
    model.V[b, _spin_dofs()] *= speed_m_per_s / old
    model.speed[b] = speed_m_per_s
    _restart_integrator(model, b)


def _start_disturbed(model, envs, speeds_kmh, disturbance_mm: float) -> None:
    """Runs ``envs`` at their speeds: running state (reset: statics and pre-roll on the
    perfect track), then every wheelset shifted by the disturbance."""
    for b, v in zip(envs, speeds_kmh, strict=True):
        model.speed[b] = v / 3.6
        if model.damper_force is not None:
            model.damper_force[b] = 0.0  # the statics in reset() use them
    model.reset(list(envs))
    for b in envs:
        _wheelset_lateral_shift(model, model.X[b], disturbance_mm * 1e-3)
        _restart_integrator(model, b)


def _wheelset_y(model) -> np.ndarray:
    from .physics.spatial.vehicle import WHEELSET1, Y, dof

    return model.X[:, [dof(WHEELSET1 + i, Y) for i in range(4)]]


def _park(model, b: int, state: dict) -> None:
    """Run ``b`` back on its start state with every lateral, roll and yaw displacement and
    rate of the vehicle zeroed: centred on the perfect track it stays there, out of harm's
    way (slowing it down instead would not do: the creep damping grows as 1/V and the
    explicit step diverges below a few m/s)."""
    from .physics.spatial.vehicle import N_BODY_DOF, N_VEHICLE_DOF, ROLL, YAW, Y

    model.set_state(b, state)
    lateral = [k for k in range(N_VEHICLE_DOF) if k % N_BODY_DOF in (Y, ROLL, YAW)]
    model.X[b, lateral] = 0.0
    model.V[b, lateral] = 0.0
    if model.damper_force is not None:
        model.damper_force[b] = 0.0
    _restart_integrator(model, b)


def _run(model, duration_s: float, chunk_s: float = 0.1, on_second=None):
    """Advance every run of ``model`` by ``duration_s``; returns the recorded wheelset
    lateral displacements (n_env, n, 4) and an off-rail flag per run. A run whose wheelset
    leaves the rail (|y| > OFF_RAIL_M, or a non-finite state) is flagged and parked (its
    start state, centred), so that it cannot poison the batch: the kernel neither stops it nor
    survives what follows (it raises ZeroDivisionError once the state blows up; the chunk
    is then rerun for the other runs). ``on_second(t_s)``: called after each whole simulated
    second (t_s: the simulated time so far), for progress."""
    dec = RECORD_DECIMATION
    n_total = int(round(duration_s / model.dt))
    n_total -= n_total % dec
    n_chunk = max(dec, int(round(chunk_s / model.dt)) // dec * dec)
    start = [model.get_state(b) for b in range(model.n_envs)]
    dyn = [k for k in model.STEP_STATE if getattr(model, k, None) is not None]
    off = np.zeros(model.n_envs, dtype=bool)
    out = []
    done = 0
    while done < n_total:
        n = min(n_chunk, n_total - done)
        snap = {k: getattr(model, k).copy() for k in dyn}
        for _ in range(model.n_envs + 1):
            try:
                rec = model.step(n, dec)
                break
            except (ArithmeticError, ValueError):
                bad = (~np.all(np.isfinite(model.X), axis=1)
                       | np.any(np.abs(_wheelset_y(model)) > OFF_RAIL_M, axis=1)) & ~off
                if not bad.any():
                    raise
                for k in dyn:  # the others: back to the chunk's start, rerun
                    getattr(model, k)[~bad] = snap[k][~bad]
                for b in np.nonzero(bad)[0]:
                    _park(model, int(b), start[b])
                off |= bad
        y = model.channels.extract(rec, "wheelset_lateral_disp").copy()
        bad = ~np.all(np.isfinite(model.X), axis=1) | np.any(np.abs(y) > OFF_RAIL_M,
                                                               axis=(1, 2))
        for b in np.nonzero(bad & ~off)[0]:
            _park(model, int(b), start[b])
        off |= bad
        y[off] = np.nan
        out.append(y)
        seconds_before = int(done * model.dt + 1e-9)
        done += n
        if on_second is not None and int(done * model.dt + 1e-9) > seconds_before:
            on_second(done * model.dt)
    return np.concatenate(out, axis=1), off


def _measure(y: np.ndarray, off, dt_rec: float, window_s: float) -> list[dict]:
    """Per run: amplitude (max |y| of any wheelset over the last window, and of the leading
    one), and the growth rate ln(A_last / A_early) / (distance between the windows), with
    A_early over the second window (the first holds the disturbance's fast transients)."""
    nw = max(1, int(round(window_s / dt_rec)))
    n = y.shape[1]
    out = []
    for b in range(y.shape[0]):
        if off[b]:
            out.append({"amplitude_mm": math.inf, "leading_mm": math.inf, "growth": math.inf,
                        "off_rail": True})
            continue
        yb = np.abs(y[b])
        last = yb[n - nw:].max()
        early = yb[nw:2 * nw].max() if n >= 3 * nw else yb[:nw].max()
        gap = (n - nw - (nw if n >= 3 * nw else 0)) * dt_rec
        growth = math.log(max(last, 1e-15) / max(early, 1e-15)) / max(gap, dt_rec)
        out.append({"amplitude_mm": float(last * 1e3),
                    "leading_mm": float(yb[n - nw:, 0].max() * 1e3),
                    "growth": float(growth), "off_rail": False})
    return out


def _sustained(meas: dict, threshold_mm: float, decay_tol: float) -> bool:
    """A limit cycle: amplitude at or above the threshold and not decaying (an off-rail
    run is not a limit cycle but reported as such: it did not decay either)."""
    if meas["off_rail"]:
        return True
    return meas["amplitude_mm"] >= threshold_mm and meas["growth"] > -decay_tol


def _resolved(meas: dict, duration_s: float, decay_tol: float,
              start_mm: float | None = None) -> bool:
    """Whether a run is long enough to judge: its amplitude's time constant 1/|growth| is
    no longer than the run (it clearly grows or decays), or it is stationary in a way the
    run can tell. From a small disturbance (``start_mm``, the upward runs) a stationary
    amplitude counts only once it has moved a factor e away from the disturbance (a limit
    cycle reached); at the disturbance's own size a near-zero growth is a slow linear
    transient (near the linear critical speed 1/|Re lambda| is tens of seconds: at 480 km/h
    on the preset 19 s, and a 4 s run read its 1.2 mm as a limit cycle, issue 33). From a
    limit cycle (the downward runs) it counts when the growth is within ``decay_tol``: the
    cycle holds. An off-rail run is judged (it left the rail)."""
    if meas["off_rail"]:
        return True
    g = meas["growth"]
    if abs(g) * duration_s >= 1.0:
        return True
    if start_mm is not None:
        return abs(math.log(max(meas["amplitude_mm"], 1e-12) / start_mm)) >= 1.0
    return abs(g) <= decay_tol


def _time_constant_s(row: dict, branch: str) -> float:
    g = row.get(f"growth_{branch}_1_per_s")
    return math.inf if not g or not math.isfinite(g) else 1.0 / abs(g)


def unresolved_runs(rows: list[dict]) -> list[tuple]:
    """(speed km/h, branch, growth time constant s) of the runs too short to judge
    (:func:`_resolved`)."""
    return [(r["speed_kmh"], b, _time_constant_s(r, b)) for r in rows for b in ("up", "down")
            if r.get(f"resolved_{b}") is False]


def _check_run_settings(duration_s=6.0, window_s=1.0, disturbance_mm=1.0, **_):
    if not (math.isfinite(duration_s) and math.isfinite(window_s)
            and duration_s >= 3 * window_s > 0):
        raise ConfigError(f"duration_s = {duration_s:g} must be at least three times "
                          f"window_s = {window_s:g} (the growth rate compares the second and "
                          f"the last window)")
    if not (math.isfinite(disturbance_mm) and 0 < disturbance_mm < OFF_RAIL_M * 1e3):
        raise ConfigError(f"disturbance_mm = {disturbance_mm:g} must be > 0 and below "
                          f"{OFF_RAIL_M * 1e3:g} mm")


def nonlinear_sweep(scenario=DEFAULT_SCENARIO, speeds="200:600:20",
                    overrides: dict | None = None, duration_s: float = 6.0,
                    window_s: float = 1.0, disturbance_mm: float = 1.0,
                    limit_cycle_disturbance_mm: float = 6.0, down: bool = True,
                    threshold_mm: float = 0.5, decay_tol_per_s: float = 0.05,
                    refine: bool = True, tol_kmh: float = 1.0, progress=None,
                    _model=None) -> dict:
    """The bifurcation diagram in the time domain (see the module doc).

    Returns ``{"rows", "onset", "critical", "settings"}``: per speed ``amplitude_up_mm``
    (max |y| of any wheelset over the last window: the leading wheelset alone misses a
    hunting rear bogie), ``leading_amplitude_up_mm``, ``growth_up_1_per_s``, ``grows_up``,
    ``sustained_up``, ``off_rail_up`` and the same ``*_down`` (``down``); ``onset``: the
    lowest speed at which the small disturbance grows (bisection with fresh starts between
    swept speeds; a limit cycle smaller than the disturbance is not found this way: use a
    smaller one), ``critical``: the lowest speed with a sustained limit cycle
    (:func:`critical_speed_nonlinear`, refined by bisection from the upper bracket's limit
    cycle). ``progress``: a callable given one line per run (per speed downwards, per trial
    of the bisections; the upward batch, all speeds at once, once per simulated second).
    """
    v = _as_speeds(speeds)
    _check_run_settings(duration_s, window_s, disturbance_mm)
    cfg, contact = _hunting_setup(scenario, overrides)
    sweep = _Sweep(cfg, contact, duration_s, window_s, disturbance_mm,
                   limit_cycle_disturbance_mm, threshold_mm, decay_tol_per_s,
                   _as_progress(progress), _model)
    up, rows = sweep.upwards(v)
    states = sweep.downwards(v, up, rows) if down else {}
    onset = sweep.onset(v, rows, refine, tol_kmh)
    crit = critical_speed_nonlinear(rows)
    if refine and crit["speed_kmh"] is not None and crit["bracket"][0] is not None:
        sweep.refine_critical(v, crit, states, up, tol_kmh)
    return {"rows": rows, "onset": onset, "critical": crit,
            "settings": {"duration_s": duration_s, "window_s": window_s,
                         "disturbance_mm": disturbance_mm,
                         "limit_cycle_disturbance_mm": limit_cycle_disturbance_mm,
                         "threshold_mm": threshold_mm, "decay_tol_per_s": decay_tol_per_s}}


_NO_DOWN_RUN = {"amplitude_down_mm": math.nan, "leading_amplitude_down_mm": math.nan,
                "growth_down_1_per_s": math.nan, "sustained_down": False,
                "grows_down": False, "off_rail_down": False}


class _Sweep:
    """The runs of :func:`nonlinear_sweep`: the upward batch, the downward branch from a
    limit cycle, and the bisections (fresh starts, or from a saved limit cycle) on one
    single-run model built when first needed."""

    def __init__(self, cfg, contact, duration_s, window_s, disturbance_mm,
                 limit_cycle_disturbance_mm, threshold_mm, decay_tol_per_s, done, model=None):
        self.cfg, self.contact = cfg, contact
        self.duration_s, self.window_s = duration_s, window_s
        self.disturbance_mm = disturbance_mm
        self.limit_cycle_disturbance_mm = limit_cycle_disturbance_mm
        self.threshold_mm, self.decay_tol_per_s = threshold_mm, decay_tol_per_s
        self.done = done
        self.dt_rec = RECORD_DECIMATION * cfg.numerics.dt_s
        self._single = model
        self.trials = 0

    def one(self):
        """The one-run model (built when first needed)."""
        if self._single is None:
            self._single = _build_model(self.cfg, n_envs=1, contact=self.contact)
        return self._single

    def classify_run(self, meas, branch, row):
        row[f"resolved_{branch}"] = _resolved(meas, self.duration_s, self.decay_tol_per_s,
                                              self.disturbance_mm if branch == "up" else None)
        row[f"amplitude_{branch}_mm"] = meas["amplitude_mm"]
        row[f"leading_amplitude_{branch}_mm"] = meas["leading_mm"]
        row[f"growth_{branch}_1_per_s"] = meas["growth"]
        row[f"off_rail_{branch}"] = meas["off_rail"]
        row[f"grows_{branch}"] = meas["off_rail"] or meas["growth"] > 0
        row[f"sustained_{branch}"] = _sustained(meas, self.threshold_mm, self.decay_tol_per_s)

    def measure(self, model):
        return _measure(*_run(model, self.duration_s), self.dt_rec, self.window_s)[0]

    def upwards(self, v):
        """Every speed from the small disturbance (one batch): the model and the rows."""
        up = _build_model(self.cfg, n_envs=len(v), contact=self.contact)
        _start_disturbed(up, range(len(v)), v, self.disturbance_mm)
        y, off = _run(up, self.duration_s, on_second=lambda t: self.done(
            f"time domain upwards, {len(v)} speeds at once: {t:g} of {self.duration_s:g} s "
            "simulated"))
        rows = [{"speed_kmh": float(s)} for s in v]
        for j, meas in enumerate(_measure(y, off, self.dt_rec, self.window_s)):
            self.classify_run(meas, "up", rows[j])
        return up, rows

    def trial_fresh(self, kmh):
        """One run from the small disturbance (the onset's bisection)."""
        _start_disturbed(self.one(), [0], [kmh], self.disturbance_mm)
        meas = self.measure(self.one())
        self.trials += 1
        self.done(f"onset bisection at {kmh:g} km/h (trial {self.trials})")
        return meas

    def trial_from(self, state, kmh):
        """One run from a saved state, a limit cycle (the critical speed's bisection)."""
        self.one().set_state(0, state)
        _set_speed(self.one(), 0, kmh / 3.6)
        meas = self.measure(self.one())
        self.trials += 1
        self.done(f"limit-cycle bisection at {kmh:g} km/h (trial {self.trials})")
        return meas

    def _limit_cycle_start(self, v, up, rows, cycles, top) -> int:
        """Put the one-run model on the limit cycle at speed index ``top``: the upward
        run's own, or one from a large disturbance; -1 where that left the rail (a
        flangeless cone: parked centred, there is no limit cycle on the rail to follow)."""
        m = self.one()
        if cycles and rows[top]["resolved_up"]:
            m.set_state(0, up.get_state(top))
            _restart_integrator(m, 0)
            return top
        # no limit cycle from the small disturbance (or one still growing slowly from it,
        # not yet the limit cycle: issue 33): try a large one
        _start_disturbed(m, [0], [v[top]], self.limit_cycle_disturbance_mm)
        _, lost = _run(m, self.duration_s)
        self.done(f"limit cycle from a {self.limit_cycle_disturbance_mm:g} mm disturbance at "
                  f"{v[top]:g} km/h")
        if not lost[0]:
            return top
        rows[top].update({"amplitude_down_mm": math.inf, "leading_amplitude_down_mm": math.inf,
                          "growth_down_1_per_s": math.inf, "sustained_down": True,
                          "grows_down": True, "off_rail_down": True, "resolved_down": True})
        for r in rows[:top]:
            r.update(_NO_DOWN_RUN)
        return -1  # no downward runs

    def downwards(self, v, up, rows) -> dict:
        """From the limit cycle at the highest speed that has one on the rail (above it the
        vehicle left the rail: nothing to follow down from there), down the speeds; each
        speed's final state (the critical speed's bisection starts from them)."""
        on_rail = [j for j, r in enumerate(rows) if not r["off_rail_up"]]
        cycles = [j for j in on_rail if rows[j]["sustained_up"]]
        top = cycles[-1] if cycles else (on_rail[-1] if on_rail else len(v) - 1)
        for r in rows[top + 1:]:
            r.update(_NO_DOWN_RUN)
        top = self._limit_cycle_start(v, up, rows, cycles, top)
        m, states = self.one(), {}
        for n_down, j in enumerate(range(top, -1, -1)):
            _set_speed(m, 0, v[j] / 3.6)
            meas = self.measure(m)
            self.done(f"time domain downwards at {v[j]:g} km/h ({n_down + 1}/{top + 1})")
            self.classify_run(meas, "down", rows[j])
            states[j] = m.get_state(0)
            if meas["off_rail"]:  # put back on its start state: the branch is lost
                for k in range(j - 1, -1, -1):
                    rows[k].update(_NO_DOWN_RUN)
                break
        return states

    def onset(self, v, rows, refine: bool, tol_kmh: float) -> dict:
        """The lowest speed at which the small disturbance grows (bisection with fresh
        starts between the swept speeds)."""
        grows = [j for j, r in enumerate(rows) if r["grows_up"]]
        if not grows:
            return {"speed_kmh": None, "bracket": (float(v[-1]), None), "status": "decays"}
        j = grows[0]
        onset = {"speed_kmh": float(v[j]), "bracket": (float(v[j - 1]) if j else None,
                                                       float(v[j])), "status": "grows"}
        if refine and j > 0:
            lo, hi = float(v[j - 1]), float(v[j])
            while hi - lo > tol_kmh:
                mid = 0.5 * (lo + hi)
                meas = self.trial_fresh(mid)
                if meas["off_rail"] or meas["growth"] > 0:
                    hi = mid
                else:
                    lo = mid
            onset["speed_kmh"] = 0.5 * (lo + hi)
            onset["refined_bracket"] = (lo, hi)
        return onset

    def refine_critical(self, v, crit: dict, states: dict, up, tol_kmh: float) -> None:
        """The critical speed by bisection from the upper bracket's limit cycle."""
        lo, hi = crit["bracket"]
        j_hi = int(np.argmin(np.abs(v - hi)))
        start = (states.get(j_hi) if crit["branch"] == "down" else up.get_state(j_hi))
        while start is not None and hi - lo > tol_kmh:
            mid = 0.5 * (lo + hi)
            if _sustained(self.trial_from(start, mid), self.threshold_mm, self.decay_tol_per_s):
                hi = mid
            else:
                lo = mid
        crit["speed_kmh"] = float(hi)
        crit["refined_bracket"] = (float(lo), float(hi))


def critical_speed_nonlinear(rows: list[dict]) -> dict:
    """The lowest swept speed with a sustained limit cycle (either branch, a run long
    enough to judge: ``resolved_*``), the bracket
    (with the next lower swept speed; None below the lowest) and the branch it was found
    on (``down``: the limit cycle followed downwards, preferred on a tie)."""
    v = [r["speed_kmh"] for r in rows]
    best = None
    for branch in ("down", "up"):  # runs too short to judge (_resolved) are no evidence
        on = [j for j, r in enumerate(rows) if r.get(f"sustained_{branch}")
              and r.get(f"resolved_{branch}", True)]
        if on and (best is None or v[on[0]] < v[best[0]]):
            best = (on[0], branch)
    if best is None:
        return {"speed_kmh": None, "bracket": (v[-1], None), "branch": None,
                "status": "no limit cycle"}
    j, branch = best
    return {"speed_kmh": float(v[j]), "bracket": (float(v[j - 1]) if j > 0 else None,
                                                  float(v[j])),
            "branch": branch, "status": "limit cycle"}


# ----------------------------------------------------------------------------- together
@dataclass
class HuntingResult:
    """Both analyses over one speed sweep: ``rows`` merged per speed (the CSV columns and
    more), ``linear`` (:func:`critical_speed_linear`), ``nonlinear`` (the lowest limit
    cycle, :func:`critical_speed_nonlinear`), ``onset`` (growth from the small
    disturbance) and the bifurcation ``case``."""

    scenario: str
    rows: list
    linear: dict
    nonlinear: dict | None = None
    onset: dict | None = None
    settings: dict = field(default_factory=dict)

    @property
    def case(self) -> str:
        return classify(self.linear, self.nonlinear, self.rows,
                        self.settings.get("duration_s"))

    def write_csv(self, path) -> Path:
        path = Path(path)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            for r in self.rows:
                w.writerow([_fmt(r.get(c, "")) for c in CSV_COLUMNS])
        return path

    def format_summary(self) -> str:
        lin, nl, on = self.linear, self.nonlinear, self.onset
        lines = [f"scenario            {self.scenario}",
                 f"speeds              {self.rows[0]['speed_kmh']:g}-"
                 f"{self.rows[-1]['speed_kmh']:g} km/h ({len(self.rows)} points)"]
        if lin["speed_kmh"] is not None:
            lines.append(f"linear critical     {lin['speed_kmh']:.1f} km/h (least-damped "
                         f"{lin['mode']} mode crosses zero damping at "
                         f"{lin['frequency_hz']:.2f} Hz)")
        elif lin["status"] == "stable":
            lines.append(f"linear critical     none: stable up to {lin['bracket'][0]:g} km/h")
        else:
            lines.append(f"linear critical     none: unstable already at "
                         f"{lin['bracket'][1]:g} km/h")
        track = [r for r in self.rows if math.isfinite(r.get("track_max_real_1_per_s",
                                                              math.nan))]
        if track:  # the elastic track's modes, apart from the vehicle's (see _linear_row)
            w = max(track, key=lambda r: r["track_max_real_1_per_s"])
            verdict = ("UNSTABLE (a track or contact-model defect, not the vehicle's "
                       "critical speed)" if w["track_max_real_1_per_s"] >= 0 else "damped")
            lines.append(f"track modes         {verdict}: largest real part "
                         f"{w['track_max_real_1_per_s']:+.3g} 1/s at "
                         f"{w['track_max_real_frequency_hz']:.0f} Hz ({w['speed_kmh']:g} km/h)")
        if nl is not None:
            if nl["speed_kmh"] is not None and nl["bracket"][0] is None:
                lines.append(f"non-linear critical <= {nl['speed_kmh']:.1f} km/h (a limit "
                             f"cycle already at the lowest speed swept: extend --speeds down)")
            elif nl["speed_kmh"] is not None:
                lines.append(f"non-linear critical {nl['speed_kmh']:.1f} km/h (lowest speed "
                             f"with a sustained limit cycle, {nl['branch']} sweep)")
            else:
                lines.append("non-linear critical none: no sustained limit cycle in the range")
            if on is not None and on["speed_kmh"] is not None:
                lines.append(f"onset (small dist.) {on['speed_kmh']:.1f} km/h (a "
                             f"{self.settings.get('disturbance_mm', '?')} mm disturbance "
                             f"grows from here)")
            off = [f"{r['speed_kmh']:g}" for r in self.rows
                   if r.get("off_rail_up") or r.get("off_rail_down")]
            if off:
                lines.append(f"off the rail        at {', '.join(off)} km/h (|y| > "
                             f"{OFF_RAIL_M * 1e3:g} mm: counted as limit cycles)")
            short = unresolved_runs(self.rows)
            if short:
                dur = self.settings.get("duration_s")
                need = max(t for _, _, t in short)
                lines.append(
                    f"too short           {len(short)} run(s) not judged, "
                    + ", ".join(f"{sp:g} km/h {b} (1/|growth| {_seconds(t)})"
                                for sp, b, t in short)
                    + f": longer than the {dur:g} s runs; no evidence either way (--duration "
                    + (f">= {math.ceil(need):g}" if math.isfinite(need) and need < 600
                       else "longer") + ", or speeds further from the critical speed)")
            lines.append(f"bifurcation         {self.case}")
            if lin["speed_kmh"] is not None and nl["speed_kmh"] is not None:
                d = (nl["speed_kmh"] - lin["speed_kmh"]) / lin["speed_kmh"]
                lines.append(f"difference          {100 * d:+.1f} % (non-linear vs linear)")
        lines.append("")
        head = (f"{'km/h':>7} {'zeta_min':>9} {'f [Hz]':>7} {'mode':>12} {'max Re':>8} "
                f"{'zeta_hunt':>9} {'f_hunt':>7}")
        if nl is not None:
            head += f" {'A_up mm':>8} {'A_down mm':>9}"
        lines.append(head)
        for r in self.rows:
            s = (f"{r['speed_kmh']:7.1f} {r['least_damping_ratio']:9.4f} "
                 f"{r['frequency_hz']:7.2f} {r['mode']:>12} {r['max_real_1_per_s']:8.3f} "
                 f"{r['hunting_damping_ratio']:9.4f} {r['hunting_frequency_hz']:7.2f}")
            if nl is not None:
                s += (f" {_amp(r.get('amplitude_up_mm')):>8}"
                      f" {_amp(r.get('amplitude_down_mm')):>9}")
            lines.append(s)
        return "\n".join(lines)

    def plot(self, path) -> Path:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        v = np.array([r["speed_kmh"] for r in self.rows])
        n_ax = 2 if self.nonlinear is not None else 1
        fig, axes = plt.subplots(n_ax, 1, figsize=(8, 3.6 * n_ax), sharex=True, squeeze=False)
        ax = axes[0, 0]
        ax.plot(v, [r["least_damping_ratio"] for r in self.rows], "o-", ms=3,
                label="least-damped lateral mode")
        ax.plot(v, [r["hunting_damping_ratio"] for r in self.rows], "s--", ms=3,
                label="running-gear (bogie/wheelset) mode")
        ax.axhline(0.0, color="k", lw=0.8)
        if self.linear["speed_kmh"] is not None:
            ax.axvline(self.linear["speed_kmh"], color="r", lw=0.8, ls=":",
                       label=f"linear critical {self.linear['speed_kmh']:.0f} km/h")
        ax.set_ylabel("damping ratio [-]")
        ax.set_title(f"hunting stability: {self.scenario}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        if self.nonlinear is not None:
            ax = axes[1, 0]

            def amp(key):
                a = np.array([r.get(key, np.nan) for r in self.rows], float)
                return np.where(np.isfinite(a), a, np.nan)

            ax.plot(v, amp("amplitude_up_mm"), "^-", ms=4,
                    label="upward: from a small disturbance")
            ax.plot(v, amp("amplitude_down_mm"), "v-", ms=4,
                    label="downward: from the limit cycle")
            off = [r["speed_kmh"] for r in self.rows
                   if r.get("off_rail_up") or r.get("off_rail_down")]
            if off:
                ax.plot(off, np.full(len(off), OFF_RAIL_M * 1e3), "rx", label="off the rail")
            if self.nonlinear["speed_kmh"] is not None:
                ax.axvline(self.nonlinear["speed_kmh"], color="m", lw=0.8, ls=":",
                           label=f"non-linear critical {self.nonlinear['speed_kmh']:.0f} km/h")
            if self.linear["speed_kmh"] is not None:
                ax.axvline(self.linear["speed_kmh"], color="r", lw=0.8, ls=":")
            ax.set_ylabel("wheelset max |y| [mm]")
            ax.set_title(f"bifurcation diagram ({self.case}; max over the wheelsets, "
                         f"last {self.settings.get('window_s', 1.0):g} s of each run)",
                         fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        axes[-1, 0].set_xlabel("speed [km/h]")
        fig.tight_layout()
        path = Path(path)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return path


def _amp(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "off rail"
    return f"{x:.3f}"


def _fmt(x):
    if isinstance(x, (bool, str)):
        return x
    if x is None:
        return ""
    return f"{x:.6g}"


def classify(linear: dict, nonlinear: dict | None, rows: list[dict],
             duration_s: float | None = None) -> str:
    """``subcritical`` when the diagram shows hysteresis (at some speed the small
    disturbance decays while the limit cycle followed downwards persists) or the lowest
    limit cycle lies more than 3 % below the linear critical speed; ``supercritical`` when
    there is a limit cycle, neither holds and the limit cycle was followed down on the rail;
    ``none`` without a limit cycle. Only runs long enough to judge (``resolved_*``,
    :func:`_resolved`) count as evidence; where the others could decide it (no hysteresis
    seen among the judged runs) the verdict is ``undetermined (runs too short ...)``: a
    supercritical verdict claims that no speed shows hysteresis, which an unjudged run
    cannot support."""
    if nonlinear is None:
        return "undetermined"

    def judged(r, b):
        return r.get(f"resolved_{b}", True)

    hysteresis = any(r.get("sustained_down") and judged(r, "down") and judged(r, "up")
                     and not r.get("grows_up") and not r.get("sustained_up") for r in rows)
    vl = linear.get("speed_kmh")
    below = (nonlinear["speed_kmh"] is not None and vl is not None
             and nonlinear["speed_kmh"] < 0.97 * vl)
    if hysteresis or below:
        return "subcritical"
    short = unresolved_runs(rows)
    if short:
        worst = max(t for _, _, t in short)
        return (f"undetermined (runs too short to judge at "
                f"{', '.join(sorted({f'{s:g}' for s, _, _ in short}, key=float))} km/h: "
                f"growth time constant up to {_seconds(worst)} against "
                f"{f'{duration_s:g} s' if duration_s else 'the'} runs)")
    if nonlinear["speed_kmh"] is None:
        return "none"
    followed = [r for r in rows if r.get("amplitude_down_mm") is not None
                and math.isfinite(r["amplitude_down_mm"])]
    if not followed or any(r.get("off_rail_down") for r in rows):
        return "undetermined (the limit cycle could not be followed down on the rail)"
    return "supercritical"


def _seconds(t: float) -> str:
    return "infinite" if not math.isfinite(t) else f"{t:.3g} s"


def hunting_analysis(scenario=DEFAULT_SCENARIO, speeds="200:600:20",
                     overrides: dict | None = None, nonlinear: bool = True,
                     progress=None, **nonlinear_kw) -> HuntingResult:
    """Both analyses over ``speeds``; ``nonlinear_kw`` go to :func:`nonlinear_sweep`.

    ``progress``: a callable given a line as each step ends, "hunting: <step> ... <s> s"
    (one per speed of the eigen analysis and of the downward sweep, one per simulated
    second of the upward batch, one per bisection trial); ``vtgym hunting`` prints them to
    stderr. None (the default): silent."""
    v = _as_speeds(speeds)
    if nonlinear:
        _check_run_settings(**nonlinear_kw)
    done = _as_progress(progress)
    cfg, contact = _hunting_setup(scenario, overrides, keep_lateral_defects=False)
    model = _build_model(cfg, contact=contact)
    done("model built")
    rows = linear_stability(speeds=v, model=model, progress=done)
    lin = critical_speed_linear(rows=rows, model=model)
    done("linear critical speed refined")
    nl = onset = None
    settings = {}
    if nonlinear:
        same = cfg == _hunting_setup(scenario, overrides)[0]  # no lateral defects: reuse it
        res = nonlinear_sweep(scenario, v, overrides, _model=model if same else None,
                              progress=done, **nonlinear_kw)
        nl, onset, settings = res["critical"], res["onset"], res["settings"]
        for r, rn in zip(rows, res["rows"], strict=True):
            r.update({k: val for k, val in rn.items() if k != "speed_kmh"})
    name = scenario if isinstance(scenario, str) else getattr(scenario, "name", "custom")
    return HuntingResult(str(name), rows, lin, nl, onset, settings)
