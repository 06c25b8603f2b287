"""The spatial (3-D) coupled model: the 35-DOF vehicle (``vehicle.py``) on two rails, coupled
by wheel-rail contact on real profiles with creep (``vtgym.contact``), on tangent track or
curves with cant (``vtgym.curves``), excited by left/right vertical and lateral
irregularities (``vtgym.excitation.build_rail_geometry``).

Tracks: ballasted and slab (``track.py``: two rails with vertical, lateral and torsion modes
on the tracking ring, fasteners, sleepers or slabs, ballast, subgrade; the rails' vertical
residual flexibility in series with each contact) and rigid (the rails follow their
irregularities). Support defects act on the fasteners (vertical and lateral) and on the
ballast, subgrade and lateral ballast elements, as in the vertical model.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections import OrderedDict

import numpy as np

from ...arrays import as_finite_number, as_whole_number
from ...config import GRAVITY_M_PER_S2, ConfigError, RigidTrackConfig, ScenarioConfig
from ...runtime import ProcessCache, single_blas_thread
from ..base import (
    ACC_BOGIE_SCALE,
    ACC_CARBODY_SCALE,
    STROKE_RATE_SCALE,
    STROKE_SCALE,
    VELOCITY_SCALE,
    Actuator,
    CoupledModel,
    Sensor,
    UnstableTimeStepError,
)
from ..bundle import run_bundled
from ..folding import fold_scratch, lane_arrays
from ..track import diagonal_spans, element_diagonals, fold_pad_modes
from . import kernels as K
from .vehicle import (
    CARBODY,
    DOF_NAMES,
    N_VEHICLE_DOF,
    WHEELSET1,
    Y,
    Z,
    assemble_vehicle,
    dof,
)

ACC_VERTICAL_SCALE = ACC_LATERAL_SCALE = ACC_CARBODY_SCALE  # m/s^2
ANGULAR_ACC_SCALE = 0.1  # rad/s^2


# A wheel-rail pair's geometry and contact table are pure functions of its resolved
# variant, the nominal wheel radius and, for a profile given as a file, that file's contents:
# kept per process (a table is ~1.4 s to build and 8 MB), shared by the models that use them.
CONTACT_TABLES = ProcessCache(8)


def _file_stamp(name: str):
    """(size, mtime) of a profile given as a file (a preset name: None), so that an edited
    file is read again."""
    try:
        st = os.stat(name)
    except (OSError, ValueError):
        return None
    return (st.st_size, st.st_mtime_ns)


def _shared_contact_tables(key: tuple, names: tuple, nominal_radius_m: float):
    """(WheelsetOnTrack, WheelContactTable) of resolved contact variant ``key`` (values in
    the order of ``names``), from the process's cache where the same pair was built before."""
    f = dict(zip(names, key, strict=True))
    cache_key = (key, nominal_radius_m, _file_stamp(f["wheel_profile"]),
                 _file_stamp(f["rail_profile"]))

    def build():
        from ...contact import build_wheel_table, make_wheelset

        kw = {} if f["gauge_depth_m"] is None else {"gauge_depth_m": f["gauge_depth_m"]}
        ws = make_wheelset(f["wheel_profile"], f["rail_profile"],
                           inclination=f["rail_inclination"], track_gauge_m=f["track_gauge_m"],
                           back_to_back_m=f["back_to_back_m"],
                           nominal_radius_m=nominal_radius_m, **kw)
        return ws, build_wheel_table(ws)

    return CONTACT_TABLES.get(cache_key, build)


def _fastener_slots(tr, fold_rows: np.ndarray, rigid: bool) -> tuple:
    """``TrackArrays.fold_spring_*`` (kernels.py): the fasteners of the folded pads as
    spring slots, where every pad has the same springs (slot j of each pad on the same
    rail, with the same rail-side and support-side coefficients and entry count; only the
    DOFs they reach and their stiffness and damping differ). Empty (J = 0) otherwise, and
    on an unfolded or rigid track: the kernel's pad loop then."""
    empty = (np.zeros((0, 2), np.int64), np.zeros((0, 3)), np.zeros((0, 0, 4, 0), np.int64),
             np.zeros((2, 0, 4, 0)))
    n_pads = 0 if rigid else tr.pad_basis.shape[0]
    if n_pads == 0 or fold_rows.shape[0] == 0 or tr.spring_k.shape[0] % n_pads:
        return empty
    n_slots = tr.spring_k.shape[0] // n_pads
    spring = np.arange(n_pads * n_slots).reshape(n_pads, n_slots)  # pad p's slot j
    rail, coef = tr.spring_rail[spring], tr.spring_coef[spring]
    entries = np.diff(tr.spring_sub_ptr)[spring]
    if not (np.array_equal(tr.spring_pad[spring], np.repeat(np.arange(n_pads)[:, None],
                                                            n_slots, axis=1))
            and (rail == rail[0]).all() and (coef == coef[0]).all()
            and (entries == entries[0]).all()):
        return empty
    n_q = int(entries[0].max()) if n_slots else 0
    sub_coef = np.zeros((n_pads, n_slots, n_q))
    sub_dof = np.zeros((n_pads, n_slots, n_q), np.int64)
    for j in range(n_slots):
        for q in range(entries[0, j]):
            at = tr.spring_sub_ptr[spring[:, j]] + q
            sub_coef[:, j, q] = tr.spring_sub_coef[at]
            sub_dof[:, j, q] = tr.spring_sub_idx[at]
    if not (sub_coef == sub_coef[0]).all():
        return empty
    image_pad = fold_rows.T  # (4, G): the pad of image m of group g
    slots = np.stack([rail[0], entries[0]], axis=1).astype(np.int64)
    pattern = np.concatenate([coef[0], sub_coef[0]], axis=1)
    dof = np.ascontiguousarray(sub_dof[image_pad].transpose(2, 3, 0, 1))  # (J, Q, 4, G)
    kc = np.stack([tr.spring_k[spring][image_pad].transpose(2, 0, 1),
                   tr.spring_c[spring][image_pad].transpose(2, 0, 1)])  # (2, J, 4, G)
    return (np.ascontiguousarray(slots), np.ascontiguousarray(pattern), dof,
            np.ascontiguousarray(kc))


# The unsaturated linear creep law in a curve on ballasted track: at dt = 1e-4 s its tread
# contacts' relaxed lateral creep forces ring at 1/(2 dt) (step map at the flange state:
# radius 1.058 at 5 kHz). benchmarks/sweep_curving.py on R 2000 and 4000 m / 100 mm at
# a_u 0.25, 0.5, 1 and 2 m/s^2: three runs diverge, the others ring (d2/std 39-83 %); at
# 8e-5 s all eight run clean (d2/std 0.30-0.41 %). Slab and rigid track, the saturating
# laws, and tangent track with the linear law are clean at 1e-4 s.
LINEAR_CREEP_CURVE_DT_LIMIT_S = 8e-5



def _per_run(x, n: int) -> np.ndarray:
    """(n, ...) writable copies of x, one row per run (C order, float64)."""
    return np.array(np.broadcast_to(x, (n, *np.shape(x))), dtype=np.float64, order="C")

