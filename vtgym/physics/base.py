"""The coupled-model interface every physics model implements, and the shared machinery.

A *model* (the physics layer, dm_control's ``Physics``) owns a batch of ``n_envs``
independent runs of one vehicle on one track, their state arrays shaped
``(n_envs, n_dof)`` and the compiled kernel that advances them. It declares its layout by
name, so that the task (rewards, observations), the envs, ``simulate()``, the CLI, the
renderer and the benchmark never use an index they have not looked up:

* ``dof_names``: the generalised coordinates (vehicle first);
* ``channels``: a :class:`ChannelLayout` of the recorded signals (name, shape, unit, sign
  convention); each kernel module derives its channel offsets from it;
* ``actuators``: :class:`Actuator` specs, in the order of the action vector;
* ``sensors``: :class:`Sensor` specs (channel element and the scale that makes it order
  one), the observations a real vehicle could measure;
* ``estimated_velocities``: accelerometer channels a vehicle integrates (leaky) into
  absolute-velocity estimates;
* ``RANDOMISABLE``: the vehicle parameters that may be set per run.

:class:`CoupledModel` implements what every model shares on top of two routines a model
provides, ``accelerations`` (the kernel's force routine at one state) and
``_static_guess`` (a start point for Newton): static equilibrium (chord Newton with
step shortening at the contact springs), Jacobians, linearisation, natural modes and the
explicit step's stability check, per-run state snapshots. Its stepping: a model gives its
batch kernel's arguments (``_kernel_args``) and its kernels module registers the serial
and parallel batch kernels (:func:`vtgym.physics.bundle.register_batch_kernels`); ``step``
and the env's one compiled control step then run them on the bundled arguments.
"""

from __future__ import annotations

import copy
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ..arrays import as_whole_number, check_state_array, describe_value
from ..config import ConfigError, ScenarioConfig
from ..runtime import KernelCall, single_blas_thread
from .bundle import BundleSlot, run_bundled, run_bundled_parallel
from .integrator import modal_stability, stable_omega_dt

# check_time_step_at_construction's results, per model structure (this process), with
# the static solver's state the check leaves behind
_STABILITY_CACHE: dict = {}
_STATICS_STATE = ("_static_jacobian", "_static_lu", "_static_contact_kc", "_static_key")


def _groups(runs, by):
    """Runs grouped by ``by(run)`` (one kernel call per group), in first-seen order."""
    out = {}
    for b in runs:
        out.setdefault(by(b), []).append(b)
    return out.items()

__all__ = ["Channel", "ChannelLayout", "Actuator", "Sensor", "CoupledModel",
           "StaticEquilibriumError", "UnstableTimeStepError"]


# Sensor scales shared by the models (SI value / scale is of order one on the default
# scenarios): car-body and bogie accelerations, secondary strokes and their rates, the
# estimated absolute velocities.
ACC_CARBODY_SCALE = 0.2  # m/s^2
ACC_BOGIE_SCALE = 2.0  # m/s^2
STROKE_SCALE = 0.005  # m, from static equilibrium
STROKE_RATE_SCALE = 0.05  # m/s
VELOCITY_SCALE = 0.02  # m/s


class StaticEquilibriumError(ConfigError):
    """The static solve found no finite equilibrium (parameters no vehicle can have, a
    wheel off the rail at the start)."""


class UnstableTimeStepError(ConfigError):
    """The requested time step exceeds the stability limit of the assembled model."""


# --------------------------------------------------------------------------- layout
@dataclass(frozen=True)
class Channel:
    """A recorded signal: ``shape`` () for a scalar, (k,) or (k, m) for a group."""

    name: str
    shape: tuple = ()
    unit: str = ""
    doc: str = ""
    saved: bool = True  # written to result arrays / .npz (False: privileged extras)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1


