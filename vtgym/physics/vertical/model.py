"""The vertical vehicle-track coupled model: assembly, excitation, stepping.

:class:`VerticalModel` owns the compiled kernel's inputs (parameters, track arrays, excitation
grids) and a batch of run states shaped ``(n_envs, n_dof)``. It is the physics layer only
(a :class:`~vtgym.physics.base.CoupledModel`): the scripted ``simulate`` API and the
Gymnasium envs sit on top of it and use its declared layout. Static equilibrium,
linearisation, natural modes and the time-step check are the shared base-class routines.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from ...arrays import as_finite_number
from ...config import GRAVITY_M_PER_S2, ConfigError, RigidTrackConfig, ScenarioConfig
from ...runtime import single_blas_thread
from ..base import (
    ACC_BOGIE_SCALE,
    ACC_CARBODY_SCALE,
    STROKE_RATE_SCALE,
    STROKE_SCALE,
    VELOCITY_SCALE,
    Actuator,
    CoupledModel,
    Sensor,
)
from ..bundle import run_bundled
from ..contact import hertz_coefficient
from ..folding import fold_scratch
from ..folding import lane_arrays as _lane_arrays
from ..track import (
    RAIL_BASIS_RING,
    RAIL_BASIS_SPAN,
    TrackSystem,
    build_track,
    diagonal_spans,
    fold_pad_modes,
    residual_flexibility_table,
    substructure_diagonals,
)
from . import kernels as K
from .kernels import VEHICLE_DOF_NAMES

# privileged state in the user's signs: heights up +, pitch nose up + (Zhai's beta already is)
# grid points per piece of the profile's generation (8 MB of float64 each)
PROFILE_CHUNK = 1 << 20
PRIVILEGED_SIGN = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, -1.0, -1.0, -1.0])


def _pads_each_on_one_dof(tr) -> bool:
    """Every pad rests on one substructure DOF with coefficient 1 (a sleeper)."""
    return bool(tr.n_pads and np.array_equal(np.diff(tr.pad_sub_ptr),
                                             np.ones(tr.n_pads, np.int64))
                and np.all(tr.pad_sub_coef == 1.0))


def _image_dofs(tr, fold_rows: np.ndarray) -> np.ndarray:
    """``TrackArrays.fold_image_dof``: (4, G) the substructure DOF under each group's image
    pads where every pad rests on one DOF with coefficient 1 and the pads fold in groups of
    four; (4, 0) otherwise (the kernel's general pad loops)."""
    if not _pads_each_on_one_dof(tr) or fold_rows.shape[0] == 0:
        return np.zeros((4, 0), np.int64)
    return np.ascontiguousarray(tr.pad_sub_idx[tr.pad_sub_ptr[fold_rows.T]], dtype=np.int64)


# a support's row of the support table without a defect: pad stiffness and damping,
# foundation stiffness and damping factors 1, no hanging-sleeper gap
INTACT_SUPPORT = np.array([1.0, 1.0, 1.0, 1.0, 0.0])


class VerticalModel(CoupledModel):
    """Half vehicle (10 DOF) on a discretely supported elastic track, Hertz-coupled.

    Parameters
    ----------
    scenario : ScenarioConfig
    n_envs : int
        Number of independent runs in the batch (each with its own profile and speed).
    distance_m : float, optional
        Distance the runs will cover; sizes the excitation grid and, for
        ``numerics.track_window = "fixed"``, the modelled track. Default: speed * duration.
    check_stability : bool
        Refuse a time step above the stability limit of the linearised model.
    profile_window_m : float, optional
        Hold the rail profile for only this much track (from the rear wheel on), built
        ahead as the runs go (:meth:`advance_profile_window`): a long run's profile then
        takes constant memory (an hour at 300 km/h: 2.4 MB instead of 229 MB). The values
        at every grid point are the whole profile's, bit for bit. Default: the whole run.
    profile_lead_m : float, optional
        Build each run's profile only this far ahead of its leading wheel when its
        excitation is set, and on from there as it goes (:meth:`extend_profiles`, which the
        caller runs often enough): a reset then builds ~100 m of profile, not a whole
        episode's (the env uses it). Points not yet built hold NaN, so a read ahead of the
        built part cannot pass unnoticed. The values are the whole profile's, bit for bit.
    """

    name = "vertical"
    # the runs' profile can be held as a moving window (simulate uses it for long runs)
    supports_profile_window = True
    # ... and built lazily ahead of each run (profile_lead_m; the env uses it)
    supports_profile_lead = True
    channels = K.CHANNELS
    actuators = (
        Actuator("front", "secondary, car body - front bogie; N, pushing the car body up",
                 velocity_estimate="carbody_vel_est_front", group="vertical"),
        Actuator("rear", "secondary, car body - rear bogie; N, pushing the car body up",
                 velocity_estimate="carbody_vel_est_rear", group="vertical"),
    )
    sensors = (
        Sensor("carbody_acc_centre", "carbody_acc", (), ACC_CARBODY_SCALE, "m/s^2"),
        Sensor("carbody_acc_front", "carbody_acc_front", (), ACC_CARBODY_SCALE, "m/s^2"),
        Sensor("carbody_acc_rear", "carbody_acc_rear", (), ACC_CARBODY_SCALE, "m/s^2"),
        Sensor("bogie_acc_front", "bogie_acc", (0,), ACC_BOGIE_SCALE, "m/s^2"),
        Sensor("bogie_acc_rear", "bogie_acc", (1,), ACC_BOGIE_SCALE, "m/s^2"),
        Sensor("stroke_front", "secondary_stroke", (0,), STROKE_SCALE, "m"),
        Sensor("stroke_rear", "secondary_stroke", (1,), STROKE_SCALE, "m"),
        Sensor("stroke_rate_front", "secondary_stroke_rate", (0,), STROKE_RATE_SCALE, "m/s"),
        Sensor("stroke_rate_rear", "secondary_stroke_rate", (1,), STROKE_RATE_SCALE, "m/s"),
    )
    # accelerometers a vehicle leaky-integrates into absolute velocities (scale: of the
    # velocity estimate)
    estimated_velocities = (
        Sensor("carbody_vel_est_front", "carbody_acc_front", (), VELOCITY_SCALE, "m/s"),
        Sensor("carbody_vel_est_rear", "carbody_acc_rear", (), VELOCITY_SCALE, "m/s"),
        Sensor("bogie_vel_est_front", "bogie_acc", (0,), VELOCITY_SCALE, "m/s"),
        Sensor("bogie_vel_est_rear", "bogie_acc", (1,), VELOCITY_SCALE, "m/s"),
    )
    # config name -> (parameter index, factor from the config's full-vehicle value)
    RANDOMISABLE = {"carbody_mass_kg": (K.V_MC, 0.5), "carbody_pitch_inertia_kgm2": (K.V_JC, 0.5),
                    "bogie_mass_kg": (K.V_MT, 0.5), "bogie_pitch_inertia_kgm2": (K.V_JT, 0.5),
                    "wheelset_mass_kg": (K.V_MW, 0.5), "primary_stiffness_N_per_m": (K.V_KP, 1.0),
                    "primary_damping_Ns_per_m": (K.V_CP, 1.0),
                    "secondary_stiffness_N_per_m": (K.V_KS, 1.0),
                    "secondary_damping_Ns_per_m": (K.V_CS, 1.0)}
    STATE_ARRAYS = ("X", "V", "A", "Aprev", "t", "x_lead", "speed", "first", "actuator_force",
                    "stroke_ref", "last", "z0", "profile_built", "flat_tab", "sup_tab", "veh")
    MEASUREMENT = {
        "carbody_acc": ("carbody_acc", "carbody_acc_front", "carbody_acc_rear"),
        "bogie_acc": ("bogie_acc",), "secondary_stroke": ("secondary_stroke",),
        "secondary_stroke_rate": ("secondary_stroke_rate",),
        "carbody_vel": ("carbody_vel",), "bogie_vel": ("bogie_vel",),
        "last_action": ("actuator_force",),
    }
    n_wheels = K.N_WHEELS
    vehicle_dof_names = VEHICLE_DOF_NAMES
    # what a first run compiles (the parallel batch kernel only compiles for batches)
    KERNELS = (K.accelerations, K.run_batch_serial, K.fd_jacobian, run_bundled)
    TRACK_CHANNELS = K.TRACK_CHANNELS
    privileged_sign = PRIVILEGED_SIGN

    # the set-up linear algebra on one BLAS thread: the same numbers wherever it runs
    @single_blas_thread
    def __init__(self, scenario: ScenarioConfig, n_envs: int = 1, distance_m: float | None = None,
                 check_stability: bool = True, profile_window_m: float | None = None,
                 profile_lead_m: float | None = None):
        if n_envs < 1:
            raise ConfigError(f"n_envs = {n_envs} must be >= 1")
        self.scenario = scenario
        self.n_envs = int(n_envs)
        veh = scenario.vehicle
        num = scenario.numerics
        self.dt = float(num.dt_s)
        if distance_m is None:
            distance_m = scenario.speed_m_per_s * scenario.duration_s
        self.distance_m = float(distance_m)
        self.wheel_offsets = np.array(veh.wheel_offsets_m, float)
        span = float(self.wheel_offsets[-1])
        self.span_m = span
        self._build_track(scenario)
        self._set_vehicle_parameters(veh)
        self._set_layout()
        self._set_excitation_grid(scenario, profile_window_m, profile_lead_m)
        self._set_batch_state(scenario)
        self._set_kernel_arrays(scenario)
        self.stability = None
        if check_stability:
            self.stability = self.check_time_step_at_construction()

    def _build_track(self, scenario) -> None:
        """The track system the vehicle runs on (a ring, or a span as long as the run)
        and where the leading wheel starts on it."""
        num, span = scenario.numerics, self.span_m
        if num.track_window == "ring" or isinstance(scenario.track, RigidTrackConfig):
            basis = RAIL_BASIS_RING
            target = span + num.window_clearance_m
        else:
            basis = RAIL_BASIS_SPAN
            target = span + 2 * num.fixed_track_margin_m + self.distance_m
        self.track: TrackSystem = build_track(scenario.track, target, basis,
                                              num.rail_shortest_half_wavelength_m)
        tr = self.track
        # The leading wheel starts (x = 0) at the start of a structural period: midway
        # between two supports (they sit at (i + 1/2) spacing), at a slab joint on slab
        # track. So every window and ring length puts the vehicle on the same track.
        period = tr.period_m
        if basis == RAIL_BASIS_RING:
            self.s_offset = period * round((span + 0.5 * (tr.length_m - span)) / period)
        else:
            self.s_offset = period * math.ceil((span + num.fixed_track_margin_m) / period)

    def _set_vehicle_parameters(self, veh) -> None:
        """The half vehicle's parameter vector (nominal; per run ``self.veh[b]``), the
        support spacing and the truncated rail modes' static correction."""
        scenario, tr = self.scenario, self.track
        spacing = scenario.track.support_spacing_m
        num = scenario.numerics
        self.hertz_G = hertz_coefficient(veh.wheel_radius_m, veh.tread)
        p = np.zeros(K.N_VEH_PARAMS)
        p[K.V_MC] = veh.carbody_mass_kg / 2
        p[K.V_JC] = veh.carbody_pitch_inertia_kgm2 / 2
        p[K.V_MT] = veh.bogie_mass_kg / 2
        p[K.V_JT] = veh.bogie_pitch_inertia_kgm2 / 2
        p[K.V_MW] = veh.wheelset_mass_kg / 2
        p[K.V_KP] = veh.primary_stiffness_N_per_m
        p[K.V_CP] = veh.primary_damping_Ns_per_m
        p[K.V_KS] = veh.secondary_stiffness_N_per_m
        p[K.V_CS] = veh.secondary_damping_Ns_per_m
        p[K.V_LC] = veh.half_bogie_spacing_m
        p[K.V_LT] = veh.half_wheelbase_m
        p[K.V_HERTZ] = self.hertz_G ** -1.5
        p[K.V_G] = GRAVITY_M_PER_S2
        self.vehicle_params = p  # nominal (the config's); per run: self.veh[b]
        self.veh = np.tile(p, (self.n_envs, 1))
        self.support_spacing_m = float(spacing)
        # static correction for the rail modes the window truncates (see track.py)
        self.residual_flexibility = (
            residual_flexibility_table(scenario.track, tr) if num.rail_static_correction
            else np.zeros(0))

    def _set_layout(self) -> None:
        """The state's layout: the vehicle DOFs, the rail modes, the substructure; their masses."""
        tr, p = self.track, self.vehicle_params
        self.n_modes = tr.n_modes
        self.rail_slice = slice(K.N_VEHICLE_DOF, K.N_VEHICLE_DOF + tr.n_modes)
        self.sub_slice = slice(K.N_VEHICLE_DOF + tr.n_modes,
                               K.N_VEHICLE_DOF + tr.n_modes + tr.n_sub)
        self.n_dof = K.N_VEHICLE_DOF + tr.n_modes + tr.n_sub
        self.dof_names = (list(VEHICLE_DOF_NAMES) + [f"rail_mode_{k}" for k in range(tr.n_modes)]
                          + [f"substructure_{k}" for k in range(tr.n_sub)])
        self.mass = np.concatenate([
            [p[K.V_MC], p[K.V_JC], p[K.V_MT], p[K.V_JT], p[K.V_MT], p[K.V_JT]],
            np.full(K.N_WHEELS, p[K.V_MW]), np.ones(tr.n_modes), tr.sub_mass])

    def _set_excitation_grid(self, scenario, profile_window_m, profile_lead_m) -> None:
        """The excitation grid (flat until set): the whole run's, the part held (a
        moving window), the lead a lazily built profile keeps."""
        num, span = scenario.numerics, self.span_m
        self.grid_dx = float(scenario.excitation.grid_step_m)
        preroll_m = scenario.speed_m_per_s * num.preroll_s
        # the whole run's grid: x_j = grid_origin + grid_dx j, j < n_grid_run; the model
        # holds points grid_i0 .. grid_i0 + n_grid - 1 of it (all of them without a window)
        self.grid_origin = -span - preroll_m - 1.0
        self.n_grid_run = int(math.ceil((self.distance_m + 2.0 - self.grid_origin)
                                        / self.grid_dx)) + 2
        n_grid = self.n_grid_run
        if profile_window_m is not None:
            if not (math.isfinite(profile_window_m) and profile_window_m >= 4 * span + 10.0):
                raise ConfigError(f"profile_window_m = {profile_window_m} must be at least "
                                  f"4 vehicle spans + 10 m = {4 * span + 10.0:g} m")
            n_grid = min(n_grid, int(math.ceil(profile_window_m / self.grid_dx)) + 2)
        self.n_grid = n_grid
        if profile_lead_m is not None:
            if not (math.isfinite(profile_lead_m) and profile_lead_m >= 10.0):
                raise ConfigError(f"profile_lead_m = {profile_lead_m} must be >= 10 m")
            if n_grid != self.n_grid_run:
                raise ConfigError("profile_lead_m and profile_window_m exclude each other")
        self.profile_lead_m = profile_lead_m
        # grid points of each run's profile built so far (from the held grid's start)
        self.profile_built = np.full(self.n_envs, n_grid, dtype=np.int64)
        self.grid_i0 = 0
        self.grid_x0 = self.grid_origin  # the first held point (the kernel's origin)
        self.z0 = np.zeros((self.n_envs, n_grid))  # internal: down positive
        self._profile_source = None  # what set_excitation built the profile from

    def _set_batch_state(self, scenario) -> None:
        """The runs' state, counters, scratch, statics and defects (none until set)."""
        tr, veh = self.track, scenario.vehicle
        self.X = np.zeros((self.n_envs, self.n_dof))
        self.V = np.zeros_like(self.X)
        self.A = np.zeros_like(self.X)
        self.Aprev = np.zeros_like(self.X)
        self.t = np.zeros(self.n_envs)
        self.x_lead = np.zeros(self.n_envs)
        self.speed = np.full(self.n_envs, scenario.speed_m_per_s)
        self.first = np.ones(self.n_envs, dtype=np.bool_)
        self.actuator_force = np.zeros((self.n_envs, self.n_actuators))  # N, car body up +
        self.stroke_ref = np.zeros((self.n_envs, 2))  # static secondary strokes (reported 0)
        self.last = np.zeros((self.n_envs, K.N_CHANNELS))
        self._scratch_Y = np.zeros((K.N_WHEELS, tr.n_modes))
        self._scratch_P = np.zeros(K.N_WHEELS)
        self._scratch_sup = np.full(tr.n_pads, -1, dtype=np.int64)
        self._preroll_cache = OrderedDict()  # key (_preroll_plan) -> a pre-rolled run's state
        self.invalidate_statics()
        # wheel flats and support defects: none until set
        self.flat_circ = 2 * math.pi * veh.wheel_radius_m
        self.set_wheel_flats(None)
        self.set_support_defects(0, None)

    def _set_kernel_arrays(self, scenario) -> None:
        """The kernel's track geometry and arrays (pad folding, lanes, substructure diagonals)."""
        tr = self.track
        self._geometry = K.TrackGeometry(
            self.wheel_offsets, float(self.s_offset), float(tr.length_m), int(tr.basis),
            int(tr.n_harmonics), float(tr.rail_mass_per_m), float(self.support_spacing_m),
            float(self.span_m), float(tr.period_m))
        # the pad <-> mode products folded by the supports' symmetry (numerics.pad_projection)
        self.pad_folding = fold_pad_modes(
            tr.pad_phi, tr.basis, 2 if scenario.numerics.pad_projection == "folded" else 0)
        fo = self.pad_folding
        lanes = _lane_arrays(fo)
        diagonals = substructure_diagonals(tr.n_sub, tr.elem_i, tr.elem_j, tr.elem_k, tr.elem_c)
        self._track_arrays = K.TrackArrays(
            tr.mode_omega2, tr.pad_k, tr.pad_c, tr.pad_phi, tr.pad_sub_ptr, tr.pad_sub_idx,
            tr.pad_sub_coef, 1.0 / tr.sub_mass if tr.n_sub else tr.sub_mass, tr.elem_i,
            tr.elem_j, tr.elem_k, tr.elem_c, tr.elem_owner, tr.elem_kind,
            self.residual_flexibility,
            # the pads' common stiffness and damping (a cheaper fold), when they have one
            (np.array([tr.pad_k[0], tr.pad_c[0]]) if tr.n_pads and np.all(tr.pad_k == tr.pad_k[0])
             and np.all(tr.pad_c == tr.pad_c[0]) else np.zeros(0)),
            np.ones(1) if _pads_each_on_one_dof(tr) else np.zeros(0),
            *diagonals, diagonal_spans(*diagonals),
            *lanes, _image_dofs(tr, lanes[0]))
        self._scratch_pads = fold_scratch(1, self._track_arrays.fold_idx4.shape[0],
                                          self._track_arrays.fold_block4.shape[0])

    # ------------------------------------------------------------------ kernel arguments
    def _batch_excitation(self, envs=None, n_profile: int | None = None) -> K.BatchExcitation:
        """The kernel's excitation of runs ``envs`` (None: all, as they are); ``n_profile``:
        only the first points of their profiles (a pre-roll reaches x = 0 and no further:
        copying 64 runs' whole profiles cost 1 ms a run)."""
        sel = (lambda a: a) if envs is None else (lambda a: np.ascontiguousarray(a[envs]))
        z = self.z0 if n_profile is None else self.z0[:, :n_profile]
        return K.BatchExcitation(sel(z), self.grid_x0, self.grid_dx, sel(self.flat_tab),
                                 self.flat_circ, int(self.sup_i0), sel(self.sup_tab))

    def _run_excitation(self, env: int) -> K.RunExcitation:
        return K.RunExcitation(self.z0[env], self.grid_x0, self.grid_dx, self.flat_tab[env],
                               self.flat_circ, int(self.sup_i0), self.sup_tab[env])

    # ------------------------------------------------------------------ excitation
    def set_excitation(self, cfg: ScenarioConfig, seed, profile=None, random: bool = True,
                       env: int | None = None) -> None:
        """Load a scenario's excitation: rail profile (random from ``seed``, measured,
        defects), wheel flats and support defects; ``env``: one run of the batch (None:
        all)."""
        from ...excitation import (
            check_profile_length,
            read_profile_csv,
            support_table,
            wheel_flat_tables,
        )

        exc = cfg.excitation
        if profile is None and exc.profile_file:
            profile = read_profile_csv(exc.profile_file)  # once, not per chunk
        if env is None:  # a new profile starts the window at the run's start
            self.grid_i0, self.grid_x0 = 0, self.grid_origin
        elif self.grid_i0 != 0:
            raise ValueError("set_excitation(env=...) with a moved profile window: set all "
                             "runs' excitation (env=None) instead")
        if profile is not None:  # refused before any chunk is built: the whole run's grid
            ends = self.grid_origin + self.grid_dx * np.array([0, 1, self.n_grid_run - 1])
            check_profile_length(exc, np.asarray(profile[0], float), ends)
        # in chunks: every term is a function of the absolute position (the random profile
        # too, vtgym.irregularity), so the values are bit-identical to one call, and an
        # hour-long run's grid needs no temporaries of its size
        source = (exc, cfg.vehicle.wheel_radius_m, profile, seed, random)
        n_built = self.n_grid
        if self.profile_lead_m is not None:  # the rest as the run goes (extend_profiles)
            n_built = min(self.n_grid, self._grid_index(self.profile_lead_m) + 2)
        elevation = self._build_profile(source, self.grid_i0, n_built)
        flats = wheel_flat_tables(exc, cfg.vehicle.wheel_radius_m)
        # the support table spans the whole run (small: 5 numbers per support)
        x_first = self.grid_origin
        x_last = self.grid_origin + self.grid_dx * (self.n_grid_run - 1)
        sup = support_table(exc, self.support_spacing_m, x_first - self.track.length_m,
                            x_last + self.track.length_m, self.track.kind)
        if env is None:
            self._profile_source = [source] * self.n_envs
            if n_built == self.n_grid:
                self.set_profiles(elevation, _built=n_built)
            else:
                for b in range(self.n_envs):
                    self._set_built_profile(b, elevation)
            self.set_wheel_flats(flats)
            self.set_support_defects(*(sup if sup is not None else (0, None)))
        else:
            if self._profile_source is None:
                self._profile_source = [None] * self.n_envs
            self._profile_source[env] = source
            self._set_built_profile(env, elevation)
            # one run's defects into tables sized for the batch: sized here when no run
            # had any (the other runs' rows: intact), as the spatial model does; a run
            # without them gets an intact row where the others keep theirs
            if flats is not None:
                if self.flat_tab.shape[2] != flats.shape[1]:
                    self.set_wheel_flats(np.zeros((self.n_envs,) + flats.shape))
                self.flat_tab[env] = flats
            elif self.flat_tab.shape[2]:
                self.flat_tab[env] = 0.0
            if sup is not None:
                first, table = sup
                if self.sup_tab.shape[1] != table.shape[0] or self.sup_i0 != first:
                    self.set_support_defects(first, np.broadcast_to(
                        INTACT_SUPPORT, (self.n_envs, table.shape[0], 5)))
                self.sup_tab[env] = table
            elif self.sup_tab.shape[1]:
                self.sup_tab[env] = INTACT_SUPPORT

    def _set_built_profile(self, b: int, elevation_up_m: np.ndarray) -> None:
        """Run b's profile: its first points (the rest NaN until :meth:`extend_profiles`
        builds them; only what an earlier profile had built needs clearing)."""
        n = elevation_up_m.shape[0]
        self.z0[b, :n] = -elevation_up_m
        self.z0[b, n:max(n, int(self.profile_built[b]))] = np.nan
        self.profile_built[b] = n

    def set_profiles(self, elevation_up_m: np.ndarray, _built: int | None = None) -> None:
        """Rail-top irregularity on the model's grid (``grid_x``), positive UP, per run.

        Shape (n_grid,) for all runs or (n_envs, n_grid)."""
        z = np.asarray(elevation_up_m, float)
        if z.ndim == 1:
            z = np.broadcast_to(z, self.z0.shape)
        if z.shape != self.z0.shape:
            raise ValueError(f"profile shape {z.shape} does not match the grid {self.z0.shape}")
        n = self.n_grid if _built is None else _built  # set_excitation's lazy build: NaN after
        if not np.all(np.isfinite(z[:, :n])):
            raise ValueError("profile contains NaN or infinite values")
        if _built is None:
            self._profile_source = None  # the caller's profile: nothing to build on from
        self.z0[:] = -z  # the kernel works down-positive
        self.profile_built[:] = n

    def get_state(self, b: int) -> dict:
        state = super().get_state(b)
        # what a lazily built profile is built on from
        state["profile_source"] = (None if self._profile_source is None
                                   else self._profile_source[b])
        return state

    def set_state(self, b: int, state: dict) -> None:
        super().set_state(b, state)
        if "profile_source" in state:
            if self._profile_source is None:
                self._profile_source = [None] * self.n_envs
            self._profile_source[b] = state["profile_source"]

    def _grid_index(self, x: float) -> int:
        """Index in the held grid of the first point at or beyond position x."""
        return int(math.ceil((x - self.grid_x0) / self.grid_dx))

    def extend_profiles(self, ahead_m: float) -> float:
        """Build each lazily built profile (``profile_lead_m``) on so that it covers at
        least ``ahead_m`` beyond its run's leading wheel (another ``profile_lead_m`` is built
        whenever a run gets nearer its end). Returns the smallest distance (m) a leading
        wheel can still go before a run's built profile is less than ``ahead_m`` ahead of
        it: the caller's cue for the next call."""
        if not (math.isfinite(ahead_m) and ahead_m >= 0.0):
            raise ValueError(f"extend_profiles(ahead_m = {ahead_m}): must be a finite "
                             f"distance >= 0 m")
        if self.profile_lead_m is None:
            return math.inf
        margin = math.inf
        for b in range(self.n_envs):
            built = int(self.profile_built[b])
            need = min(self.n_grid, self._grid_index(self.x_lead[b] + ahead_m) + 2)
            if built < need:
                end = min(self.n_grid, self._grid_index(self.x_lead[b] + ahead_m
                                                         + self.profile_lead_m) + 2)
                self.z0[b, built:end] = -self._build_profile(self._profile_source[b], built,
                                                             end - built)
                self.profile_built[b] = built = end
            if built < self.n_grid:
                x_built = self.grid_x0 + self.grid_dx * (built - 3)
                margin = min(margin, x_built - ahead_m - float(self.x_lead[b]))
        return margin

    def profile_ahead(self, envs, distances_m) -> np.ndarray:
        """Rail-top elevation (m, up +) at ``distances_m`` ahead of the leading wheel,
        (len(envs), len(distances_m))."""
        out = np.empty((len(envs), len(distances_m)))
        for r, b in enumerate(envs):
            out[r] = -self._on_grid(self.x_lead[b] + np.asarray(distances_m), b)
        return out

    @property
    def grid_x(self) -> np.ndarray:
        """The held excitation grid's positions (m), computed when asked (not stored: an
        hour-long run's grid is ~30 M points)."""
        return self.grid_origin + self.grid_dx * np.arange(self.grid_i0,
                                                           self.grid_i0 + self.n_grid)

    @staticmethod
    def _build_profile_on(source, x) -> np.ndarray:
        from ...excitation import build_profile

        exc, wheel_radius, profile, seed, random = source
        return build_profile(exc, x, wheel_radius, profile, seed=seed, random=random)

    def _build_profile(self, source, i0: int, n: int) -> np.ndarray:
        """Elevation (up) at run-grid points i0 .. i0 + n - 1, in chunks: every term is a
        function of the absolute position (the random profile too, vtgym.irregularity),
        so the values are bit-identical to one call, with no temporaries of a long run's
        size."""
        out = np.empty(n)
        for a in range(0, n, PROFILE_CHUNK):
            j = np.arange(i0 + a, i0 + min(n, a + PROFILE_CHUNK))
            out[a:a + j.size] = self._build_profile_on(source,
                                                       self.grid_origin + self.grid_dx * j)
        return out

    def advance_profile_window(self) -> bool:
        """Move a windowed profile on (``profile_window_m``) so it starts a vehicle span
        behind the rear wheel of the rearmost run: the held part is kept, the new part
        ahead is built from the same source (bit-identical to the whole profile). Returns
        whether it moved; a whole-run grid never does."""
        if self.n_grid == self.n_grid_run or self._profile_source is None:
            return False
        rear = float(np.min(self.x_lead)) - 2.0 * self.span_m
        i0 = min(int(math.floor((rear - self.grid_origin) / self.grid_dx)),
                 self.n_grid_run - self.n_grid)
        # move once the window's trailing half is passed (each move builds half a window),
        # or, at the run's end (where i0 stops), once the leading wheel nears its end
        window_end = self.grid_origin + self.grid_dx * (self.grid_i0 + self.n_grid - 1)
        near_end = window_end - float(np.max(self.x_lead)) < 0.25 * self.grid_dx * self.n_grid
        if i0 <= self.grid_i0 or (i0 - self.grid_i0 < self.n_grid // 2 and not near_end):
            return False
        shift = i0 - self.grid_i0
        keep = self.n_grid - shift
        self.z0[:, :keep] = self.z0[:, shift:]
        for b, source in enumerate(self._profile_source):
            self.z0[b, keep:] = -self._build_profile(source, i0 + keep, shift)
        self.grid_i0 = i0
        self.grid_x0 = self.grid_origin + self.grid_dx * i0
        return True

    def _on_grid(self, x, env: int) -> np.ndarray:
        """``np.interp(x, grid_x, z0[env])`` to the last bit, without building ``grid_x``:
        np.interp on the stretch of the grid that brackets ``x`` (the same points, as
        ``grid_x`` holds them, the same two-point formula; the grid's ends held)."""
        x = np.atleast_1d(np.asarray(x, float))
        n, x0, dx, i0 = self.n_grid, self.grid_origin, self.grid_dx, self.grid_i0
        j = np.floor((x - x0) / dx) - i0
        lo = int(min(max(j.min() - 1, 0), n - 1))
        hi = int(max(min(j.max() + 2, n - 1), lo))
        xp = x0 + dx * np.arange(i0 + lo, i0 + hi + 1)
        return np.interp(x, xp, self.z0[env, lo:hi + 1])

    def set_wheel_flats(self, tables: np.ndarray | None, circumference_m: float | None = None):
        """Wheel-fixed defects: ``tables[b, i, j]`` is the wheel-centre drop (m, >= 0) of
        wheel i of run b at rolling distance x = j C / (n - 1), C the circumference (the
        table spans one revolution of x_lead, phase included). None removes them."""
        if tables is None:
            self.flat_tab = np.zeros((self.n_envs, K.N_WHEELS, 0))
            return
        t = np.asarray(tables, float)
        if t.ndim == 2:
            t = np.broadcast_to(t, (self.n_envs,) + t.shape)
        if t.shape[:2] != (self.n_envs, K.N_WHEELS) or t.shape[2] < 2:
            raise ValueError(f"wheel-flat tables must be (n_envs, 4, n>=2), got {t.shape}")
        if not np.all(np.isfinite(t)) or np.any(t < 0):
            raise ValueError("wheel-flat tables must be finite and >= 0 (a drop of the centre)")
        self.flat_tab = np.ascontiguousarray(t)
        self.flat_circ = float(circumference_m
                               or 2 * math.pi * self.scenario.vehicle.wheel_radius_m)

    def set_support_defects(self, first_support: int, table: np.ndarray | None) -> None:
        """Per-support properties: ``table[b, r]`` = (pad stiffness factor, pad damping
        factor, foundation stiffness factor, foundation damping factor, gap m) of absolute
        support ``first_support + r`` (support i sits at x = (i + 1/2) spacing). None
        removes them."""
        if table is None:
            self.sup_tab = np.zeros((self.n_envs, 0, 5))
            self.sup_i0 = 0
            return
        t = np.asarray(table, float)
        if t.ndim == 2:
            t = np.broadcast_to(t, (self.n_envs,) + t.shape)
        if t.shape[0] != self.n_envs or t.shape[2] != 5:
            raise ValueError(f"support table must be (n_envs, n, 5), got {t.shape}")
        if not np.all(np.isfinite(t)) or np.any(t < 0):
            raise ValueError("support factors and gaps must be finite and >= 0")
        if self.track.kind != "ballasted" and np.any(t[..., 2:] != np.array([1, 1, 0])):
            raise ValueError("foundation factors and hanging-sleeper gaps apply to ballasted "
                             "track only (slab track takes fastener factors)")
        self.sup_tab = np.ascontiguousarray(t)
        self.sup_i0 = int(first_support)

    # ------------------------------------------------------------------ vehicle
    def set_vehicle(self, env: int, **values) -> None:
        """Per-run vehicle parameters (config names and units: full-vehicle masses, per
        box/side suspension values); unnamed ones revert to the config's. Geometry and the
        wheel radius are fixed by the model's layout."""
        env = self.check_run_index(env, "set_vehicle")
        row = self.vehicle_params.copy()
        for name, value in values.items():
            if name not in self.RANDOMISABLE:
                raise ConfigError(f"vehicle parameter {name!r} cannot be set per run; "
                                  f"allowed: {', '.join(self.RANDOMISABLE)}")
            try:
                value = as_finite_number(value, "set_vehicle", f"vehicle.{name}")
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            if not (math.isfinite(value) and value > 0) and "damping" not in name:
                raise ConfigError(f"vehicle.{name} = {value} must be > 0")
            if "damping" in name and not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"vehicle.{name} = {value} must be >= 0")
            i, factor = self.RANDOMISABLE[name]
            row[i] = value * factor
        if not np.array_equal(self.veh[env], row):
            self.veh[env] = row
            self.invalidate_statics()  # the chord Jacobian belongs to other parameters

    def nominal_wheel_loads(self, env: int = 0) -> np.ndarray:
        """Static wheel loads (N) of run ``env``: the half vehicle is statically
        determinate, every wheel carries a quarter of its weight."""
        v = self.veh[env]
        return np.full(K.N_WHEELS, (v[K.V_MC] + 2 * v[K.V_MT] + 4 * v[K.V_MW]) * v[K.V_G] / 4)

    def privileged_state(self, envs) -> tuple[np.ndarray, np.ndarray]:
        """The vehicle's DOFs (``vehicle_dof_names``) in the user's signs (heights up +,
        pitch nose up +): positions and rates, each (len(envs), 10)."""
        nv = K.N_VEHICLE_DOF
        return (self.X[envs, :nv] * PRIVILEGED_SIGN, self.V[envs, :nv] * PRIVILEGED_SIGN)

    # ------------------------------------------------------------------ forces
    def accelerations(self, X, V, x_lead, u=None, env: int = 0, out=None, out_P=None):
        """Accelerations at one state of run ``env`` (the kernel's own force routine)."""
        out = np.zeros(self.n_dof) if out is None else out
        P = self._scratch_P if out_P is None else out_P
        u = np.zeros(self.n_actuators) if u is None else np.asarray(u, float)
        K.accelerations(np.ascontiguousarray(X, float), np.ascontiguousarray(V, float), out,
                        float(x_lead), u, self.veh[env], self._geometry, self._track_arrays,
                        self._run_excitation(env), self._scratch_Y, P, self._scratch_sup,
                        self._scratch_pads)
        return out

    def jacobian(self, X, V, x_lead, env: int = 0, wrt: str = "x") -> np.ndarray:
        """dF/dX (or dF/dV) by central differences, the base class's arithmetic in one
        compiled loop (:func:`kernels.fd_jacobian`): 2 n force evaluations without a Python
        call each (~6 ms of a reset's static solve went to those calls)."""
        n = self.n_dof
        J = np.empty((n, n))
        K.fd_jacobian(np.ascontiguousarray(X, float), np.ascontiguousarray(V, float),
                      float(x_lead), np.zeros(self.n_actuators), self.veh[env], self._geometry,
                      self._track_arrays, self._run_excitation(env), self._scratch_Y,
                      self._scratch_P, self._scratch_sup, self._scratch_pads,
                      np.ascontiguousarray(self.mass, float), 1e-9 if wrt == "x" else 1e-6,
                      wrt == "x", J)
        return J

    def _wheel_positions_on_track(self, x_lead):
        s = self.s_offset + x_lead - self.wheel_offsets
        if self.track.basis == RAIL_BASIS_RING:
            s = s % self.track.length_m
        return s

    def irregularity_under_wheels(self, x_lead: float, env: int = 0) -> np.ndarray:
        """Internal (down-positive) rail irregularity plus wheel-flat drop at the wheels."""
        return self.at_static_position("irregularity", x_lead, env,
                                       lambda: self._irregularity_under_wheels(x_lead, env))

    def _rail_modes_under_wheels(self, x_lead: float, env: int = 0):
        """(positions on the modelled track, rail mode shapes there (4, n_modes); None
        without rail modes)."""
        def compute():
            s = self._wheel_positions_on_track(x_lead)
            return s, (self.track.mode_shapes(s) if self.n_modes else None)
        return self.at_static_position("rail_modes", x_lead, env, compute)

    def _irregularity_under_wheels(self, x_lead: float, env: int) -> np.ndarray:
        xw = x_lead - self.wheel_offsets
        z = self._on_grid(xw, env)
        ft = self.flat_tab[env]
        if ft.shape[1]:
            u = (x_lead / self.flat_circ) % 1.0
            z = z + np.array([np.interp(u, np.linspace(0, 1, ft.shape[1]), ft[i])
                              for i in range(K.N_WHEELS)])
        return z

    def contact_compressions(self, X, x_lead, env: int = 0) -> np.ndarray:
        """Hertz compressions of the modal rail (residual flexibility aside), m."""
        zr = (self._rail_modes_under_wheels(x_lead, env)[1] @ X[self.rail_slice]
              if self.n_modes else np.zeros(K.N_WHEELS))
        wheels = slice(K.WHEELSET_Z, K.WHEELSET_Z + K.N_WHEELS)
        return X[wheels] - zr - self.irregularity_under_wheels(x_lead, env)

    def static_contact_update(self, X, x_lead: float, env: int = 0):
        """(U, kc) of the four Hertz springs at X (see CoupledModel): u_i is wheel i's
        compression per DOF (+1 on its bounce, minus the rail mode shapes under it), kc_i
        = dP/d delta of the spring in series with the residual rail flexibility r:
        delta = G P^(2/3) + r P, so kc = 1 / ((2/3) G P^(-1/3) + r); 0 off the rail."""
        s, shapes = self._rail_modes_under_wheels(x_lead, env)
        U = np.zeros((self.n_dof, K.N_WHEELS))
        for i in range(K.N_WHEELS):
            U[K.WHEELSET_Z + i, i] = 1.0
        if self.n_modes:
            U[self.rail_slice] = -shapes.T
        delta = self.contact_compressions(X, x_lead, env)
        r = self.residual_flexibility_at(s)
        ch = float(self.veh[env][K.V_HERTZ])
        G = ch ** (-2.0 / 3.0)
        kc = np.zeros(K.N_WHEELS)
        for i in range(K.N_WHEELS):
            p = K._contact_force(float(delta[i]), ch, float(r[i]))
            if p > 0:
                kc[i] = 1.0 / (2.0 / 3.0 * G * p ** (-1.0 / 3.0) + float(r[i]))
        return U, kc

    def _static_guess(self, x_lead: float, env: int):
        """Every wheel on the (irregular) rail top, pressed in by its static Hertz
        compression, the suspensions at their static deflections."""
        p = self.veh[env]
        g = GRAVITY_M_PER_S2
        wheel_load = (p[K.V_MC] + 2 * p[K.V_MT] + 4 * p[K.V_MW]) * g / 4
        X = np.zeros(self.n_dof)
        zw = self.irregularity_under_wheels(x_lead, env) + self.hertz_G * wheel_load ** (2 / 3)
        lt, lc = p[K.V_LT], p[K.V_LC]
        dp = (wheel_load - p[K.V_MW] * g) / p[K.V_KP]  # primary static deflection
        ds = (p[K.V_MC] * g / 2) / p[K.V_KS]  # secondary
        X[K.WHEELSET_Z:K.WHEELSET_Z + K.N_WHEELS] = zw
        for j in range(2):
            zb = K.BOGIE_Z + 2 * j
            X[zb] = 0.5 * (zw[2 * j] + zw[2 * j + 1]) - dp
            X[zb + 1] = -(zw[2 * j] - zw[2 * j + 1]) / (2 * lt)
        zf, zr = X[K.BOGIE_Z], X[K.BOGIE_Z + 2]
        X[K.CARBODY_Z] = 0.5 * (zf + zr) - ds
        X[K.CARBODY_PITCH] = -(zf - zr) / (2 * lc)
        return X, max(wheel_load, 1.0)

    # ------------------------------------------------------------------ runs
    def _static_strokes(self, X) -> np.ndarray:
        lc = self.vehicle_params[K.V_LC]  # geometry is not randomised
        zc, beta = X[K.CARBODY_Z], X[K.CARBODY_PITCH]
        return np.array([X[K.BOGIE_Z] - (zc - lc * beta), X[K.BOGIE_Z + 2] - (zc + lc * beta)])

    @single_blas_thread
    def reset(self, envs=None, quasi_static_velocity: bool = True,
              preroll_s: float | None = None) -> None:
        """Put runs at the start (x_lead = 0, t = 0) in their moving steady state.

        1. Solve the static equilibrium under gravity (Newton, Hertz included) a pre-roll
           distance ``v * preroll_s`` before the start, on the flat track there.
        2. Give it the velocities of the static deflection carried along at the run's speed,
           V0 = v dX_static/dx (the quasi-static moving state).
        3. Integrate the pre-roll (default ``numerics.preroll_s``) so the remaining inertial
           transient of the moving load decays before t = 0; then restart the clock.
        So a perfect track gives constant forces (up to the sleeper-passing ripple) from t = 0.
        """
        envs = list(range(self.n_envs)) if envs is None else list(envs)
        if not envs:
            return
        if preroll_s is None:
            preroll_s = self.scenario.numerics.preroll_s
        n_pre = int(round(preroll_s / self.dt)) if self.n_modes > 0 else 0
        self._reset_runs(envs, n_pre, quasi_static_velocity)

    # a run's state after the flat part of its pre-roll (the BatchState fields it sets)
    PREROLLED = ("X", "V", "A", "Aprev", "t", "x_lead", "speed", "first", "stroke_ref")

    def _preroll_plan(self, b: int, n_pre: int, quasi_static_velocity: bool):
        """(cache key or None, flat steps) of run b's pre-roll (see
        :meth:`CoupledModel._reset_runs`): none when it meets more than the run's vehicle
        and speed: a wheel flat, a support defect, any irregularity on the grid behind the
        start (a measured profile or a defect reaching back), or a standing start."""
        if (self.grid_i0 != 0 or (self.flat_tab.shape[2] and self.flat_tab[b].any())
                or self.sup_tab.shape[1]):
            return None, 0
        n_flat = self._flat_preroll_steps(b, n_pre, (self.z0[b],))
        if n_flat == 0:
            return None, 0
        return (self.veh[b].tobytes(), float(self.speed[b]), int(n_pre), int(n_flat),
                bool(quasi_static_velocity)), n_flat

    def _preroll_batch(self, fields: dict, n: int) -> K.BatchState:
        return K.BatchState(**fields, actuator_force=np.zeros((n, self.n_actuators)),
                            last=np.zeros((n, K.N_CHANNELS)))

    def _static_start(self, envs, n_pre: int, quasi_static_velocity: bool) -> K.BatchState:
        """Runs ``envs`` at their static equilibrium a pre-roll before the start, moving
        quasi-statically (see :meth:`reset`)."""
        idx = np.array(envs)
        n = len(envs)
        X = np.zeros((n, self.n_dof))
        V = np.zeros_like(X)
        x_start = np.zeros(n)
        for j, b in enumerate(envs):
            x_start[j] = -self.speed[b] * n_pre * self.dt
            X[j] = self.static_equilibrium(x_start[j], env=b)
            if quasi_static_velocity and self.speed[b] != 0.0 and self.n_modes > 0:
                h = 1e-3
                Xp = self.static_equilibrium(x_start[j] + h, env=b)
                Xm = self.static_equilibrium(x_start[j] - h, env=b)
                V[j] = self.speed[b] * (Xp - Xm) / (2 * h)
                # the suspensions filter out the sleeper-passing ripple of the static
                # height: car body and bogies start at rest
                V[j, :K.WHEELSET_Z] = 0.0
            self.stroke_ref[b] = self._static_strokes(X[j])
        A = np.zeros_like(X)
        for j, b in enumerate(envs):
            A[j] = self.accelerations(X[j], V[j], x_start[j], None, b)
        return K.BatchState(X, V, A, np.zeros_like(X), np.zeros(n), x_start,
                            self.speed[idx].copy(), np.ones(n, dtype=np.bool_),
                            np.zeros((n, self.n_actuators)), self.stroke_ref[idx].copy(),
                            np.zeros((n, K.N_CHANNELS)))

    def _run_state(self, n_steps: int, state: K.BatchState, envs) -> None:
        """``n_steps`` unrecorded steps of a detached pre-roll batch ``state`` of runs
        ``envs`` (which end at x_lead = 0: their profiles up to 1 m past it suffice)."""
        idx = np.array(envs)
        n_profile = min(self.n_grid, self._grid_index(1.0) + 2) if self.grid_i0 == 0 else None
        kernel = self._pick_kernel(K, len(envs))
        kernel(int(n_steps), 0, 0, self.dt, state, np.ascontiguousarray(self.veh[idx]),
               self._geometry, self._track_arrays, self._batch_excitation(idx, n_profile),
               np.zeros((len(envs), 0, K.N_CHANNELS)))

    def _batch_state(self) -> K.BatchState:
        return K.BatchState(self.X, self.V, self.A, self.Aprev, self.t, self.x_lead, self.speed,
                            self.first, self.actuator_force, self.stroke_ref, self.last)

    def _kernel_args(self) -> tuple:
        return (self.dt, self._batch_state(), self.veh, self._geometry, self._track_arrays,
                self._batch_excitation(None))

    # ------------------------------------------------------------------ diagnostics
    def residual_flexibility_at(self, s) -> np.ndarray:
        """Residual rail flexibility (m/N) at modelled-track positions s (see track.py)."""
        r = self.residual_flexibility
        if r.size == 0:
            return np.zeros_like(np.asarray(s, float))
        u = (np.asarray(s, float) / self.track.period_m) % 1.0
        return np.interp(u, np.linspace(0.0, 1.0, r.size), r)

    def rail_deflection_under_wheels(self, X, x_lead: float, P) -> np.ndarray:
        """Rail deflection (m, DOWN positive) under the four wheels: modal part + r(s) P."""
        s = self._wheel_positions_on_track(x_lead)
        if self.n_modes == 0:
            return np.zeros(K.N_WHEELS)
        return self.track.mode_shapes(s) @ X[self.rail_slice] + self.residual_flexibility_at(s) * P

    def static_wheel_forces(self, x_lead: float = 0.0) -> np.ndarray:
        """Wheel-rail forces (N) at the static equilibrium of run 0."""
        X = self.static_equilibrium(x_lead, env=0)
        P = np.zeros(K.N_WHEELS)
        self.forces(X, np.zeros(self.n_dof), x_lead, env=0, out_P=P)
        return P

    def describe(self) -> dict:
        tr = self.track
        return {"model": self.name, "n_dof": self.n_dof, "n_rail_modes": tr.n_modes,
                "n_supports": tr.n_pads, "n_substructure_dof": tr.n_sub,
                "track_length_m": tr.length_m,
                "track_window": "ring" if tr.basis == RAIL_BASIS_RING else "fixed",
                "hertz_G_m_per_N23": self.hertz_G, "dt_s": self.dt,
                "actuators": self.actuator_names,
                **({} if self.stability is None else self.stability)}