class SpatialModel(CoupledModel):
    """35-DOF vehicle on two rails with wheel-rail creep.

    Parameters as for :class:`~vtgym.physics.vertical.VerticalModel`.

    Domain randomisation, per run of the batch: the vehicle parameters ``RANDOMISABLE``
    (``set_vehicle``: the run's 35-DOF vehicle re-assembled; ``vehicle_config(env)``,
    ``mass_of(env)``) and the wheel-rail pair (``set_contact_variants`` gives the pairs,
    one wheel table each; ``set_contact(env, k)`` puts a run on one;
    ``contact_variant_conicity(k)`` reports its equivalent conicity). The kernels take the
    per-run arrays stacked (``kernels.BatchVehicle``, ``kernels.BatchContact``). ``mass``,
    ``wheelset_geometry``, ``wheel_table`` and ``describe`` are run 0's.
    """

    name = "spatial"
    channels = K.CHANNELS
    actuators = (
        Actuator("lateral_front", "secondary lateral, front bogie; N, car body pushed right",
                 velocity_estimate="carbody_lateral_vel_est_front", group="lateral"),
        Actuator("lateral_rear", "secondary lateral, rear bogie; N, car body pushed right",
                 velocity_estimate="carbody_lateral_vel_est_rear", group="lateral"),
        Actuator("vertical_left_front", "secondary vertical, front bogie, left; N, up",
                 velocity_estimate="carbody_vel_est_front", group="vertical"),
        Actuator("vertical_right_front", "secondary vertical, front bogie, right; N, up",
                 velocity_estimate="carbody_vel_est_front", group="vertical"),
        Actuator("vertical_left_rear", "secondary vertical, rear bogie, left; N, up",
                 velocity_estimate="carbody_vel_est_rear", group="vertical"),
        Actuator("vertical_right_rear", "secondary vertical, rear bogie, right; N, up",
                 velocity_estimate="carbody_vel_est_rear", group="vertical"),
    )
    # what the observations read: lateral and roll accelerations relative to the track
    # (carbody_lateral_acc, bogie_lateral_acc: a curve's a_u and the gravity tilt left out,
    # so that a steady curve reads ~0 and the velocity estimates do not drift; the
    # accelerometers' readings are the *_lateral_accelerometer channels), the strokes as
    # the displacement transducers read them (the bodies' relative displacement in the
    # curve, the frames' offsets included)
    sensors = (
        Sensor("carbody_lateral_acc_front", "carbody_lateral_acc", (1,), ACC_LATERAL_SCALE),
        Sensor("carbody_lateral_acc_rear", "carbody_lateral_acc", (2,), ACC_LATERAL_SCALE),
        Sensor("carbody_acc_front", "carbody_acc_front", (), ACC_VERTICAL_SCALE),
        Sensor("carbody_acc_rear", "carbody_acc_rear", (), ACC_VERTICAL_SCALE),
        Sensor("carbody_roll_acc", "carbody_roll_acc", (), ANGULAR_ACC_SCALE),
        Sensor("carbody_yaw_acc", "carbody_yaw_acc", (), ANGULAR_ACC_SCALE),
        Sensor("bogie_lateral_acc_front", "bogie_lateral_acc", (0,), ACC_BOGIE_SCALE),
        Sensor("bogie_lateral_acc_rear", "bogie_lateral_acc", (1,), ACC_BOGIE_SCALE),
        Sensor("bogie_yaw_acc_front", "bogie_yaw_acc", (0,), 10 * ANGULAR_ACC_SCALE),
        Sensor("bogie_yaw_acc_rear", "bogie_yaw_acc", (1,), 10 * ANGULAR_ACC_SCALE),
        Sensor("lateral_stroke_front", "secondary_lateral_stroke", (0,), STROKE_SCALE),
        Sensor("lateral_stroke_rear", "secondary_lateral_stroke", (1,), STROKE_SCALE),
        Sensor("lateral_stroke_rate_front", "secondary_lateral_stroke_rate", (0,),
               STROKE_RATE_SCALE),
        Sensor("lateral_stroke_rate_rear", "secondary_lateral_stroke_rate", (1,),
               STROKE_RATE_SCALE),
        Sensor("stroke_front", "secondary_stroke", (0,), STROKE_SCALE),
        Sensor("stroke_rear", "secondary_stroke", (1,), STROKE_SCALE),
        Sensor("stroke_rate_front", "secondary_stroke_rate", (0,), STROKE_RATE_SCALE),
        Sensor("stroke_rate_rear", "secondary_stroke_rate", (1,), STROKE_RATE_SCALE),
    )
    estimated_velocities = (
        Sensor("carbody_lateral_vel_est_front", "carbody_lateral_acc", (1,), VELOCITY_SCALE),
        Sensor("carbody_lateral_vel_est_rear", "carbody_lateral_acc", (2,), VELOCITY_SCALE),
        Sensor("carbody_vel_est_front", "carbody_acc_front", (), VELOCITY_SCALE),
        Sensor("carbody_vel_est_rear", "carbody_acc_rear", (), VELOCITY_SCALE),
    )
    # per-run vehicle parameters (``set_vehicle``): flat name -> the config section that
    # holds it ("vehicle" or "vehicle.spatial"); masses and inertias are per body, the
    # suspension values per axle box (primary) or per bogie side (secondary), as in the
    # vehicle config. Geometry and the wheel radius are fixed by the model's layout; the
    # wheel-rail contact pair is chosen per run from contact variants (``set_contact``).
    RANDOMISABLE: dict = {
        **{n: "vehicle" for n in (
            "carbody_mass_kg", "carbody_pitch_inertia_kgm2", "bogie_mass_kg",
            "bogie_pitch_inertia_kgm2", "wheelset_mass_kg", "primary_stiffness_N_per_m",
            "primary_damping_Ns_per_m", "secondary_stiffness_N_per_m",
            "secondary_damping_Ns_per_m")},
        **{n: "vehicle.spatial" for n in (
            "carbody_roll_inertia_kgm2", "carbody_yaw_inertia_kgm2", "bogie_roll_inertia_kgm2",
            "bogie_yaw_inertia_kgm2", "wheelset_roll_inertia_kgm2", "wheelset_yaw_inertia_kgm2",
            "wheelset_spin_inertia_kgm2", "primary_lateral_stiffness_N_per_m",
            "primary_longitudinal_stiffness_N_per_m", "primary_lateral_damping_Ns_per_m",
            "primary_longitudinal_damping_Ns_per_m", "secondary_lateral_stiffness_N_per_m",
            "secondary_lateral_damping_Ns_per_m", "secondary_longitudinal_stiffness_N_per_m",
            "anti_roll_stiffness_Nm_per_rad", "yaw_damper_damping_Ns_per_m")},
    }
    # the keys of a contact variant (``set_contact_variants``) and the config section each
    # defaults from
    CONTACT_VARIANT_KEYS = {"wheel_profile": "vehicle.spatial", "back_to_back_m":
                            "vehicle.spatial", "rail_profile": "track.spatial",
                            "rail_inclination": "track.spatial", "track_gauge_m":
                            "track.spatial", "gauge_depth_m": "track.spatial"}
    MEASUREMENT = {
        "carbody_acc": ("carbody_acc", "carbody_acc_front", "carbody_acc_rear"),
        **{k: (k,) for k in ("carbody_lateral_acc", "bogie_acc", "bogie_lateral_acc",
                             "secondary_stroke", "secondary_stroke_rate",
                             "secondary_lateral_stroke", "secondary_lateral_stroke_rate",
                             "carbody_vel", "bogie_vel", "carbody_lateral_vel",
                             "carbody_lateral_accelerometer", "bogie_lateral_accelerometer")},
        "last_action": ("actuator_force",),
    }
    STATE_ARRAYS = ("X", "V", "A", "Aprev", "t", "x_lead", "speed", "first", "actuator_force",
                    "stroke_ref", "last", "rails", "curve", "profile_built", "P0",
                    "damper_force", "creep_state", "sup_tab",
                    # the run's vehicle (set_vehicle) and contact variant (set_contact)
                    "vehicle_values", "vehicle_K", "vehicle_C", "vehicle_mass", "body_mass",
                    "vehicle_params", "dof_mass", "vehicle_statics", "contact_variant")
    STEP_STATE = CoupledModel.STEP_STATE + ("damper_force", "creep_state")
    n_wheels = 8
    vehicle_dof_names = DOF_NAMES
    # the rail geometry can be built lazily ahead of each run (profile_lead_m; the env)
    supports_profile_lead = True
    supports_curves = True
    has_contact_variants = True
    KERNELS = (K.accelerations, K.run_batch_serial, K.fd_jacobian, run_bundled)

    # the set-up linear algebra on one BLAS thread: the same numbers wherever it runs
    @single_blas_thread
    def __init__(self, scenario: ScenarioConfig, n_envs: int = 1, distance_m: float | None = None,
                 check_stability: bool = True, profile_lead_m: float | None = None):
        if n_envs < 1:
            raise ConfigError(f"n_envs = {n_envs} must be >= 1")
        if not isinstance(scenario.track, RigidTrackConfig) and scenario.track.spatial is None:
            raise ConfigError(f"track {scenario.track.name!r} has no 'spatial' section: the "
                              f"spatial model needs its lateral and torsion parameters "
                              f"(TrackConfig.spatial)")
        if scenario.numerics.track_window != "ring":
            raise ConfigError("numerics.track_window = 'fixed' is not available on the spatial "
                              "model; allowed: 'ring'")
        self.scenario = scenario
        self.n_envs = int(n_envs)
        veh = scenario.vehicle
        self.dt = float(scenario.numerics.dt_s)
        if distance_m is None:
            distance_m = scenario.speed_m_per_s * scenario.duration_s
        self.distance_m = float(distance_m)
        # the set-up's wall time by phase, s (benchmarks/bench_startup.py prints it)
        self.setup_s = {}
        clock = time.perf_counter()
        self._set_vehicle(veh)
        self._set_contact(scenario)
        self.setup_s["vehicle"] = time.perf_counter() - clock
        clock = time.perf_counter()
        self.set_contact_variants(None)
        self.setup_s["contact_tables"] = time.perf_counter() - clock
        clock = time.perf_counter()
        self._set_track(scenario)
        self._set_excitation_grid(scenario, profile_lead_m)
        self._set_batch_state(scenario)
        self.setup_s["track_and_state"] = time.perf_counter() - clock
        clock = time.perf_counter()
        self.stability = None
        if check_stability:
            self.check_flange_curving_step(scenario)
            self.stability = self.check_time_step_at_construction()
        self.setup_s["stability_check"] = time.perf_counter() - clock
        self._preroll_cache = OrderedDict()  # key (_preroll_plan) -> a pre-rolled run's state


    def _set_vehicle(self, veh) -> None:
        """The vehicle: the config's (nominal) assembly; per run its own matrices
        (``set_vehicle``), stacked (n_envs, ...) for the batch kernels."""
        n = self.n_envs
        self.assembly = a = assemble_vehicle(veh, GRAVITY_M_PER_S2)
        rows = self._vehicle_rows(veh, a)
        self.vehicle_values = np.full((n, len(self.RANDOMISABLE)), np.nan)  # NaN: config's
        self.vehicle_K = _per_run(rows["K"], n)
        self.vehicle_C = _per_run(rows["C"], n)
        self.vehicle_mass = _per_run(a.mass, n)
        self.body_mass = _per_run(rows["body_mass"], n)
        self.vehicle_params = _per_run(rows["params"], n)
        self.vehicle_statics = _per_run(rows["guess"], n)
        self._batch_vehicle = K.BatchVehicle(
            self.vehicle_K, self.vehicle_C, self.vehicle_mass, self.body_mass, a.body_x,
            a.body_height, np.ascontiguousarray(a.actuator_rows), a.actuator_sign,
            np.ascontiguousarray(a.yaw_damper_rows), np.ascontiguousarray(a.bump_stop_rows),
            np.ascontiguousarray(a.stroke_rows), self.vehicle_params,
            np.arange(n, dtype=np.int64))

    def _set_contact(self, scenario) -> None:
        """The wheel-rail contact's shared data; its tables are built per contact variant
        (``set_contact_variants``)."""
        from ...contact import hertz_table, law_id
        from ...contact.creep import KALKER_TABLE
        from ...contact.hertz import Material

        n = self.n_envs
        # --- the wheel-rail contact: one table per contact variant (default: the
        # scenario's pair); each run rolls on one of them (set_contact)
        ctc = scenario.contact
        mat = Material(ctc.shear_modulus_Pa, ctc.poisson_ratio)
        self._contact_shared = (hertz_table(), KALKER_TABLE, mat.plane_modulus_pa,
                                mat.shear_modulus_pa, mat.poisson, ctc.friction_coefficient,
                                -1 if ctc.creep_law == "none" else law_id(ctc.creep_law),
                                int(ctc.fastsim_strips), int(ctc.fastsim_cells))
        self._contact_cache = {}  # resolved variant -> (WheelsetOnTrack, WheelContactTable)
        self._conicity_cache = {}
        self.contact_variant = np.zeros(n, dtype=np.int64)

    def _set_track(self, scenario) -> None:
        """The two rails on the tracking ring (none on rigid track), the kernel's track
        arrays and the DOF layout."""
        a = self.assembly
        from ..track import RAIL_BASIS_RING
        from .track import build_spatial_track

        num = scenario.numerics
        span = float(a.body_x[WHEELSET1] - a.body_x[WHEELSET1 + 3])
        rigid = isinstance(scenario.track, RigidTrackConfig)
        self.track = tr = build_spatial_track(
            scenario.track, span + num.window_clearance_m, RAIL_BASIS_RING,
            num.rail_shortest_half_wavelength_m,
            residual_flexibility=bool(num.rail_static_correction) and not rigid)
        nm = tr.n_modes if not rigid else 0
        self.n_modes = nm
        period = tr.period_m if not rigid else 1.0
        self.s_offset = (period * round((span + 0.5 * (tr.length_m - span)) / period)
                         if not rigid else 0.0)
        wheel_offsets = a.body_x[WHEELSET1] - a.body_x[WHEELSET1:WHEELSET1 + 4]
        res = tr.residual_flexibility
        residual = np.ascontiguousarray(res[0, 0]) if res.shape[2] else np.zeros(0)
        sub_mass = tr.sub_mass if not rigid else np.zeros(0)
        # the pad <-> mode products folded by the supports' symmetry (numerics.pad_projection)
        self.pad_folding = fo = fold_pad_modes(
            tr.pad_basis if not rigid else np.zeros((0, 0)), int(tr.basis) if not rigid else 0,
            2 if scenario.numerics.pad_projection == "folded" else 0)
        lanes = lane_arrays(fo)
        diagonals = (element_diagonals(sub_mass.size, tr.elem_ptr, tr.elem_idx, tr.elem_coef,
                                       tr.elem_k, tr.elem_c) if not rigid
                     else (np.zeros(0, np.int64), np.zeros((0, 0)), np.zeros((0, 0))))
        self._track_arrays = K.TrackArrays(
            int(tr.basis) if not rigid else 0, int(tr.n_harmonics) if not rigid else 0,
            float(tr.length_m) if not rigid else 1.0, float(self.s_offset),
            np.ascontiguousarray(wheel_offsets),
            np.ascontiguousarray(tr.mode_omega2 if not rigid else np.zeros((3, 0))),
            np.ascontiguousarray(tr.family_norm if not rigid else np.ones(3)),
            np.ascontiguousarray(tr.pad_basis if not rigid else np.zeros((0, 0))),
            *(np.ascontiguousarray(getattr(tr, k)) if not rigid else np.zeros(
                (0, 3) if k == "spring_coef" else 1 if k.endswith("ptr") else 0,
                dtype=np.int64 if k in ("spring_rail", "spring_pad", "spring_sub_ptr",
                                        "spring_sub_idx") else np.float64)
              for k in ("spring_rail", "spring_pad", "spring_coef", "spring_k", "spring_c",
                        "spring_sub_ptr", "spring_sub_idx", "spring_sub_coef")),
            1.0 / sub_mass if sub_mass.size else sub_mass,
            *(np.ascontiguousarray(getattr(tr, k)) if not rigid else np.zeros(
                1 if k == "elem_ptr" else 0,
                dtype=np.int64 if k in ("elem_ptr", "elem_idx") else np.float64)
              for k in ("elem_ptr", "elem_idx", "elem_coef", "elem_k", "elem_c")),
            float(tr.rail_head_above_shear_centre_m) if not rigid else 0.0,
            residual, float(period), float(tr.support_spacing_m) if not rigid else 1.0, span,
            np.ascontiguousarray(tr.elem_owner) if not rigid else np.zeros(0, np.int64),
            np.ascontiguousarray(tr.elem_kind) if not rigid else np.zeros(0, np.int64),
            *diagonals, diagonal_spans(*diagonals),
            *lanes, *_fastener_slots(tr, lanes[0], rigid))
        self._fold_scratch = fold_scratch(6, self._track_arrays.fold_idx4.shape[0],
                                          self._track_arrays.fold_block4.shape[0])
        self.n_dof = N_VEHICLE_DOF + 6 * nm + sub_mass.size
        self.dof_names = (list(DOF_NAMES)
                          + [f"rail{r}_{fam}_mode_{k}" for r in ("left", "right")
                             for fam in ("vertical", "lateral", "torsion") for k in range(nm)]
                          + (list(tr.sub_dof_names) if not rigid else []))
        self._track_mass = np.concatenate([np.ones(6 * nm), sub_mass])
        self.dof_mass = _per_run(np.concatenate([a.mass, self._track_mass]), self.n_envs)

    def _set_excitation_grid(self, scenario, profile_lead_m) -> None:
        """The excitation grid: the leading wheelset's position x_lead; the trailing one a
        span behind, and the pre-roll before the start."""
        a = self.assembly
        # excitation grid: the leading wheelset's position x_lead; the trailing one is a
        # span behind, and the pre-roll before the start
        self.span_m = float(a.body_x[WHEELSET1] - a.body_x[WHEELSET1 + 3])
        self.wheel_offsets = a.body_x[WHEELSET1] - a.body_x[WHEELSET1:WHEELSET1 + 4]
        self.grid_dx = float(scenario.excitation.grid_step_m)
        preroll_m = scenario.speed_m_per_s * scenario.numerics.preroll_s
        self.grid_x0 = -self.span_m - preroll_m - 1.0
        n_grid = int(math.ceil((self.distance_m + 2.0 - self.grid_x0) / self.grid_dx)) + 2
        self.grid_x = self.grid_x0 + self.grid_dx * np.arange(n_grid)
        self.rails = np.zeros((self.n_envs, 4, n_grid))
        self.curve = np.zeros((self.n_envs, 6, n_grid))
        self.n_grid = n_grid
        if profile_lead_m is not None and not (math.isfinite(profile_lead_m)
                                               and profile_lead_m >= 10.0):
            raise ConfigError(f"profile_lead_m = {profile_lead_m} must be >= 10 m")
        # the rail geometry and curve built as the runs go (see VerticalModel: the same)
        self.profile_lead_m = profile_lead_m
        self.profile_built = np.full(self.n_envs, n_grid, dtype=np.int64)
        self._profile_source = [None] * self.n_envs
        self.sup_tab = np.zeros((self.n_envs, 0, 5))  # support defects (none until set)
        self.sup_i0 = 0

    def _set_batch_state(self, scenario) -> None:
        """The runs' state, statics, yaw-damper and creep states and scratch."""
        a, nm = self.assembly, self.n_modes
        self.X = np.zeros((self.n_envs, self.n_dof))
        self.V = np.zeros_like(self.X)
        self.A = np.zeros_like(self.X)
        self.Aprev = np.zeros_like(self.X)
        self.t = np.zeros(self.n_envs)
        self.x_lead = np.zeros(self.n_envs)
        self.speed = np.full(self.n_envs, scenario.speed_m_per_s)
        self.first = np.ones(self.n_envs, dtype=np.bool_)
        self.actuator_force = np.zeros((self.n_envs, self.n_actuators))
        self.stroke_ref = np.zeros((self.n_envs, 4))
        self.last = np.zeros((self.n_envs, K.N_CHANNELS))
        self.P0 = np.full((self.n_envs, 4, 2), a.wheel_load_N)  # statics (reset)
        self.damper_force = np.zeros((self.n_envs, 4))  # yaw dampers (Maxwell state)
        # the contacts' relaxed creep forces (kernels._relax_creep); none stored yet
        self.creep_state = K.new_creep_state(self.n_envs)
        self._out_wheel = np.zeros((4, 2, 3))
        self._rail_state = np.zeros((4, 2, 10))
        self._wheel_basis = np.zeros((4, nm))
        self._scratch = np.zeros((2, 4, K.N_FIELDS))
        self._frames = K.new_frames()
        self._static_key = None
        self.invalidate_statics()

    # ------------------------------------------------------------------ excitation
    def _run_excitation(self, env: int) -> K.RunExcitation:
        return K.RunExcitation(int(self.sup_i0), self.sup_tab[env], self.rails[env],
                               self.curve[env], self.grid_x0, self.grid_dx)

    def _batch_excitation(self, envs=None, n_profile: int | None = None) -> K.BatchExcitation:
        """The kernel's excitation of runs ``envs`` (None: all, as they are); ``n_profile``:
        only the first grid points of their rails and curve (a pre-roll ends at x = 0:
        copying a 12 s episode's whole grid cost ~0.5 ms a call, three a reset)."""
        if envs is None:
            def sel(x):
                return x
        elif n_profile is None:
            def sel(x):
                return np.ascontiguousarray(x[envs])
        else:
            def sel(x):
                return np.ascontiguousarray(x[envs, ..., :n_profile])
        return K.BatchExcitation(int(self.sup_i0), sel(self.sup_tab), sel(self.rails),
                                 sel(self.curve), self.grid_x0, self.grid_dx)

    def check_flange_curving_step(self, cfg: ScenarioConfig) -> None:
        """Refuse a time step that flange curving rings at, which the static check (the
        centred position) cannot see: the unsaturated ``linear`` creep law on ballasted
        track in a curve needs dt <= ``LINEAR_CREEP_CURVE_DT_LIMIT_S``."""
        limit = LINEAR_CREEP_CURVE_DT_LIMIT_S
        if (cfg.curve is not None and self.scenario.contact.creep_law == "linear"
                and self.track.kind == "ballasted" and self.dt > limit * (1 + 1e-9)):
            raise UnstableTimeStepError(
                f"numerics.dt_s = {self.dt:g} s is unstable for the linear creep law in a "
                f"curve on ballasted track: there the tread contacts' relaxed lateral creep "
                f"forces, unsaturated, ring at 1/(2 dt) (step-map radius 1.058 at 5 kHz on "
                f"R 2000 m at a_u 1 m/s^2; measured ringing or diverging from a_u 0.25 "
                f"m/s^2); allowed range: 0 < dt_s <= {limit:g} s "
                f"(or a saturating contact.creep_law: she, fastsim, polach)")

    def set_excitation(self, cfg: ScenarioConfig, seed, profile=None, random: bool = True,
                       env: int | None = None) -> None:
        """Left/right vertical and lateral rail geometry (random from ``seed``, measured,
        defects) and the curve of ``cfg`` on the model's grid; ``env``: one run."""
        from ...excitation import support_table

        exc = cfg.excitation
        if self.stability is not None:  # a checked model: the curve it is given too
            self.check_flange_curving_step(cfg)

        sup = None
        if exc.support_defects:
            if self.n_modes == 0:
                raise ConfigError("excitation.support_defects need an elastic track (track = "
                                  "ballasted or slab), not the rigid one")
            sup = support_table(exc, self.track.support_spacing_m,
                                self.grid_x[0] - self.track.length_m,
                                self.grid_x[-1] + self.track.length_m, self.track.kind)
        if any(d.type == "wheel_flat" for d in exc.defects):
            raise ConfigError("wheel_flat defects are not applied by the spatial model yet "
                              "(the vertical model applies them); allowed on model = 'spatial': "
                              "rail defects (cosine, harmonic, dipped_joint, step, weld, "
                              "settlement) and lateral_defects")

        if profile is None and exc.profile_file:
            from ...excitation import read_geometry_csv

            profile = read_geometry_csv(exc.profile_file)  # once, not per piece
        if profile is not None and self.profile_lead_m is not None:
            # refused before any piece is built: against the whole run's grid
            from ...excitation import _measured_rails, check_profile_length

            check_profile_length(exc, _measured_rails(profile)[0], self.grid_x)
        source = (cfg, seed, random, profile)
        n_built = self.n_grid
        if self.profile_lead_m is not None:  # the rest as the run goes (extend_profiles)
            n_built = min(self.n_grid, int(math.ceil(
                (self.profile_lead_m - self.grid_x0) / self.grid_dx)) + 2)
        rails, curve = self._geometry(source, 0, n_built)
        envs = range(self.n_envs) if env is None else [env]
        if sup is not None:
            first, table = sup
            if self.sup_tab.shape[1] != table.shape[0] or self.sup_i0 != first:
                self.sup_tab = np.ones((self.n_envs, table.shape[0], 5)) * np.array(
                    [1.0, 1.0, 1.0, 1.0, 0.0])
                self.sup_i0 = int(first)
            for b in envs:
                self.sup_tab[b] = table
        elif env is None:
            self.sup_tab = np.zeros((self.n_envs, 0, 5))
        elif self.sup_tab.shape[1]:  # other runs keep theirs; this one is intact
            self.sup_tab[env] = np.array([1.0, 1.0, 1.0, 1.0, 0.0])
        for b in envs:
            self._profile_source[b] = source
            self.rails[b, :, :n_built] = rails
            self.curve[b, :, :n_built] = curve
            # NaN where not built yet (only what an earlier geometry had built needs it)
            stale = slice(n_built, max(n_built, int(self.profile_built[b])))
            self.rails[b, :, stale] = np.nan
            self.curve[b, :, stale] = np.nan
            self.profile_built[b] = n_built
        self.invalidate_statics()

    def _geometry(self, source, i0: int, i1: int, before=None) -> tuple:
        """(rails (4, n), curve (6, n)) at grid points i0 .. i1 - 1 of ``source`` = (config,
        seed, random, profile). Every row is a function of the absolute position but the
        curve's lateral offset (a running trapezoid integral of the heading, continued from
        ``before`` = (heading, offset) at point i0 - 1) and the cant's second derivative
        (central differences: computed with a point of margin each side), so any split of
        the grid gives the whole grid's values to the last bit."""
        from ...curves import curve_tables
        from ...excitation import build_rail_geometry

        cfg, seed, random, profile = source
        x = self.grid_x[i0:i1]
        g = build_rail_geometry(cfg.excitation, x, cfg.vehicle.wheel_radius_m, seed,
                                random=random, profile=profile)
        rails = np.stack([-g["left_vertical_m"], -g["right_vertical_m"],  # kernel: z down
                          g["left_lateral_m"], g["right_lateral_m"]])
        if not np.all(np.isfinite(rails)):
            raise ValueError("rail geometry contains NaN or infinite values")
        lo, hi = max(i0 - 1, 0), min(i1 + 1, self.n_grid)  # the margin for the gradient
        ct = curve_tables(cfg.curve, self.grid_x[lo:hi])
        inner = slice(i0 - lo, i0 - lo + (i1 - i0))
        heading = ct["heading_rad"][inner]
        if i0 == 0:
            y_line = np.concatenate([[0.0], np.cumsum(0.5 * (heading[1:] + heading[:-1])
                                                      * self.grid_dx)])
        else:
            h_prev, y_prev = before
            inc = 0.5 * (heading + np.concatenate([[h_prev], heading[:-1]])) * self.grid_dx
            y_line = np.cumsum(np.concatenate([[y_prev], inc]))[1:]
        curve = np.stack([ct["curvature_1_per_m"][inner], ct["curvature_rate_1_per_m2"][inner],
                          ct["cant_angle_rad"][inner],
                          np.gradient(ct["cant_angle_rate_rad_per_m"], self.grid_dx)[inner],
                          heading, y_line])
        return rails, curve

    def get_state(self, b: int) -> dict:
        return super().get_state(b) | {"profile_source": self._profile_source[b]}

    def set_state(self, b: int, state: dict) -> None:
        super().set_state(b, state)
        if "profile_source" in state:
            self._profile_source[b] = state["profile_source"]

    def extend_profiles(self, ahead_m: float) -> float:
        """:meth:`VerticalModel.extend_profiles` for the rail geometry and the curve."""
        if not (math.isfinite(ahead_m) and ahead_m >= 0.0):
            raise ValueError(f"extend_profiles(ahead_m = {ahead_m}): must be a finite "
                             f"distance >= 0 m")
        if self.profile_lead_m is None:
            return math.inf
        margin = math.inf
        index = lambda x: int(math.ceil((x - self.grid_x0) / self.grid_dx))  # noqa: E731
        for b in range(self.n_envs):
            built = int(self.profile_built[b])
            need = min(self.n_grid, index(self.x_lead[b] + ahead_m) + 2)
            if built < need and self._profile_source[b] is not None:
                end = min(self.n_grid, index(self.x_lead[b] + ahead_m + self.profile_lead_m) + 2)
                rails, curve = self._geometry(self._profile_source[b], built, end,
                                              (self.curve[b, 4, built - 1],
                                               self.curve[b, 5, built - 1]))
                self.rails[b, :, built:end] = rails
                self.curve[b, :, built:end] = curve
                self.profile_built[b] = built = end
            if built < self.n_grid:
                x_built = self.grid_x0 + self.grid_dx * (built - 3)
                margin = min(margin, x_built - ahead_m - float(self.x_lead[b]))
        return margin

    # ------------------------------------------------------------------ vehicle
    @staticmethod
    def _vehicle_rows(v, a) -> dict:
        """The kernel's per-run vehicle arrays of config ``v`` (assembled as ``a``) and the
        static guess's (wheel load, primary and secondary static deflections)."""
        sp = v.spatial
        g = GRAVITY_M_PER_S2
        params = np.zeros(K.N_PARAMS)
        params[K.P_GRAVITY] = g
        params[K.P_YAW_C] = sp.yaw_damper_damping_Ns_per_m
        params[K.P_YAW_FSAT] = sp.yaw_damper_saturation_force_N or 0.0
        params[K.P_YAW_KS] = sp.yaw_damper_series_stiffness_N_per_m or 0.0
        params[K.P_BUMP_GAP] = sp.lateral_bump_stop_clearance_m
        params[K.P_BUMP_K] = sp.lateral_bump_stop_stiffness_N_per_m
        params[K.P_SPIN_INERTIA] = sp.wheelset_spin_inertia_kgm2
        P = a.wheel_load_N
        dp = (P - v.wheelset_mass_kg * g / 2) / v.primary_stiffness_N_per_m
        ds = (v.carbody_mass_kg * g / 4) / v.secondary_stiffness_N_per_m
        return {"K": a.K, "C": a.C, "body_mass": np.array([a.mass[dof(b, Z)] for b in range(7)]),
                "params": params, "guess": np.array([P, dp, ds])}

    def vehicle_config(self, env: int = 0):
        """Run ``env``'s vehicle: the scenario's with the values ``set_vehicle`` gave it."""
        v = self.scenario.vehicle
        top, sp = {}, {}
        for (name, section), value in zip(self.RANDOMISABLE.items(), self.vehicle_values[env],
                                          strict=True):
            if not math.isnan(value):
                (top if section == "vehicle" else sp)[name] = float(value)
        if not top and not sp:
            return v
        return dataclasses.replace(v, **top, spatial=dataclasses.replace(v.spatial, **sp))

    def set_vehicle(self, env: int, **values) -> None:
        """Per-run vehicle parameters (``RANDOMISABLE``; config names and units: per-body
        masses and inertias, per axle box / bogie side suspension values); unnamed ones
        revert to the config's. Re-assembles run ``env``'s 35-DOF vehicle; its nominal wheel
        loads follow at once (the static value), the static equilibrium at its reset."""
        env = self._check_env(env)
        row = np.full(len(self.RANDOMISABLE), np.nan)
        names = list(self.RANDOMISABLE)
        for name, value in values.items():
            if name not in self.RANDOMISABLE:
                raise ConfigError(f"vehicle parameter {name!r} cannot be set per run on the "
                                  f"spatial model; allowed: {', '.join(self.RANDOMISABLE)}")
            section = self.RANDOMISABLE[name]
            try:
                value = as_finite_number(value, "set_vehicle", f"{section}.{name}")
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            if "damping" in name:
                if not (math.isfinite(value) and value >= 0):
                    raise ConfigError(f"{section}.{name} = {value} must be >= 0")
            elif not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{section}.{name} = {value} must be > 0")
            row[names.index(name)] = value
        if np.array_equal(row, self.vehicle_values[env], equal_nan=True):
            return  # unchanged: keep the statics
        old = self.vehicle_values[env].copy()
        self.vehicle_values[env] = row
        try:
            v = self.vehicle_config(env)
            v.validate("vehicle")
            v.spatial.validate("vehicle.spatial")
        except ConfigError:
            self.vehicle_values[env] = old
            raise
        a = assemble_vehicle(v, GRAVITY_M_PER_S2)
        r = self._vehicle_rows(v, a)
        self.vehicle_K[env] = r["K"]
        self.vehicle_C[env] = r["C"]
        self.vehicle_mass[env] = a.mass
        self.body_mass[env] = r["body_mass"]
        self.vehicle_params[env] = r["params"]
        self.vehicle_statics[env] = r["guess"]
        self.dof_mass[env, :N_VEHICLE_DOF] = a.mass
        self.P0[env] = a.wheel_load_N  # until the reset's statics
        self.invalidate_statics()

    def nominal_wheel_loads(self, env: int = 0) -> np.ndarray:
        """Static wheel loads (N, (4, 2)) of run ``env``: from its static equilibrium at its
        last reset; after ``set_vehicle`` (before the reset) the vehicle's weight over 8."""
        return self.P0[env].copy()

    def mass_of(self, env: int = 0) -> np.ndarray:
        """Run ``env``'s diagonal generalised masses (``mass`` is run 0's)."""
        return self.dof_mass[env]

    @property
    def mass(self) -> np.ndarray:
        """Run 0's diagonal generalised masses (linearisation, modes; see ``mass_of``)."""
        return self.dof_mass[0]

    def _run_vehicle(self, env: int) -> K.VehicleArrays:
        bv = self._batch_vehicle
        return K.VehicleArrays(self.vehicle_K[env], self.vehicle_C[env],
                               self.vehicle_mass[env], self.body_mass[env], bv.body_x,
                               bv.body_height, bv.actuator_rows, bv.actuator_sign,
                               bv.yaw_damper_rows, bv.bump_rows, bv.stroke_rows,
                               self.vehicle_params[env])

    @property
    def _vehicle(self) -> K.VehicleArrays:
        """Run 0's kernel vehicle arrays (benchmarks, diagnostics)."""
        return self._run_vehicle(0)

    def _check_env(self, env) -> int:
        try:
            return self.check_run_index(env, "env")
        except ValueError as exc:
            raise ConfigError(f"{exc}: the batch has runs 0 to {self.n_envs - 1}") from None

    # ------------------------------------------------------------------ contact variants
    def _resolve_variant(self, spec) -> tuple:
        """A contact variant's full key (the scenario's values where ``spec`` names none)."""
        if spec is None:
            spec = {}
        if not isinstance(spec, dict):
            raise ConfigError(f"a contact variant must be a mapping of "
                              f"{', '.join(self.CONTACT_VARIANT_KEYS)}, got {spec!r}")
        unknown = sorted(set(spec) - set(self.CONTACT_VARIANT_KEYS))
        if unknown:
            raise ConfigError(f"unknown contact variant key(s) {', '.join(unknown)}; allowed: "
                              f"{', '.join(self.CONTACT_VARIANT_KEYS)}")
        sp = self.scenario.vehicle.spatial
        tsp = getattr(self.scenario.track, "spatial", None)
        full = {"wheel_profile": sp.wheel_profile, "back_to_back_m": sp.back_to_back_m,
                "rail_profile": tsp.rail_profile if tsp is not None else "60N",
                "rail_inclination": tsp.rail_inclination if tsp is not None else "1/40",
                "track_gauge_m": tsp.track_gauge_m if tsp is not None else 1.435,
                "gauge_depth_m": tsp.gauge_depth_m if tsp is not None else None}
        full.update(spec)
        from ...config import SpatialTrackConfig, SpatialVehicleConfig

        for key in ("back_to_back_m", "track_gauge_m", "gauge_depth_m"):
            if full[key] is None:
                continue
            cls = SpatialVehicleConfig if key == "back_to_back_m" else SpatialTrackConfig
            section = self.CONTACT_VARIANT_KEYS[key]
            try:
                full[key] = float(full[key])
            except (TypeError, ValueError):
                raise ConfigError(f"contact variant {section}.{key} must be a number, got "
                                  f"{full[key]!r}") from None
            lo, hi, inclusive = next(f for f in dataclasses.fields(cls)
                                     if f.name == key).metadata["range"]
            if not (math.isfinite(full[key]) and (full[key] >= lo if inclusive
                                                  else full[key] > lo) and full[key] <= hi):
                raise ConfigError(f"contact variant {section}.{key} = {full[key]!r} is outside "
                                  f"the allowed range {'[' if inclusive else '('}{lo:g}, "
                                  f"{hi:g}]")
        for key in ("wheel_profile", "rail_profile"):
            if not isinstance(full[key], str):
                raise ConfigError(f"contact variant {key} must be a preset name or a profile "
                                  f"file, got {full[key]!r}")
        return tuple(full[k] for k in self.CONTACT_VARIANT_KEYS)

    def _contact_tables(self, key: tuple):
        """(WheelsetOnTrack, WheelContactTable) of a resolved variant (built once per
        process: :func:`_shared_contact_tables`)."""
        if key not in self._contact_cache:
            self._contact_cache[key] = _shared_contact_tables(
                key, self.CONTACT_VARIANT_KEYS, float(self.scenario.vehicle.wheel_radius_m))
        return self._contact_cache[key]

    def set_contact_variants(self, variants) -> None:
        """The wheel-rail pairs the runs may roll on (equivalent-conicity randomisation): a
        list of mappings with optional keys ``CONTACT_VARIANT_KEYS`` (wheel_profile,
        back_to_back_m, rail_profile, rail_inclination, track_gauge_m, gauge_depth_m; the
        scenario's values where a key is left out). One wheel table per variant (on the
        same grid, stacked for the kernels). None or [] : the scenario's pair alone.
        Every run goes back to variant 0 (``set_contact`` picks another)."""
        if variants is None or (isinstance(variants, (list, tuple)) and len(variants) == 0):
            variants = [{}]
        if not isinstance(variants, (list, tuple)):
            raise ConfigError(f"contact variants must be a list of mappings, got {variants!r}")
        keys = [self._resolve_variant(v) for v in variants]
        built = [self._contact_tables(k) for k in keys]
        tabs = [t for _, t in built]
        t0 = tabs[0]
        for k, t in zip(keys, tabs, strict=True):
            if (t.values.shape != t0.values.shape or (t.y0, t.dy, t.phi0, t.dphi)
                    != (t0.y0, t0.dy, t0.phi0, t0.dphi)):
                spec = dict(zip(self.CONTACT_VARIANT_KEYS, k, strict=True))
                raise ConfigError(f"contact variant {spec}: its wheel table's grid differs "
                                  f"from the first variant's")
        self._variant_keys = keys
        self._contact_cache = {k: self._contact_cache[k] for k in keys}  # only those in use
        self._wheelsets = [ws for ws, _ in built]
        self._wheel_tables = tabs
        geometry = np.array([[t.y0, t.dy, t.phi0, t.dphi, t.nominal_radius_m,
                              t.wheel_reference_y_m, *map(float, ws.rail_reference)]
                             for ws, t in built], dtype=np.float64)
        # the kernels' own copy (the tables are shared between models: _shared_contact_tables)
        values = (t0.values[None].copy() if len(tabs) == 1
                  else np.ascontiguousarray(np.stack([t.values for t in tabs])))
        shared = self._contact_shared
        self._batch_contact = K.BatchContact(geometry, values, *shared, self.contact_variant)
        self._contacts = [K.ContactArrays(*map(float, geometry[k, :4]), values[k],
                                          *map(float, geometry[k, 4:]), *shared)
                          for k in range(len(tabs))]
        self.contact_variant[:] = 0
        self.invalidate_statics()

    @property
    def contact_variants(self) -> list[dict]:
        """The contact variants, resolved (every key, the scenario's where not given)."""
        return [dict(zip(self.CONTACT_VARIANT_KEYS, k, strict=True))
                for k in self._variant_keys]

    @property
    def n_contact_variants(self) -> int:
        return len(self._variant_keys)

    def set_contact(self, env: int, variant: int) -> None:
        """Run ``env`` rolls on contact variant ``variant`` (from its next reset: the
        statics follow it)."""
        env = self._check_env(env)
        try:
            k = as_whole_number(variant, "set_contact", "contact variant")
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        if not 0 <= k < len(self._variant_keys):
            raise ConfigError(f"contact variant {variant!r}: the model has variants 0 to "
                              f"{len(self._variant_keys) - 1}")
        if self.contact_variant[env] != k:
            self.contact_variant[env] = k
            self.invalidate_statics()

    def contact_variant_conicity(self, k: int, amplitude_m: float = 0.003,
                                 method: str = "harmonic") -> float:
        """Equivalent conicity tan(gamma_e) of contact variant ``k`` at ``amplitude_m``
        (``vtgym.contact.wheelset_conicity``; EN 15302's harmonic method by default)."""
        from ...contact.conicity import wheelset_conicity

        k = int(k)
        if not 0 <= k < len(self._variant_keys):
            raise ConfigError(f"contact variant {k}: the model has variants 0 to "
                              f"{len(self._variant_keys) - 1}")
        ck = (self._variant_keys[k], float(amplitude_m), method)
        if ck not in self._conicity_cache:
            self._conicity_cache[ck] = float(wheelset_conicity(self._wheelsets[k],
                                                               amplitude_m, method)[0])
        return self._conicity_cache[ck]

    def wheelset_geometry_of(self, env: int = 0):
        """The WheelsetOnTrack run ``env`` rolls on (its contact variant's)."""
        return self._wheelsets[int(self.contact_variant[env])]

    @property
    def wheelset_geometry(self):
        """Run 0's wheel-rail pair (``wheelset_geometry_of`` for another run)."""
        return self.wheelset_geometry_of(0)

    @property
    def wheel_table(self):
        """Run 0's wheel contact table."""
        return self._wheel_tables[int(self.contact_variant[0])]

    @property
    def _contact(self) -> K.ContactArrays:
        """Run 0's kernel contact arrays (benchmarks, diagnostics)."""
        return self._contacts[int(self.contact_variant[0])]

    def measurement(self, b: int = 0) -> dict:
        """As :meth:`CoupledModel.measurement`, with ``line_lateral_acc``
        (:meth:`line_lateral_acceleration`)."""
        out = super().measurement(b)
        out["line_lateral_acc"] = self.line_lateral_acceleration(b)
        return out

    def line_lateral_acceleration(self, b: int = 0) -> np.ndarray:
        """What the line's data and the speed predict the lateral accelerometers read (m/s^2,
        right +): the track's quasi-static a_u = v^2 kappa cos(theta) - g sin(theta) at the
        car body's centre, plus the frame's yaw acceleration v^2 kappa' times the lever
        above each bogie, then a_u at each bogie: (car body centre, front, rear, bogie
        front, rear), the points of ``carbody_lateral_accelerometer`` and
        ``bogie_lateral_accelerometer``. A vehicle has this from its track database and
        its odometry (as tilting trains do); subtracted from the readings it leaves the
        bodies' own motion and the gravity tilt of their roll on the track."""
        c, x0, dx = self.curve[b], self.grid_x0, self.grid_dx
        v2 = float(self.speed[b]) ** 2
        bx = self.assembly.body_x
        x_centre = float(self.x_lead[b] - bx[WHEELSET1])

        def a_u(x):
            th = K._interp(c, K.CURVE_CANT, x, x0, dx)
            return v2 * K._interp(c, K.CURVE_KAPPA, x, x0, dx) * math.cos(th) \
                - GRAVITY_M_PER_S2 * math.sin(th)

        centre = a_u(x_centre)
        yaw_acc = v2 * K._interp(c, K.CURVE_DKAPPA, x_centre, x0, dx)
        return np.array([centre, centre + bx[1] * yaw_acc, centre + bx[2] * yaw_acc,
                         a_u(x_centre + bx[1]), a_u(x_centre + bx[2])])

    def privileged_state(self, envs):
        """The vehicle's 35 DOF (``vehicle_dof_names``): positions and rates."""
        return (self.X[envs, :N_VEHICLE_DOF].copy(), self.V[envs, :N_VEHICLE_DOF].copy())

    def profile_ahead(self, envs, distances_m) -> np.ndarray:
        out = np.empty((len(envs), len(distances_m)))
        for r, b in enumerate(envs):
            z = -0.5 * (self.rails[b, 0] + self.rails[b, 1])
            out[r] = np.interp(self.x_lead[b] + np.asarray(distances_m), self.grid_x, z)
        return out

    # ------------------------------------------------------------------ forces
    def accelerations(self, X, V, x_lead, u=None, env: int = 0, out=None, out_P=None):
        out = np.zeros(self.n_dof) if out is None else out
        u = np.zeros(self.n_actuators) if u is None else np.asarray(u, float)
        K.accelerations(np.ascontiguousarray(X, float), np.ascontiguousarray(V, float), out,
                        float(x_lead), float(self.speed[env]), u, self._run_vehicle(env),
                        self._contacts[self.contact_variant[env]],
                        self._track_arrays, self._run_excitation(env), self.P0[env],
                        self._out_wheel, self._rail_state, self._wheel_basis, self._scratch,
                        self._frames, self.damper_force[env], self._fold_scratch,
                        self.creep_state[env])
        if out_P is not None:
            out_P[...] = self._out_wheel[..., 0]
        return out

    def jacobian(self, X, V, x_lead, env: int = 0, wrt: str = "x") -> np.ndarray:
        """dF/dX (or dF/dV) by central differences, as the base class's, in one compiled
        loop (:func:`kernels.fd_jacobian`): 2 n force evaluations without a Python call
        each (a 789-DOF Jacobian: ~40 % of a reset's time went to those calls)."""
        n = self.n_dof
        J = np.empty((n, n))
        h = 1e-9 if wrt == "x" else 1e-6
        K.fd_jacobian(np.ascontiguousarray(X, float), np.ascontiguousarray(V, float),
                      float(x_lead), float(self.speed[env]), np.zeros(self.n_actuators),
                      self._run_vehicle(env), self._contacts[self.contact_variant[env]],
                      self._track_arrays, self._run_excitation(env), self.P0[env],
                      self._out_wheel, self._rail_state, self._wheel_basis, self._scratch,
                      self._frames, self.damper_force[env], self._fold_scratch,
                      self.creep_state[env], self.dof_mass[env], h, wrt == "x", J)
        return J

    @single_blas_thread
    def step_map_stability(self, env: int = 0, rel_h: float = 1e-9,
                           min_frequency_hz: float = 20.0) -> dict:
        """The spectral radius of one physics step at run ``env``'s present state: the
        compiled step (Zhai's method, the yaw dampers' and the contacts' relaxed creep
        forces included) linearised by central differences on its whole state (X, V and
        the two accelerations it carries, the damper forces, the creep forces of the
        contacts it has) and analysed dense (~1 min for the ballasted track's 3,200 states).
        Where :meth:`state_stability` judges the step mode by mode from the continuous
        system, this is the step itself: a radius above 1 rings or grows at the step.
        Returns ``radius``, its ``growth_1_per_s`` (log radius / dt), ``frequency_hz`` (its
        angle / 2 pi dt) and largest ``states``; the same for the largest eigenvalue above
        ``min_frequency_hz`` as ``oscillatory``; the state counts. The run is left as it
        was."""
        b = self.check_run_index(env, "step_map_stability")
        snap = self.get_state(b)
        n = self.n_dof
        contact = np.isfinite(self.creep_state[b, ..., 3])  # the contacts it has
        n_creep = 3 * int(contact.sum())
        names = [f"{k}:{self.dof_names[i]}" for k in ("X", "V", "A", "Aprev") for i in range(n)]
        names += [f"damper_force[{e}]" for e in range(self.damper_force.shape[1])]
        idx = np.argwhere(contact)
        names += [f"creep[{i}{'LR'[s]} slot {k}].{c}" for i, s, k in idx
                  for c in ("Fx", "Fy", "Mz")]

        def pack():
            creep = self.creep_state[b][contact][:, :3].ravel()
            return np.concatenate([self.X[b], self.V[b], self.A[b], self.Aprev[b],
                                   self.damper_force[b], creep])

        def unpack(z):
            self.X[b], self.V[b] = z[:n], z[n:2 * n]
            self.A[b], self.Aprev[b] = z[2 * n:3 * n], z[3 * n:4 * n]
            nd = self.damper_force.shape[1]
            self.damper_force[b] = z[4 * n:4 * n + nd]
            cs = self.creep_state[b]
            cs[contact, :3] = z[4 * n + nd:].reshape(-1, 3)

        self.set_state(b, snap)
        z0 = pack()
        m = z0.size
        # the state in units that make the step's matrix O(1) (X, V dt, A dt^2; forces in
        # 10 kN): its eigenvalues are the step's, and an unbalanced matrix (dA/dX ~ omega^2
        # up to 1e9) gives the dense solver spurious ones above 1 (seen: 1.74 at 1/(2 dt)
        # where the run and a power iteration decay)
        nd = self.damper_force.shape[1]
        scale = np.concatenate([np.ones(n), np.full(n, 1.0 / self.dt),
                                np.full(2 * n, 1.0 / self.dt ** 2), np.full(nd, 1e4),
                                np.full(m - 4 * n - nd, 1e4)])

        def advance(z):
            self.set_state(b, snap)
            unpack(z)
            self.first[b] = False
            self.step(1)
            return pack()

        J = np.empty((m, m))
        for j in range(m):
            h = rel_h * scale[j]
            zp = z0.copy()
            zp[j] += h
            fp = advance(zp)
            zp[j] -= 2 * h
            fm = advance(zp)
            J[:, j] = (fp - fm) / (2 * rel_h) / scale  # D^-1 J D
        self.set_state(b, snap)
        lam, vec = np.linalg.eig(J)
        freq = np.abs(np.angle(lam)) / (2 * math.pi * self.dt)

        def report(k):
            top = [names[i] for i in np.argsort(-np.abs(vec[:, k]))[:4]]
            radius = float(abs(lam[k]))
            return {"radius": radius,
                    "growth_1_per_s": float(math.log(max(radius, 1e-300)) / self.dt),
                    "frequency_hz": float(freq[k]), "states": top}

        out = report(int(np.argmax(np.abs(lam))))
        osc = np.flatnonzero(freq > min_frequency_hz)
        if osc.size:  # the vibrations' worst (the slow drift of spins and yaw apart)
            out["oscillatory"] = report(int(osc[np.argmax(np.abs(lam[osc]))]))
        out.update(n_states=m, n_creep_states=n_creep)
        return out

    def forces(self, X, V, x_lead, u=None, env: int = 0, out_P=None):
        """Generalised forces M*A at one state of run ``env`` (its own masses)."""
        A = np.zeros(self.n_dof)
        self.accelerations(X, V, x_lead, u, env, A, out_P)
        return A * self.dof_mass[env]

    def contact_compressions(self, X, x_lead, env: int = 0) -> np.ndarray:
        """Each wheel's vertical approach to its rail (m; the kernel's contact search):
        positive in contact, negative the gap."""
        self.accelerations(X, np.zeros(self.n_dof), x_lead, None, env)
        return self._out_wheel[..., 2].ravel().copy()

    @property
    def static_dofs(self) -> np.ndarray:
        """All but the wheelsets' spin angles (they carry no static load)."""
        spin = {dof(WHEELSET1 + i, 3) for i in range(4)}
        return np.array([i for i in range(self.n_dof) if i not in spin])

    def _statics_key(self, env: int) -> bytes:
        """What run ``env``'s static solve depends on beyond the shared excitation: its
        vehicle and contact variant (runs alike share the chord Jacobian)."""
        return (self.vehicle_values[env].tobytes() + self.vehicle_K[env].tobytes()
                + self.vehicle_C[env].tobytes() + self.dof_mass[env].tobytes()
                + self.vehicle_params[env].tobytes() + self.vehicle_statics[env].tobytes()
                + int(self.contact_variant[env]).to_bytes(8, "little"))

    def static_equilibrium(self, x_lead: float = 0.0, env: int = 0,
                           max_iter: int = 60) -> np.ndarray:
        """The base class's solve; the chord Jacobian is kept for runs with the same
        vehicle and contact variant only."""
        key = self._statics_key(env)
        if key != self._static_key:
            CoupledModel.invalidate_statics(self)
            self._static_key = key
        return super().static_equilibrium(x_lead, env, max_iter)

    def invalidate_statics(self) -> None:
        super().invalidate_statics()
        self._static_key = None

    def _static_guess(self, x_lead: float, env: int):
        P, dp, ds = self.vehicle_statics[env]  # wheel load, primary, secondary deflection
        P = float(P)
        # Hertz approach at the centred tread contact, from the table's curvatures
        from ...contact.hertz import hertz_contact, relative_curvatures

        st = self.wheelset_geometry_of(env).solve(0.0)
        c = st.main("right")
        A_, B_ = relative_curvatures(c.rolling_radius_m, c.wheel_slope, c.wheel_curvature_1pm,
                                     c.rail_curvature_1pm)
        delta = hertz_contact(A_, B_, P).penetration_m
        X = np.zeros(self.n_dof)
        # the centred wheelset's centre touches at center_z_m (z down) from the rail top
        zw = st.center_z_m + self._contacts[self.contact_variant[env]].r0 + delta
        for i in range(4):
            X[dof(WHEELSET1 + i, Z)] = zw
        for j in range(2):
            X[dof(1 + j, Z)] = zw + dp
        X[dof(CARBODY, Z)] = zw + dp + ds
        return X, max(P, 1.0)

    # ------------------------------------------------------------------ runs
    def _strokes(self, X) -> np.ndarray:
        rows = self.assembly.stroke_rows
        s = rows @ X[:N_VEHICLE_DOF]
        return np.array([s[0], s[1], -0.5 * (s[2] + s[3]), -0.5 * (s[4] + s[5])])

    @single_blas_thread
    def reset(self, envs=None, quasi_static_velocity: bool = True,
              preroll_s: float | None = None) -> None:
        """Static equilibrium (Newton, contact included) a pre-roll before the start, the
        pre-roll integrated on the flat, perfectly aligned track there, clock restarted."""
        envs = list(range(self.n_envs)) if envs is None else list(envs)
        if not envs:
            return
        if preroll_s is None:
            preroll_s = self.scenario.numerics.preroll_s
        n_pre = int(round(preroll_s / self.dt))
        self.damper_force[np.array(envs)] = 0.0  # the statics and P0 without the last run's
        self.creep_state[np.array(envs)] = K.new_creep_state(1)[0]
        self._reset_runs(envs, n_pre, quasi_static_velocity)

    # a run's state after the flat part of its pre-roll, and what the pre-roll leaves
    PREROLLED = ("X", "V", "A", "Aprev", "t", "x_lead", "speed", "first", "stroke_ref", "P0",
                 "damper_force", "creep_state")
    PREROLL_RESULT = ("X", "V", "A", "Aprev", "first", "damper_force", "creep_state")

    def _preroll_plan(self, b: int, n_pre: int, quasi_static_velocity: bool):
        """(cache key or None, flat steps) of run b's pre-roll (see
        :meth:`CoupledModel._reset_runs`): none when it meets more than the run's vehicle,
        contact and speed: a support defect, or any irregularity or curvature on the grid
        behind the start."""
        if self.sup_tab.shape[1]:
            return None, 0
        n_flat = self._flat_preroll_steps(b, n_pre, (self.rails[b], self.curve[b]))
        if n_flat == 0:
            return None, 0
        return (self._statics_key(b), float(self.speed[b]), int(n_pre), int(n_flat),
                bool(quasi_static_velocity)), n_flat

    def _preroll_batch(self, fields: dict, n: int) -> K.BatchState:
        return K.BatchState(**fields, actuator_force=np.zeros((n, self.n_actuators)),
                            last=np.zeros((n, K.N_CHANNELS)))

    def _run_state(self, n_steps: int, state: K.BatchState, envs) -> None:
        """``n_steps`` unrecorded steps of a detached pre-roll batch of runs ``envs`` (which
        end at x_lead = 0: their grids up to 1 m past it suffice)."""
        n_profile = min(self.rails.shape[2], int(math.ceil((1.0 - self.grid_x0)
                                                           / self.grid_dx)) + 3)
        self._run(n_steps, 0, state, np.array(envs), np.zeros((len(envs), 0, K.N_CHANNELS)),
                  n_profile)

    def _static_start(self, envs, n_pre: int, quasi_static_velocity: bool) -> K.BatchState:
        """Runs ``envs`` at their static equilibrium a pre-roll before the start, moving
        quasi-statically; their static wheel loads P0 and strokes kept."""
        idx = np.array(envs)
        n = len(envs)
        X = np.zeros((n, self.n_dof))
        x_start = np.zeros(n)
        V = np.zeros_like(X)
        for j, b in enumerate(envs):
            x_start[j] = -self.speed[b] * n_pre * self.dt
            X[j] = self.static_equilibrium(x_start[j], env=b)
            if quasi_static_velocity and self.n_modes > 0 and self.speed[b] != 0.0:
                # the static deflection carried along at the run's speed (the moving-load
                # state); the vehicle starts at rest
                h = 1e-3
                Xp = self.static_equilibrium(x_start[j] + h, env=b)
                Xm = self.static_equilibrium(x_start[j] - h, env=b)
                V[j] = self.speed[b] * (Xp - Xm) / (2 * h)
                V[j, :N_VEHICLE_DOF] = 0.0
            self.accelerations(X[j], np.zeros(self.n_dof), x_start[j], None, b)
            self.P0[b] = self._out_wheel[..., 0]
            # the strokes as the recorder reads them: DOF plus the frames' offsets there
            self.stroke_ref[b] = self._strokes(X[j, :N_VEHICLE_DOF] + self._frames[2, 0])
        A = np.zeros_like(X)
        for j, b in enumerate(envs):
            A[j] = self.accelerations(X[j], V[j], x_start[j], None, b)
        return K.BatchState(X, V, A, np.zeros_like(X), np.zeros(n), x_start,
                            self.speed[idx].copy(), np.ones(n, dtype=np.bool_),
                            np.zeros((n, self.n_actuators)), self.stroke_ref[idx].copy(),
                            np.zeros((n, K.N_CHANNELS)), self.P0[idx].copy(), np.zeros((n, 4)),
                            K.new_creep_state(n))

    def _batch_state(self) -> K.BatchState:
        return K.BatchState(self.X, self.V, self.A, self.Aprev, self.t, self.x_lead, self.speed,
                            self.first, self.actuator_force, self.stroke_ref, self.last, self.P0,
                            self.damper_force, self.creep_state)

    def _kernel_args(self) -> tuple:
        return (self.dt, self._batch_state(), self._batch_vehicle, self._batch_contact,
                self._track_arrays, self._batch_excitation(None))

    def _run(self, n_steps, decimation, state, envs, rec, n_profile=None):
        kernel = self._pick_kernel(K, state.X.shape[0])
        veh, con = self._batch_vehicle, self._batch_contact
        if envs is not None:  # kernel run j is model run envs[j]
            idx = np.ascontiguousarray(envs, dtype=np.int64)
            veh = veh._replace(run=idx)
            con = con._replace(run=np.ascontiguousarray(self.contact_variant[idx]))
        kernel(int(n_steps), int(decimation), 1, self.dt, state, veh, con,
               self._track_arrays, self._batch_excitation(envs, n_profile), rec)

    def static_wheel_forces(self, x_lead: float = 0.0, env: int = 0) -> np.ndarray:
        """Wheel-rail forces (N, (4, 2)) at the static equilibrium of run ``env``."""
        X = self.static_equilibrium(x_lead, env=env)
        P = np.zeros((4, 2))
        self.forces(X, np.zeros(self.n_dof), x_lead, env=env, out_P=P)
        return P

    def describe(self) -> dict:
        ws = self.wheelset_geometry
        return {"model": self.name, "n_dof": self.n_dof, "track": self.track.kind,
                "n_rail_modes_per_family": self.n_modes,
                "wheel": ws.wheel.name, "rail": ws.rail.name,
                "creep_law": self.scenario.contact.creep_law, "dt_s": self.dt,
                "actuators": self.actuator_names,
                **({} if self.stability is None else self.stability)}


__all__ = ["SpatialModel", "Y", "Z"]