class ChannelLayout:
    """Flat layout of a model's recorded channels: every channel's offset by name.

    The kernels write one flat row of ``size`` floats per recorded sample; this object is
    the only place that knows where each signal sits in it.
    """

    def __init__(self, channels):
        self.channels: tuple[Channel, ...] = tuple(channels)
        self._offset: dict[str, int] = {}
        self._by_name: dict[str, Channel] = {}
        n = 0
        for ch in self.channels:
            if ch.name in self._offset:
                raise ValueError(f"duplicate channel name {ch.name!r}")
            self._offset[ch.name] = n
            self._by_name[ch.name] = ch
            n += ch.size
        self.size = n
        # indices() per tuple of names: a controller's measurement asks the same ones at
        # every control step of every run
        self._indices: dict[tuple, np.ndarray] = {}

    def __contains__(self, name) -> bool:
        return name in self._offset

    def __iter__(self):
        return iter(self.channels)

    def __getitem__(self, name) -> Channel:
        return self._by_name[self._check(name)]

    def _check(self, name):
        if name not in self._offset:
            raise KeyError(f"no channel {name!r}; channels: {', '.join(self._offset)}")
        return name

    def offset(self, name: str) -> int:
        """Index of the channel's first element in the flat row."""
        return self._offset[self._check(name)]

    def slice(self, name: str) -> slice:
        o = self.offset(name)
        return slice(o, o + self[name].size)

    def index(self, name: str, *element) -> int:
        """Flat index of one element of a channel (``index("bogie_acc", 1)``)."""
        ch = self[name]
        if not element:
            if ch.shape:
                raise ValueError(f"channel {name!r} has shape {ch.shape}: name the element")
            return self.offset(name)
        flat = int(np.ravel_multi_index(element, ch.shape))
        return self.offset(name) + flat

    def indices(self, *names: str) -> np.ndarray:
        """Flat indices of every element of the named channels, in order (int64 array;
        computed once per tuple of names, a copy returned)."""
        got = self._indices.get(names)
        if got is None:
            out = []
            for n in names:
                s = self.slice(n)
                out.extend(range(s.start, s.stop))
            got = np.array(out, dtype=np.int64)
            got.flags.writeable = False
            self._indices[names] = got
        return got.copy()

    def extract(self, rows: np.ndarray, name: str) -> np.ndarray:
        """One channel from recorded rows ``(..., size)`` as ``(..., *shape)``."""
        ch = self[name]
        return rows[..., self.slice(name)].reshape(rows.shape[:-1] + ch.shape)

    def flat_names(self) -> list[str]:
        """A name per flat element (``bogie_acc_0``, ``bogie_acc_1``...)."""
        names = []
        for ch in self.channels:
            if not ch.shape:
                names.append(ch.name)
            else:
                names.extend(f"{ch.name}_{'_'.join(map(str, ix))}"
                             for ix in np.ndindex(*ch.shape))
        return names


@dataclass(frozen=True)
class Actuator:
    """A force actuator of the model (one element of the action vector).

    ``velocity_estimate``: the estimated absolute velocity (a name in the model's
    ``estimated_velocities``) a skyhook on this actuator feeds back; ``group``: the
    actuators' family (``lateral``, ``vertical``) that controllers and reports address
    together (:meth:`CoupledModel.actuator_group`).
    """

    name: str
    doc: str = ""
    velocity_estimate: str | None = None
    group: str = ""


@dataclass(frozen=True)
class Sensor:
    """An observation: ``channel``'s element ``element`` divided by ``scale``."""

    name: str
    channel: str
    element: tuple = ()
    scale: float = 1.0
    unit: str = ""


# --------------------------------------------------------------------------- model
def _num_threads() -> int:
    """numba's thread count (at least 2: a batch below that runs serially anyway)."""
    import numba

    return max(2, numba.get_num_threads())


class CoupledModel:
    """Base of the coupled vehicle-track models (see the module doc).

    A subclass sets the class attributes ``name``, ``channels``, ``actuators``,
    ``sensors``, ``estimated_velocities``, ``RANDOMISABLE`` and, in ``__init__``,
    ``self.dof_names``, ``self.n_dof``, ``self.mass`` (diagonal generalised masses), the
    state arrays (:attr:`STATE_ARRAYS`) and ``self.dt``; it implements the methods below
    that raise ``NotImplementedError`` here (:meth:`accelerations`, :meth:`_static_guess`,
    :meth:`contact_compressions`, :meth:`reset`, :meth:`set_excitation`,
    :meth:`set_vehicle`, :meth:`static_wheel_forces`, :meth:`nominal_wheel_loads`,
    :meth:`privileged_state`, :meth:`describe`) and gives its kernels (:attr:`KERNELS`) to
    :meth:`step`. What a model may do beyond that it declares by the capability attributes
    (``supports_curves``, ``supports_profile_lead``, ``has_contact_variants``), each with
    its default here.
    """

    name: str = ""
    channels: ChannelLayout = ChannelLayout(())
    actuators: tuple[Actuator, ...] = ()
    sensors: tuple[Sensor, ...] = ()
    estimated_velocities: tuple[Sensor, ...] = ()
    RANDOMISABLE: dict = {}
    # the per-run arrays (first axis = run) that determine a run's future
    STATE_ARRAYS: tuple[str, ...] = ()
    # the compiled kernels a first run compiles (for the "compiling" notice)
    KERNELS: tuple = ()

    scenario: ScenarioConfig
    n_envs: int
    n_dof: int
    mass: np.ndarray
    dt: float
    stability: dict | None = None

    # capabilities, with their defaults (a model that has one says so)
    supports_curves: bool = False  # runs a scenario's curve (ScenarioConfig.curve)
    # its run plan may set the profile's lead (the excitation ahead of the first wheel)
    supports_profile_lead: bool = False
    # several wheel-rail pairs per batch (set_contact_variants; EnvConfig.contact_choices)
    has_contact_variants: bool = False
    damper_force: np.ndarray | None = None  # per-run damper states, if it has dampers
    creep_state: np.ndarray | None = None  # per-run creep-force states, if relaxed

    # ------------------------------------------------------------------ what a model gives
    def reset(self, envs=None, **kw) -> None:
        """Every run (or the runs ``envs``) at its static equilibrium."""
        raise NotImplementedError(f"{type(self).__name__}.reset")

    def set_excitation(self, cfg: ScenarioConfig, seed, **kw) -> None:
        """A run's rail irregularity and defects from a scenario and a seed."""
        raise NotImplementedError(f"{type(self).__name__}.set_excitation")

    def set_vehicle(self, env: int, **values) -> None:
        """A run's vehicle parameters (domain randomisation: :attr:`RANDOMISABLE`)."""
        raise NotImplementedError(f"{type(self).__name__}.set_vehicle")

    def static_wheel_forces(self, x_lead: float = 0.0, **kw) -> np.ndarray:
        """The static wheel-rail forces (N) at the equilibrium at ``x_lead``."""
        raise NotImplementedError(f"{type(self).__name__}.static_wheel_forces")

    def nominal_wheel_loads(self, env: int = 0) -> np.ndarray:
        """Run ``env``'s nominal static wheel loads P0 (N): what the indices divide by."""
        raise NotImplementedError(f"{type(self).__name__}.nominal_wheel_loads")

    def privileged_state(self, envs):
        """The simulator's state a privileged observation reads (EnvConfig.privileged_obs)."""
        raise NotImplementedError(f"{type(self).__name__}.privileged_state")

    def describe(self) -> dict:
        """The model's facts for a run's metadata: ``model`` (its name), ``n_dof``, ..."""
        raise NotImplementedError(f"{type(self).__name__}.describe")

    def mass_of(self, env: int = 0) -> np.ndarray:
        """Run ``env``'s diagonal generalised masses (a model whose masses differ per run
        overrides this)."""
        return self.mass

    def advance_profile_window(self) -> bool:
        """Move a finite profile window on with the vehicle, if the model keeps one; True
        when it moved (the default: no window)."""
        return False

    @property
    def n_actuators(self) -> int:
        return len(self.actuators)

    @property
    def actuator_names(self) -> list[str]:
        return [a.name for a in self.actuators]

    # ------------------------------------------------------------------ to implement
    def accelerations(self, X, V, x_lead, u=None, env: int = 0, out=None, out_P=None):
        raise NotImplementedError

    def contact_compressions(self, X, x_lead, env: int = 0) -> np.ndarray:
        """Contact-spring compressions (m) at a state (Newton shortens steps that would
        open a contact, where the contact stiffness vanishes)."""
        raise NotImplementedError

    def _static_guess(self, x_lead: float, env: int) -> tuple[np.ndarray, float]:
        """(start state for the static Newton solve, a force scale for its tolerance)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ shared
    def forces(self, X, V, x_lead, u=None, env: int = 0, out_P=None):
        """Generalised forces M*A at one state of run ``env`` (statics, linearisation)."""
        A = np.zeros(self.n_dof)
        self.accelerations(X, V, x_lead, u, env, A, out_P)
        return A * self.mass

    def at_static_position(self, what: str, x_lead: float, env: int, compute):
        """``compute()``, kept while a static solve runs for the position (``x_lead``, run
        ``env``) it solves at, under ``what``: its iterations ask again and again for the
        same quantities under the wheels (rail mode shapes, irregularity: ~40 us each from
        Python). Outside a solve it is computed every time. The value is shared: callers
        must not modify it."""
        memo = self.__dict__.get("_static_memo")
        if memo is None:
            return compute()
        key = (what, float(x_lead), int(env))
        value = memo.get(key)
        if value is None:
            value = memo[key] = compute()
        return value

    def static_equilibrium(self, x_lead: float = 0.0, env: int = 0,
                           max_iter: int = 60) -> np.ndarray:
        """Static equilibrium under gravity (Newton on the full non-linear model).

        The model's start guess puts every wheel on its rail, pressed in by its static
        contact compression; steps are shortened where they would lift a wheel off (the
        contact stiffness vanishes there). The Jacobian of the first solve is reused (chord
        iterations: the model is linear but for its contact springs and support gaps) and
        refreshed when progress stalls.
        """
        # the memo of at_static_position: set in __dict__ (an attribute set would drop the
        # model's bundled kernel arguments), gone when the solve ends
        self.__dict__["_static_memo"] = {}
        try:
            # an absurd per-run vehicle (a mass of 1e300 kg) makes the Jacobian non-finite:
            # no numpy warning on the way, one error that says what to check at the end
            with np.errstate(all="ignore"), warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                X = self._solve_statics(x_lead, env, max_iter)
            if not np.isfinite(X).all():
                raise FloatingPointError("the solution is not finite")
            for w in caught:  # a solve that converged: its warnings, as they were
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            return X
        except ConfigError:
            raise
        except (ArithmeticError, np.linalg.LinAlgError, ValueError, RuntimeError) as exc:
            raise StaticEquilibriumError(
                f"no static equilibrium for run {env} at x_lead = {x_lead:g} m ({exc}); "
                f"check the run's vehicle parameters (set_vehicle, reset option 'vehicle', "
                f"vehicle_ranges) and the scenario's contact and track") from None
        finally:
            self.__dict__.pop("_static_memo", None)

    def _solve_statics(self, x_lead: float, env: int, max_iter: int) -> np.ndarray:
        X, scale = self._static_guess(x_lead, env)
        zero_v = np.zeros(self.n_dof)
        free = self.static_dofs
        J = getattr(self, "_static_jacobian", None)
        lu = getattr(self, "_static_lu", None)
        last_res = math.inf
        for it in range(max_iter):
            F = self.forces(X, zero_v, x_lead, env=env)
            if np.abs(F[free]).max() < 1e-9 * scale:
                break
            if J is None or (it > 0 and np.abs(F[free]).max() > 0.5 * last_res):
                J = self.jacobian(X, zero_v, x_lead, env)
                lu = scipy.linalg.lu_factor(J[np.ix_(free, free)])
                self._static_jacobian, self._static_lu = J, lu
                c = self.static_contact_update(X, x_lead, env)
                self._static_contact_kc = None if c is None else c[1]
            last_res = np.abs(F[free]).max()
            dX = np.zeros(self.n_dof)
            dX[free] = self._chord_step(lu, -F[free], X, x_lead, env, free)
            d_now = self.contact_compressions(X, x_lead, env)
            d_new = self.contact_compressions(X + dX, x_lead, env)
            lam = 1.0
            for a, b in zip(d_now, d_new, strict=True):
                if b < 0.1 * a:  # would lift (or nearly lift) this wheel: shorten the step
                    lam = min(lam, 0.9 * a / (a - b))
            X = X + lam * dX
        F = self.forces(X, zero_v, x_lead, env=env)[free]
        if np.abs(F).max() > 1e-6 * scale:
            raise RuntimeError(f"static equilibrium did not converge (residual "
                               f"{np.abs(F).max():g} N); is a wheel off the rail at the start?")
        return X

    def static_contact_update(self, X, x_lead: float, env: int = 0):
        """(U (n_dof, k), kc (k,)): the contact springs' share of dF/dX at X is
        -sum_i kc_i u_i u_i^T (u_i = U[:, i], a spring's compression per DOF), or None
        (the chord iterations then use the stored Jacobian as it is)."""
        return None

    def _chord_step(self, lu, rhs, X, x_lead, env, free):
        """A chord-Newton step: the stored Jacobian (LU of its free block), corrected for
        the contact springs' stiffness at X by a rank-k Woodbury update when the model
        gives it (the Hertz springs stiffen with the load: without the correction the
        chord iterations converge only linearly, ~4x per iteration on the vertical model)."""
        kc_J = getattr(self, "_static_contact_kc", None)
        c = None if kc_J is None else self.static_contact_update(X, x_lead, env)
        if c is None:
            return scipy.linalg.lu_solve(lu, rhs)
        U, kc = c
        d = kc_J - kc  # J(X) ~ J + U diag(d) U^T: the stored J carries -kc_J u u^T
        Uf = U[free]
        y = scipy.linalg.lu_solve(lu, rhs)
        Z = scipy.linalg.lu_solve(lu, Uf)
        small = np.eye(len(d)) + d[:, None] * (Uf.T @ Z)
        return y - Z @ np.linalg.solve(small, d * (Uf.T @ y))

    @property
    def static_dofs(self) -> np.ndarray:
        """The DOFs the static solve moves (default: all; a model leaves out those without
        static stiffness, e.g. a wheelset's spin angle)."""
        return np.arange(self.n_dof)

    def extend_profiles(self, ahead_m: float) -> float:
        """Build lazily built excitation on to ``ahead_m`` beyond every run's leading wheel;
        returns how far the runs can go before the next call is due (a model that holds
        its excitation whole: never)."""
        return math.inf

    def invalidate_statics(self) -> None:
        """Forget the chord Jacobian (after a parameter change)."""
        self._static_jacobian = None
        self._static_lu = None
        self._static_contact_kc = None

    def jacobian(self, X, V, x_lead, env: int = 0, wrt: str = "x") -> np.ndarray:
        """dF/dX (or dF/dV) by central differences; exact for the linear elements."""
        n = self.n_dof
        J = np.empty((n, n))
        base = X if wrt == "x" else V
        h = 1e-9 if wrt == "x" else 1e-6
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            if wrt == "x":
                fp = self.forces(base + e, V, x_lead, env=env)
                fm = self.forces(base - e, V, x_lead, env=env)
            else:
                fp = self.forces(X, base + e, x_lead, env=env)
                fm = self.forces(X, base - e, x_lead, env=env)
            J[:, j] = (fp - fm) / (2 * h)
        return J

    def linearise(self, x_lead: float = 0.0):
        """Mass vector, stiffness K = -dF/dX and damping C = -dF/dV at static equilibrium."""
        X = self.static_equilibrium(x_lead)
        Kmat = -self.jacobian(X, np.zeros(self.n_dof), x_lead, 0, "x")
        Cmat = -self.jacobian(X, np.zeros(self.n_dof), x_lead, 0, "v")
        Kmat = 0.5 * (Kmat + Kmat.T)
        Cmat = 0.5 * (Cmat + Cmat.T)
        return self.mass.copy(), Kmat, Cmat, X

    def natural_modes(self, x_lead: float = 0.0, n_highest: int | None = None):
        """Undamped natural frequencies (rad/s), mass-normalised modes and modal damping
        ratios of the model linearised about its static equilibrium."""
        m, Kmat, Cmat, _ = self.linearise(x_lead)
        s = 1.0 / np.sqrt(m)
        Kn = Kmat * s[:, None] * s[None, :]
        Cn = Cmat * s[:, None] * s[None, :]
        if n_highest is None or self.n_dof <= 1500:
            w2, vecs = scipy.linalg.eigh(Kn)
        else:
            w2, vecs = scipy.sparse.linalg.eigsh(Kn, k=n_highest, which="LA")
        w2 = np.maximum(w2, 0.0)
        omega = np.sqrt(w2)
        zeta = np.einsum("ik,ij,jk->k", vecs, Cn, vecs) / np.maximum(2 * omega, 1e-30)
        return omega, vecs * s[:, None], zeta

    def check_time_step_at_construction(self) -> dict:
        """:meth:`check_time_step` at ``numerics.dt_s`` for a model just built from its
        scenario, remembered per process: the linearised model depends only on the
        scenario's structure (vehicle, track, contact, numerics, speed, curve: not its
        excitation, duration or controller) and the distance it covers, so a benchmark's
        runs on one scenario pay the eigen-analysis (~70 ms) once. A model changed after
        construction (``set_vehicle``) checks anew with :meth:`check_time_step`."""
        import json

        cfg = self.scenario.to_dict()
        structure = {k: v for k, v in cfg.items()
                     if k not in ("excitation", "duration_s", "control", "name")}
        key = json.dumps([type(self).__name__, float(getattr(self, "distance_m", 0.0)),
                          structure], sort_keys=True, default=str)
        hit = _STABILITY_CACHE.get(key)
        if hit is None:
            info = self.check_time_step(self.dt)  # raises for an unstable step: not kept
            if len(_STABILITY_CACHE) >= 64:
                _STABILITY_CACHE.pop(next(iter(_STABILITY_CACHE)))
            # with the static solver's state the check's linearisation left (its chord
            # Jacobian): a model built from the cache starts its statics where a checked
            # one does, so its results are the same to the last bit
            _STABILITY_CACHE[key] = (info, {a: copy.deepcopy(getattr(self, a, None))
                                            for a in _STATICS_STATE})
            return dict(info)
        info, statics = hit
        for a, v in statics.items():
            setattr(self, a, copy.deepcopy(v))
        return dict(info)

    @single_blas_thread
    def check_time_step(self, dt: float) -> dict:
        """Refuse an unstable dt; returns omega_max, its damping ratio and the dt limit."""
        omega, _, zeta = self.natural_modes(n_highest=12)
        radius, limit = modal_stability(omega, zeta, dt)
        i_max = int(np.argmax(omega))
        info = {"omega_max_rad_s": float(omega[i_max]), "zeta_at_omega_max": float(zeta[i_max]),
                "dt_limit_s": float(limit), "spectral_radius": radius,
                "omega_dt": float(omega[i_max] * dt)}
        if radius > 1.0 + 1e-9:
            raise UnstableTimeStepError(
                f"numerics.dt_s = {dt:g} s is unstable for this model: the highest natural "
                f"frequency is {omega[i_max]:.4g} rad/s (omega*dt = {omega[i_max] * dt:.3f}; "
                f"Zhai's method needs omega*dt <= {stable_omega_dt(float(zeta[i_max])):.3f} "
                f"at zeta = {zeta[i_max]:.3f}); allowed range: 0 < dt_s <= {limit:.4g} s "
                f"(or lengthen numerics.rail_shortest_half_wavelength_m)")
        return info

    @single_blas_thread
    def state_stability(self, X, V, x_lead: float, env: int = 0, dt: float | None = None,
                        min_frequency_hz: float = 20.0) -> dict:
        """Stability of run ``env`` linearised at a state it reached (X, V at ``x_lead``):
        a curve's flange contact, which :meth:`check_time_step` (the static, centred
        position, symmetric stiffness only) does not see (issue 33).

        The first-order system [[0, I], [M^-1 dF/dX, M^-1 dF/dV]] is analysed whole (dense,
        non-symmetric: circulatory creep terms included; ~30 s for 789 DOFs):

        * ``physical``: the oscillatory eigenvalue (above ``min_frequency_hz``) with the
          largest real part: > 0 is a growing mode of the model itself, which no step
          cures; its frequency, growth rate and largest DOFs;
        * ``step``: Zhai's step at ``dt`` (default the model's) for each eigenvalue:
          an oscillatory pair by :func:`modal_stability` (omega = |lambda|, zeta =
          -Re/|lambda|), a real one (an overdamped decay at rate a) by a dt < 1; the worst
          as ``omega_dt`` against its ``limit``, with its DOFs, and ``dt_limit_s``.
        Slow modes (wheelset spin, quasi-static drift) below ``min_frequency_hz`` are left
        to ``drift`` (the largest real part among them)."""
        dt = float(self.dt if dt is None else dt)
        n = self.n_dof
        m = np.asarray(self.mass_of(env), float)
        Jx = self.jacobian(X, V, x_lead, env, "x")
        Jv = self.jacobian(X, V, x_lead, env, "v")
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = Jx / m[:, None]
        A[n:, n:] = Jv / m[:, None]
        lam, vec = scipy.linalg.eig(A)
        names = getattr(self, "dof_names", None)

        def dofs(k, count=3):
            w = np.abs(vec[:n, k]) * np.sqrt(m)
            return [str(names[i]) if names is not None else int(i)
                    for i in np.argsort(-w)[:count]]

        om = np.abs(lam)
        osc = np.abs(lam.imag) > 2 * np.pi * min_frequency_hz
        out = {"dt_s": dt}
        if osc.any():
            k = int(np.flatnonzero(osc)[np.argmax(lam.real[osc])])
            out["physical"] = {"growth_1_per_s": float(lam[k].real),
                               "frequency_hz": float(abs(lam[k].imag) / (2 * np.pi)),
                               "dofs": dofs(k)}
        slow = ~osc & (om < 2 * np.pi * min_frequency_hz)
        out["drift_1_per_s"] = float(lam.real[slow].max()) if slow.any() else 0.0
        fast = ~slow & (om > 0)
        real = fast & ~osc
        zeta = np.clip(-lam.real / np.maximum(om, 1e-300), 0.0, None)
        worst, k_w, limit_dt = -np.inf, None, np.inf
        for k in np.flatnonzero(fast):
            if real[k]:
                lim = 1.0  # a real decay at rate a: Zhai's step needs a dt < 1
                a = float(-lam[k].real)
                if a > 0:
                    limit_dt = min(limit_dt, lim / a)
                margin = om[k] * dt / lim
            else:
                lim = stable_omega_dt(float(zeta[k]))
                limit_dt = min(limit_dt, lim / om[k])
                margin = om[k] * dt / lim
            if margin > worst:
                worst, k_w, worst_lim = margin, int(k), lim
        if k_w is not None:
            out["step"] = {"omega_dt": float(om[k_w] * dt), "limit": float(worst_lim),
                           "zeta": float(zeta[k_w]), "real": bool(real[k_w]),
                           "dofs": dofs(k_w)}
        out["dt_limit_s"] = float(limit_dt)
        return out

    # ------------------------------------------------------------------ per-run state
    def get_state(self, b: int) -> dict:
        """Copies of everything that determines run ``b``'s future."""
        return {k: np.copy(getattr(self, k)[b]) for k in self.STATE_ARRAYS}

    # the state arrays a physics step changes (the others are set by a reset, the
    # excitation or the vehicle): what a replay of a few steps restores
    STEP_STATE: tuple = ("X", "V", "A", "Aprev", "t", "x_lead", "first", "last")

    # snapshot entries that are not arrays (e.g. what a lazily built profile is built on)
    STATE_EXTRAS: tuple = ("profile_source",)

    def get_state_keys(self, b: int) -> list[str]:
        """The keys of :meth:`get_state` (without copying the arrays)."""
        return list(self.STATE_ARRAYS) + list(self.STATE_EXTRAS)

    # state arrays a snapshot must hold finite (the others may carry NaN by design: a
    # per-run value left at the config's, a channel not recorded)
    STATE_FINITE = ("X", "V", "A", "Aprev", "t", "x_lead", "speed", "actuator_force")

    def check_run_index(self, b, who: str) -> int:
        """Run index ``b`` as an int in [0, n_envs), or a ValueError (a negative index
        would wrap round to another run)."""
        return as_whole_number(b, who, "run index", 0, self.n_envs - 1)

    def check_state(self, b: int, state, who: str = "set_state", prefix: str = "") -> None:
        """Refuse a snapshot that is not one of this model's (``get_state``): a key missing,
        an array of another shape or dtype, a non-finite dynamic state; ValueError naming
        the key (``prefix`` + key), the expected and the given."""
        if not isinstance(state, dict):
            raise ValueError(f"{who}: the state must be a dict from get_state(), got "
                             f"{describe_value(state)}")
        missing = [prefix + k for k in self.STATE_ARRAYS if k not in state]
        if missing:
            raise ValueError(f"{who}: the state lacks {', '.join(missing)} (take it from "
                             f"get_state())")
        for k in self.STATE_ARRAYS:
            check_state_array(state[k], getattr(self, k)[b], who, prefix + k,
                              finite=k in self.STATE_FINITE)

    def set_state(self, b: int, state: dict) -> None:
        b = self.check_run_index(b, f"{type(self).__name__}.set_state")
        self.check_state(b, state, f"{type(self).__name__}.set_state")
        for k in self.STATE_ARRAYS:
            getattr(self, k)[b] = state[k]
        self.invalidate_statics()

    # ------------------------------------------------------------------ stepping
    def _batch_state(self):
        """The model's whole batch as its kernel's state tuple."""
        raise NotImplementedError

    def _kernel_args(self) -> tuple:
        """The model's whole batch as its kernel's arguments after ``n_steps, decimation``
        and before ``rec``: (dt, state, vehicle, geometry or contact, track, excitation)."""
        raise NotImplementedError

    # Attribute sets that leave the kernel's arguments as they are; any other set on the
    # model drops its bundled arguments (vtgym.physics.bundle), rebuilt on the next step.
    _UNBUNDLED = frozenset({"_kernel_calls", "_args_slot", "_preroll_cache"})

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name not in self._UNBUNDLED:
            slot = self.__dict__.get("_args_slot")
            if slot is not None:
                slot.clear()

    def args_bundle(self):
        """The model's kernel arguments (:meth:`_kernel_args`) bundled for compiled callers
        (:class:`vtgym.physics.bundle.ArgBundle`): valid until the model rebinds one of
        them, after which this returns a new one."""
        slot = self.__dict__.get("_args_slot")
        if slot is None:
            slot = self._args_slot = BundleSlot()
        return slot.get(self._kernel_args)

    def parallel_for(self, n_runs: int) -> bool:
        """Whether a batch of ``n_runs`` runs goes over threads (:meth:`_pick_kernel`); when
        it does, numba's threads have been started (vtgym.physics.bundle)."""
        if n_runs < 2:
            return False
        from ..runtime import parallel_allowed

        return n_runs >= _num_threads() and parallel_allowed()

    def _run_own(self, n_steps: int, decimation: int, track_every: int,
                 rec: np.ndarray) -> None:
        """The batch kernel on the model's own runs, through its bundled arguments: one
        compiled call that unboxes a pointer, not the ~40 arrays of the arguments."""
        bundle = self.args_bundle()
        run = run_bundled_parallel if self.parallel_for(self.n_envs) else run_bundled
        self._kernel_call(run)((rec.flags.c_contiguous, bundle._type), bundle, int(n_steps),
                               int(decimation), int(track_every), rec)

    def _kernel_call(self, kernel):
        """The model's :class:`vtgym.runtime.KernelCall` of ``kernel`` (its batch kernels
        on the model's own state: argument types resolved once)."""
        calls = self.__dict__.setdefault("_kernel_calls", {})
        call = calls.get(kernel)
        if call is None:
            call = calls[kernel] = KernelCall(kernel)
        return call

    @classmethod
    def actuator_group(cls, group: str) -> np.ndarray:
        """The positions in the action vector of the actuators of ``group`` (their
        ``Actuator.group``), in the model's order; ValueError naming the groups it has."""
        idx = np.array([i for i, a in enumerate(cls.actuators) if a.group == group],
                       dtype=np.int64)
        if idx.size == 0:
            groups = sorted({a.group for a in cls.actuators if a.group})
            raise ValueError(f"model {cls.name!r} has no actuator group {group!r}; it has "
                             f"{', '.join(groups) or 'none'}")
        return idx

    @staticmethod
    def _pick_kernel(kernels, n_runs: int):
        """The parallel batch kernel, or the serial one for fewer runs than threads (no
        parallel-region launch) and in a forked child of an OpenMP process (vtgym.runtime)."""
        if n_runs < 2:  # a single run: serial whatever the threads (and no query for them)
            return kernels.run_batch_serial
        from ..runtime import parallel_allowed

        parallel = n_runs >= _num_threads() and parallel_allowed()
        return kernels.run_batch if parallel else kernels.run_batch_serial

    # channels of the track's response that a vehicle-only recording leaves NaN (a model
    # whose track channels cost noticeably more than its vehicle's names them)
    TRACK_CHANNELS: tuple = ()

    def step(self, n_steps: int, decimation: int = 0, rec: np.ndarray | None = None,
             vehicle_only: bool = False, track_every: int = 1) -> np.ndarray:
        """Advance every run by ``n_steps`` physics steps with the current
        ``actuator_force``. With ``decimation > 0`` every ``decimation``-th step's channels
        are written into ``rec`` (allocated if None: (n_envs, n_steps // decimation,
        channels.size)); ``vehicle_only``: the model's ``TRACK_CHANNELS`` left NaN there
        (what a task that needs only the vehicle's channels asks for); ``track_every`` k:
        the track's channels only on the rows of steps (counted from 1 in this call) that
        are multiples of k, NaN on the others (what ``vtgym.simulate`` asks for when it
        keeps every k-th row of a physics-rate buffer; a model whose track channels cost
        nothing extra may record them everywhere). The last state's channels are always in
        ``self.last``, all of them."""
        if not (isinstance(track_every, int | np.integer) and track_every >= 1):
            raise ValueError(f"step(track_every = {track_every!r}): must be an integer >= 1 "
                             f"(vehicle_only=True for no track channels)")
        n_steps = as_whole_number(n_steps, "step", "n_steps", 0)
        decimation = as_whole_number(decimation, "step", "decimation")
        if decimation > 0:
            if rec is None:
                rec = np.zeros((self.n_envs, n_steps // decimation, self.channels.size))
            else:  # the kernels write rows 0 .. n_steps // decimation - 1 unchecked
                need = (self.n_envs, n_steps // decimation, self.channels.size)
                if not (type(rec) is np.ndarray and rec.dtype == np.float64
                        and rec.flags.writeable
                        and rec.ndim == 3 and rec.shape[0] == need[0]
                        and rec.shape[1] >= need[1] and rec.shape[2] == need[2]):
                    raise ValueError(
                        f"step: rec must be a writeable float64 array of shape "
                        f"({need[0]}, >= {need[1]}, {need[2]}), got {describe_value(rec)}")
        else:
            rec = np.zeros((self.n_envs, 0, self.channels.size))
        self._run_own(n_steps, max(int(decimation), 0), 0 if vehicle_only else track_every,
                      rec)
        return rec

    # ------------------------------------------------------------------ pre-roll
    PREROLL_CACHE_SIZE = 64
    # the runs' state the pre-roll leaves (copied back by _finish_preroll)
    PREROLL_RESULT = ("X", "V", "A", "Aprev", "first")

    def _reset_runs(self, envs, n_pre: int, quasi_static_velocity: bool) -> None:
        """Static start and pre-roll of runs ``envs`` (a model's ``reset``).

        The pre-roll runs on the flat, straight track behind the start until its last few
        steps, where the leading wheel reaches the first grid point past x = 0 (the ramp-in's
        first, tiny, irregularity). That flat part depends only on the run's vehicle, contact
        and speed, so it is computed once per model and copied (``_preroll_cache``; keys
        from the model's ``_preroll_plan``); the last steps run on the run's own excitation,
        so the start state is the one a whole pre-roll gives, bit for bit. Model hooks:
        ``_preroll_plan``, ``_static_start``, ``_preroll_batch``, ``_run_state`` and the
        state fields ``PREROLLED`` (those after the flat part) and ``PREROLL_RESULT``."""
        plan = {b: self._preroll_plan(b, n_pre, quasi_static_velocity) for b in envs}
        cache = self._preroll_cache
        start = {}  # run -> its state after the flat part (a dict of PREROLLED arrays)
        misses = []
        for b in envs:
            key = plan[b][0]
            hit = cache.get(key) if key is not None else None
            if hit is None:
                misses.append(b)
            else:
                cache.move_to_end(key)
                start[b] = hit
        if misses:
            pre = self._static_start(misses, n_pre, quasi_static_velocity)
            for n_flat, group in _groups(misses, lambda b: plan[b][1]):
                rows = [misses.index(b) for b in group]
                part = type(pre)(*(np.ascontiguousarray(f[rows]) for f in pre))
                if n_flat > 0:
                    self._run_state(n_flat, part, group)
                for j, b in enumerate(group):
                    start[b] = {name: np.copy(getattr(part, name)[j])
                                for name in self.PREROLLED}
                    key = plan[b][0]
                    if key is not None:
                        cache[key] = start[b]
                        if len(cache) > self.PREROLL_CACHE_SIZE:
                            cache.popitem(last=False)
        # the rest of each run's pre-roll, on its own excitation
        for n_flat, group in _groups(envs, lambda b: plan[b][1]):
            idx = np.array(group)
            pre = self._preroll_batch({name: np.array([start[b][name] for b in group])
                                       for name in self.PREROLLED}, len(group))
            for name in ("stroke_ref", "P0"):  # the statics' outputs a run keeps
                if name in self.PREROLLED:
                    getattr(self, name)[idx] = getattr(pre, name)
            self._run_state(n_pre - n_flat, pre, group)
            self._finish_preroll(pre, idx, self.PREROLL_RESULT)

    def _flat_preroll_steps(self, b: int, n_pre: int, excitation) -> int:
        """Steps of run b's pre-roll before its leading wheel can reach the first grid
        point past x = 0 (a grid step short of it: rounding margin), or 0 when its
        ``excitation`` rows (arrays over the model's grid) are not all zero up to x = 0 or
        it stands still."""
        v = float(self.speed[b])
        if v <= 0.0 or n_pre == 0:
            return 0
        i_start = int(math.floor(-self.grid_x0 / self.grid_dx))  # the last point at x <= 0
        if any(z[..., :i_start + 1].any() for z in excitation):
            return 0
        x_last = self.grid_x0 + self.grid_dx * i_start - self.grid_dx
        n_flat = int(math.floor((x_last + v * n_pre * self.dt) / (v * self.dt))) - 1
        return max(0, min(n_flat, n_pre))

    def _finish_preroll(self, pre, idx, names=("X", "V", "A", "Aprev", "first")) -> None:
        """Copy a pre-rolled state back into runs ``idx`` and restart their clocks."""
        for name in names:
            getattr(self, name)[idx] = getattr(pre, name)
        self.t[idx] = 0.0
        self.x_lead[idx] = 0.0
        self.actuator_force[idx] = 0.0
        self.last[idx] = pre.last
        self.last[idx, self.channels.offset("t")] = 0.0
        self.last[idx, self.channels.offset("x_lead")] = 0.0

    # measurement key -> the channels it holds, in order (see ``measurement``)
    MEASUREMENT: dict = {}

    def measurement(self, b: int = 0) -> dict:
        """The controller's measurement of run ``b``'s latest state (see ``vtgym.simulation``):
        time, position, speed, one array per ``MEASUREMENT`` key, and the raw channel row
        (``channels``, this model's layout)."""
        ch = self.last[b]
        L = self.channels
        out = {"t": float(ch[L.offset("t")]), "x_lead": float(ch[L.offset("x_lead")]),
               "speed": float(self.speed[b])}
        for key, names in self.MEASUREMENT.items():
            out[key] = ch[L.indices(*names)].copy()
        out["channels"] = ch.copy()
        return out
