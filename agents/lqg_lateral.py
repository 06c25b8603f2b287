"""LQR / LQG lateral active suspension on the spatial model's linearised lateral subsystem.

Design model (:class:`LateralDesignModel`): the spatial model on rigid, perfect tangent
track, linearised about its centred running state at the design speed by
:func:`vtgym.hunting.state_matrix` (creep linearised at that speed, non-symmetric; the yaw
dampers' series-stiffness force states included), reduced to the lateral subsystem, which
the vehicle's left-right symmetry decouples from the vertical one:

* kept: lateral, roll and yaw of the car body and the two bogie frames, lateral and yaw of
  the four wheelsets (17 DOF: positions and velocities), and the yaw dampers' differential
  force per bogie (``(f_left - f_right) / 2``: the common part acts on pitch only);
* the wheelsets' roll (on their stiff contact springs: ~180 Hz on rigid track, above the
  control rate's Nyquist frequency) is eliminated quasi-statically (singular perturbation:
  its states follow the slow ones), so is nothing else: the vertical states (bounce, pitch,
  the spins, the common yaw-damper force) do not drive the lateral ones (checked: the
  coupling is below ``COUPLING_TOL`` of the kept block).

Inputs: the two lateral actuators (``B`` by central differences of ``model.forces`` in the
actuator force ``u``, the argument the force routine takes it through), with their
first-order lag (``actuator_bandwidth_hz``, 15 Hz default as :mod:`agents.lqg`) as two more
states driven by the commands. Disturbance: the track's alignment and cross-level under
each wheelset, first-order shaped white noise ``w' = -omega_0 w + sigma xi`` (``omega_0 =
2 pi v / lambda_c``), entering through the contact's stiffness and damping columns (the
Jacobian of the wheel-rail forces in the wheelset's lateral position or roll and their
rates, with the suspension's linear part taken out): eight states, independent.

* LQR: on the zero-order-hold discretisation at the control rate, minimise the integral of
  the car body's lateral accelerations squared (centre, above the bogies: the points the
  Wd-weighted ride index is evaluated at), ``q_velocity`` (v / velocity_ref)^2 of the
  car body's lateral velocity above the bogies (the low-frequency end Wd keeps),
  ``q_roll`` (roll rate / roll_rate_ref)^2, ``q_floor`` times the lateral accelerations at
  the floor (``floor_below_cg_m`` below the centre of gravity), ``q_stroke``
  (stroke / stroke_ref)^2 and ``r_force`` (u / force_ref)^2. The roll term matters: with
  the accelerations at the centre of gravity alone the optimum holds the centre of gravity
  still and lets the car body roll about it, on the primary springs and the anti-roll bar
  with little damping (a 0.9 Hz mode at zeta ~0.07, against the passive car body's least
  damped 0.17), which curve transitions excite.
* LQG: the same gain on a steady-state Kalman filter's estimate from the lateral sensors
  (``sensors``; default :data:`DEFAULT_SENSORS`: the car-body lateral accelerometers above
  the bogies, the bogie-frame lateral accelerometers and the lateral stroke rates),
  predicting with the commanded force, the actuator-force states replaced by the measured
  force (``last_action``) as in :mod:`agents.lqg`.

:meth:`LateralLQGController.damping_ratios` reports the least-damped oscillatory mode of the
design model without control and of the closed loop with the controller and its estimator
(the discrete loop's eigenvalues mapped back by ``log(z) / dt``), overall and per group
(car body, running gear) by where the mode's kinetic energy sits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vtgym.config import GRAVITY_M_PER_S2
from vtgym.physics.spatial.kernels import CHANNELS

from .lateral import (
    CENTRING_STIFFNESS_N_PER_M,
    LATERAL,
    N_ACTUATORS,
    StrokeCentring,
    check_positive,
)
from .lqg import closed_loop_state_std, discretise_van_loan, kalman_gain, lqr_gain

__all__ = ["LateralDesignModel", "LateralLQGController", "design_scenario", "quasi_static_tilt",
           "least_damped", "MIN_OSCILLATION_HZ"]

MIN_OSCILLATION_HZ = 0.5  # an oscillatory mode: |Im lambda| > 2 pi * this (as vtgym.hunting)
COUPLING_TOL = 1e-6  # relative size of the vertical -> lateral coupling that may be dropped
# the Kalman filter's default sensors: the accelerometers and the stroke rates. Left out:
# the strokes (in a curve they carry the quasi-static curving offset, which the design
# model, on tangent track, can only explain as a dynamic state: the filter then drives the
# actuators against the curving load into the bump stops) and the roll accelerometer (the
# model's roll channel is relative to the canted track frame: at a transition's end it
# carries the frame's roll-acceleration impulse, which a sampled filter takes for a roll)
DEFAULT_SENSORS = ("carbody_lateral_acc_front", "carbody_lateral_acc_rear",
                   "bogie_lateral_acc_front", "bogie_lateral_acc_rear",
                   "lateral_stroke_rate_front", "lateral_stroke_rate_rear")
# the sensors that read a curve's quasi-static part (with the vehicle's accelerometers)
ACCELEROMETER_SENSORS = ("carbody_lateral_acc_front", "carbody_lateral_acc_rear",
                         "bogie_lateral_acc_front", "bogie_lateral_acc_rear")
# "vehicle": what the accelerometers on a vehicle read (a_u and the gravity tilt in);
# "track_relative": the model's lateral accelerations relative to the track's own motion
ACCELEROMETER_MODES = ("vehicle", "track_relative")
CH_ROLL_ACC = CHANNELS.offset("carbody_roll_acc")  # in the measurement's channel row
BIAS_SCALE_M_S2 = 0.5  # the accelerometer biases' observation scale (a curve's a_u order)
RAIL_HALF_SPACING_M = 0.75  # b: cross-level c is the roll angle c / (2 b)


def design_scenario(scenario):
    """The scenario on rigid, perfect tangent track (the design model's linearisation)."""
    return scenario.replace(**{"track": "rigid", "curve": None, "excitation.spectrum": None,
                               "excitation.defects": [], "excitation.lateral_defects": [],
                               "excitation.support_defects": [],
                               "excitation.profile_file": None})


def least_damped(eigenvalues, groups=None, min_hz: float = MIN_OSCILLATION_HZ) -> dict:
    """The least-damped oscillatory eigenvalue (|Im| > 2 pi min_hz): {"damping_ratio",
    "frequency_hz", "eigenvalue"} overall and, with ``groups`` (a label per eigenvalue),
    per label (``{"by_group": {label: {...}}}``)."""
    lam = np.asarray(eigenvalues, complex)
    osc = np.abs(lam.imag) > 2 * math.pi * min_hz

    def pick(sel):
        idx = np.flatnonzero(sel & osc)
        if idx.size == 0:
            return None
        z = -lam[idx].real / np.abs(lam[idx])
        k = idx[int(np.argmin(z))]
        return {"damping_ratio": float(-lam[k].real / abs(lam[k])),
                "frequency_hz": float(abs(lam[k].imag) / (2 * math.pi)),
                "eigenvalue": complex(lam[k])}

    out = pick(np.ones(lam.shape, bool)) or {"damping_ratio": math.nan,
                                             "frequency_hz": math.nan, "eigenvalue": None}
    if groups is not None:
        g = np.asarray(groups)
        out["by_group"] = {str(lab): pick(g == lab) for lab in sorted(set(g.tolist()))}
    return out


@dataclass
class LateralDesignModel:
    """x' = A x + B u + G xi; performance z = Cz x + Dz u; sensors y = Cy x + Dy u.

    States (``state_names``): the 17 lateral DOF's positions, their velocities, the two
    differential yaw-damper forces (if the vehicle's yaw dampers have a series stiffness),
    the track inputs (alignment and cross-level under each wheelset) and, with the actuator
    lag, the two actuator forces (last). ``n_plant``: the states before the track inputs
    (the vehicle). ``Cz`` rows: ``PERFORMANCE_NAMES``; ``Cy`` rows: ``SENSOR_NAMES``."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    Cz: np.ndarray
    Dz: np.ndarray
    Cy: np.ndarray
    Dy: np.ndarray
    state_names: list
    n_plant: int
    speed_m_per_s: float
    kinetic: np.ndarray = field(repr=False)  # (n_states,): m_i on the velocity states
    group_of_velocity: list = field(repr=False, default_factory=list)  # label per state
    coupling: float = 0.0  # the largest dropped vertical -> lateral coupling (relative)
    # a curve's quasi-static lateral acceleration a_u (m/s^2) as an input: the frames'
    # load -m a_u on each body's lateral DOF (x' gets Ba a_u, the sensors Dya a_u)
    Ba: np.ndarray = field(repr=False, default=None)
    Dya: np.ndarray = field(repr=False, default=None)

    PERFORMANCE_NAMES = ("carbody_lateral_acc_centre", "carbody_lateral_acc_front",
                         "carbody_lateral_acc_rear", "carbody_lateral_vel_front",
                         "carbody_lateral_vel_rear", "lateral_stroke_front",
                         "lateral_stroke_rear", "floor_lateral_acc_centre",
                         "floor_lateral_acc_front", "floor_lateral_acc_rear",
                         "carbody_roll_rate")
    SENSOR_NAMES = ("carbody_lateral_acc_front", "carbody_lateral_acc_rear",
                    "carbody_roll_acc", "bogie_lateral_acc_front", "bogie_lateral_acc_rear",
                    "lateral_stroke_front", "lateral_stroke_rear",
                    "lateral_stroke_rate_front", "lateral_stroke_rate_rear")

    @classmethod
    def from_scenario(cls, scenario, speed_kmh: float | None = None,
                      actuator_bandwidth_hz: float | None = 15.0,
                      corner_wavelength_m: float = 100.0,
                      irregularity_rms_m: float = 1.0e-3, cross_level_rms_m: float = 1.0e-3,
                      floor_below_cg_m: float = 0.7,
                      accelerometer_tilt: bool = False) -> LateralDesignModel:
        """Linearise the scenario's spatial vehicle (on rigid track) at ``speed_kmh``
        (default: the scenario's speed). ``accelerometer_tilt``: the lateral accelerometer
        rows read what an accelerometer on the body reads, the gravity tilt -g phi of the
        body's roll included (else the lateral acceleration alone)."""
        if scenario.model != "spatial":
            raise ValueError(f"the lateral design model needs model = spatial, not "
                             f"{scenario.model!r}")
        speed_kmh = float(scenario.speed_kmh if speed_kmh is None else speed_kmh)
        check_positive("speed_kmh", speed_kmh)
        lin = _linearise(scenario, speed_kmh)
        track = _track_inputs(lin, speed_kmh, corner_wavelength_m, irregularity_rms_m,
                              cross_level_rms_m)
        red = _reduce_to_lateral(lin, track)
        out = _outputs(lin, red, floor_below_cg_m, accelerometer_tilt)
        A, B, G, names = red["A"], red["B"], red["G"], red["names"]
        Cz, Dz, Cy, Dy, Ba = out["Cz"], out["Dz"], out["Cy"], out["Dy"], out["Ba"]
        kin, grp = out["kin"], out["grp"]
        if actuator_bandwidth_hz is not None:  # the actuators' first-order lag as 2 states
            ntot, nw = A.shape[0], G.shape[1]
            wa = 2 * math.pi * check_positive("actuator_bandwidth_hz", actuator_bandwidth_hz)
            A = np.block([[A, B], [np.zeros((2, ntot)), -wa * np.eye(2)]])
            B = np.vstack([np.zeros((ntot, 2)), wa * np.eye(2)])
            G = np.vstack([G, np.zeros((2, nw))])
            Cz, Dz = np.hstack([Cz, Dz]), np.zeros_like(Dz)
            Cy, Dy = np.hstack([Cy, Dy]), np.zeros_like(Dy)
            Ba = np.concatenate([Ba, np.zeros(2)])
            names = names + ["force_lateral_front", "force_lateral_rear"]
            kin = np.concatenate([kin, np.zeros(2)])
            grp = grp + ["other", "other"]
        return cls(A, B, G, Cz, Dz, Cy, Dy, names, red["n_plant"], speed_kmh / 3.6, kin, grp,
                   red["coupling"], Ba, out["Dya"])

    @property
    def actuator_states(self) -> bool:
        return self.state_names[-1] == "force_lateral_rear"

    def plant_eigenvalues(self) -> np.ndarray:
        """The vehicle's eigenvalues without control (the alignment and actuator states,
        first-order and decoupled from it, left out)."""
        k = self.n_plant
        return np.linalg.eigvals(self.A[:k, :k])

    def quasi_static(self) -> np.ndarray:
        """The steady state per unit a_u (m/s^2) without control: -A^-1 Ba (a curve's
        circle: the bodies' offsets and roll on their suspension)."""
        return -np.linalg.solve(self.A, self.Ba)

    def discretise(self, dt_s: float):
        """(Ad, Bd, Qxi): zero-order hold of u, and the process-noise covariance of xi
        (unit intensity) over one step (Van Loan)."""
        return discretise_van_loan(self.A, self.B, self.G, dt_s)

    def mode_groups(self, vectors: np.ndarray) -> list[str]:
        """A label per eigenvector (columns): where its kinetic energy sits."""
        labels = []
        g = np.array(self.group_of_velocity)
        for j in range(vectors.shape[1]):
            e = self.kinetic * np.abs(vectors[:, j]) ** 2
            tot = e.sum()
            if tot <= 0:
                labels.append("other")
                continue
            shares = {lab: e[g == lab].sum() / tot for lab in ("carbody", "running_gear")}
            labels.append(max(shares, key=shares.get))
        return labels


def _lateral_dofs():
    """The design model's kept DOFs (car body and bogies: lateral, roll, yaw; wheelsets:
    lateral, yaw) and the wheelsets' roll DOFs it eliminates."""
    from vtgym.physics.spatial.vehicle import CARBODY, ROLL, WHEELSET1, YAW, Y, dof

    lat_dofs = ([dof(CARBODY, c) for c in (Y, ROLL, YAW)]
                + [dof(1 + j, c) for j in range(2) for c in (Y, ROLL, YAW)]
                + [dof(WHEELSET1 + i, c) for i in range(4) for c in (Y, YAW)])
    roll_dofs = [dof(WHEELSET1 + i, ROLL) for i in range(4)]
    return lat_dofs, roll_dofs


def _linearise(scenario, speed_kmh: float) -> dict:
    """The spatial model on rigid, perfect tangent track linearised about its steady
    running state at the speed (:func:`vtgym.hunting.state_matrix`), the two lateral
    actuators' input columns (exactly linear: central differences) and the generalised
    forces' Jacobians in positions and velocities with the suspension's linear part taken
    out (the contact's columns)."""
    from vtgym.hunting import state_matrix, steady_running_state
    from vtgym.physics import make_model

    cfg = design_scenario(scenario)
    span = 2 * (cfg.vehicle.half_bogie_spacing_m + cfg.vehicle.half_wheelbase_m)
    model = make_model(cfg, n_envs=1, distance_m=span + 50.0, check_stability=False)
    model.set_excitation(cfg, seed=0)
    Afull, lay = state_matrix(model, speed_kmh)
    X, V = steady_running_state(model, speed_kmh / 3.6)
    pos, npos, n, nf = lay["pos"], lay["n_pos"], lay["n_dof"], lay["n_force"]
    mass = model.mass
    nfull = Afull.shape[0]
    Bfull = np.zeros((nfull, 2))
    h = 1.0  # N
    for j in range(2):
        up, um = np.zeros(model.n_actuators), np.zeros(model.n_actuators)
        up[j], um[j] = h, -h
        fp = model.forces(X, V, 0.0, up, env=0)
        fm = model.forces(X, V, 0.0, um, env=0)
        Bfull[npos:npos + n, j] = (fp - fm) / (2 * h) / mass
    Jx = np.zeros((n, n))
    Jx[:, pos] = mass[:, None] * Afull[npos:npos + n, :npos]
    Jv = mass[:, None] * Afull[npos:npos + n, npos:npos + n]
    asm = model.assembly
    nv = asm.K.shape[0]
    Jcx, Jcv = Jx.copy(), Jv.copy()
    Jcx[:nv, :nv] += asm.K
    Jcv[:nv, :nv] += asm.C
    return {"Afull": Afull, "Bfull": Bfull, "Jcx": Jcx, "Jcv": Jcv, "pos": pos, "npos": npos,
            "n": n, "nf": nf, "nfull": nfull, "mass": mass, "asm": asm}


def _track_inputs(lin: dict, speed_kmh: float, corner_wavelength_m: float,
                  irregularity_rms_m: float, cross_level_rms_m: float) -> dict:
    """Alignment (the rails shifted laterally by w) and cross-level (the track rolled by
    theta = c / (2 b)) under each wheelset, each first-order shaped noise of corner
    ``2 pi v / corner_wavelength_m``: their columns in the full state's velocity rows."""
    from vtgym.physics.spatial.vehicle import ROLL, WHEELSET1, Y, dof

    npos, n, nfull, mass = lin["npos"], lin["n"], lin["nfull"], lin["mass"]
    Jcx, Jcv = lin["Jcx"], lin["Jcv"]
    omega0 = 2 * math.pi * (speed_kmh / 3.6) / corner_wavelength_m
    inputs = ([(dof(WHEELSET1 + i, Y), irregularity_rms_m) for i in range(4)]
              + [(dof(WHEELSET1 + i, ROLL), cross_level_rms_m / (2 * RAIL_HALF_SPACING_M))
                 for i in range(4)])
    nw = len(inputs)
    sig = np.array([rms * math.sqrt(2 * omega0) for _, rms in inputs])
    # the wheelset moved relative to the rail by -w: forces -Jc[:, d] w - Jcv[:, d] w'
    Ew = np.zeros((nfull, nw))  # velocity rows per unit w
    Gv = np.zeros((nfull, nw))  # velocity rows per unit xi (the white part of w')
    for i, (d, _) in enumerate(inputs):
        Ew[npos:npos + n, i] = (-Jcx[:, d] + omega0 * Jcv[:, d]) / mass
        Gv[npos:npos + n, i] = -Jcv[:, d] * sig[i] / mass
    return {"Ew": Ew, "Gv": Gv, "omega0": omega0, "sig": sig, "nw": nw}


def _reduce_to_lateral(lin: dict, track: dict) -> dict:
    """The reduction: the slow lateral states kept, the wheelsets' roll eliminated
    quasi-statically (singular perturbation), the vertical states dropped (checked not to
    drive the kept ones), the yaw dampers' differential force per bogie kept; then the
    plant with the track inputs' shaping states."""
    from vtgym.physics.spatial.vehicle import DOF_NAMES

    Afull, Bfull = lin["Afull"], lin["Bfull"]
    pos, npos, n, nf, nfull = lin["pos"], lin["npos"], lin["n"], lin["nf"], lin["nfull"]
    Ew, Gv, omega0, sig, nw = (track[k] for k in ("Ew", "Gv", "omega0", "sig", "nw"))
    lat_dofs, roll_dofs = _lateral_dofs()
    pos_index = {int(d): k for k, d in enumerate(pos)}

    def states_of(dofs):
        return [pos_index[d] for d in dofs] + [npos + d for d in dofs]

    # the force states: differential per bogie kept, common dropped (a basis change)
    Tf = np.eye(nfull)
    if nf:
        if nf != 4:
            raise ValueError(f"expected 4 yaw-damper force states, got {nf}")
        blk = np.array([[1, -1, 0, 0], [1, 1, 0, 0], [0, 0, 1, -1], [0, 0, 1, 1]]) * 0.5
        Tf[npos + n:, npos + n:] = blk  # new = blk @ old: (diff1, common1, diff2, common2)
    Tinv = np.linalg.inv(Tf)
    At = Tf @ Afull @ Tinv
    Bt, Ewt, Gvt = Tf @ Bfull, Tf @ Ew, Tf @ Gv
    keep = states_of(lat_dofs) + ([npos + n, npos + n + 2] if nf else [])
    fast = states_of(roll_dofs)
    rest = [i for i in range(nfull) if i not in set(keep) | set(fast)]
    sf = keep + fast
    # the dropped (vertical) states must not drive the kept ones (their columns in the
    # kept rows vanish; the lateral states may drive the vertical ones at second order)
    coupling = float(np.abs(At[np.ix_(sf, rest)]).max() / max(np.abs(
        At[np.ix_(sf, sf)]).max(), 1.0)) if rest else 0.0
    if coupling > COUPLING_TOL:
        raise RuntimeError(f"the vertical states drive the lateral ones (relative coupling "
                           f"{coupling:.2g} > {COUPLING_TOL:g}): the reduction does not hold")
    Ass, Asr = At[np.ix_(keep, keep)], At[np.ix_(keep, fast)]
    Ars, Arr = At[np.ix_(fast, keep)], At[np.ix_(fast, fast)]
    # quasi-static fast states: 0 = Ars x + Arr x_fast + (inputs)_fast
    S = np.linalg.solve(Arr, Ars)
    Ared = Ass - Asr @ S
    Sb = np.linalg.solve(Arr, Bt[fast])
    Bred = Bt[keep] - Asr @ Sb
    Se = np.linalg.solve(Arr, Ewt[fast])
    Ered = Ewt[keep] - Asr @ Se
    Sg = np.linalg.solve(Arr, Gvt[fast])
    Gred = Gvt[keep] - Asr @ Sg
    nk = len(keep)
    names = ([f"x:{DOF_NAMES[d]}" for d in lat_dofs] + [f"v:{DOF_NAMES[d]}" for d in lat_dofs]
             + ([f"yaw_damper_diff_{j + 1}" for j in range(2)] if nf else []))
    # the plant with the track inputs
    ntot = nk + nw
    A = np.zeros((ntot, ntot))
    A[:nk, :nk] = Ared
    A[:nk, nk:] = Ered
    A[nk:, nk:] = -omega0 * np.eye(nw)
    B = np.vstack([Bred, np.zeros((nw, 2))])
    G = np.vstack([Gred, np.diag(sig)])
    names += ([f"alignment_{i + 1}" for i in range(4)]
              + [f"cross_level_{i + 1}" for i in range(4)])
    return {"A": A, "B": B, "G": G, "names": names, "n_plant": nk, "coupling": coupling}


def _outputs(lin: dict, red: dict, floor_below_cg_m: float, accelerometer_tilt: bool) -> dict:
    """The design model's outputs in the kept DOFs (the fast roll states do not enter
    them): the LQR's (car-body accelerations at the three ride points, velocities above
    the bogies, strokes, floor accelerations, roll rate), the sensors', the line data's a_u
    input and its readings, and the kinetic-energy weights that classify modes."""
    from vtgym.physics.spatial.vehicle import CARBODY, N_BODY_DOF, ROLL, YAW, Y, dof

    A, B = red["A"], red["B"]
    asm, mass = lin["asm"], lin["mass"]
    lat_dofs, _ = _lateral_dofs()
    ntot, nl = A.shape[0], len(lat_dofs)
    li = {d: k for k, d in enumerate(lat_dofs)}
    lc = float(asm.body_x[1])
    acc_row = A[nl:2 * nl]  # the velocity rows: accelerations of the kept DOFs
    acc_u = B[nl:2 * nl]

    def point(dofw):  # a linear combination of kept DOFs {dof: weight}
        r = np.zeros(nl)
        for d, w in dofw.items():
            r[li[d]] += w
        return r

    P_cb = np.array([point({dof(CARBODY, Y): 1.0}),
                     point({dof(CARBODY, Y): 1.0, dof(CARBODY, YAW): lc}),
                     point({dof(CARBODY, Y): 1.0, dof(CARBODY, YAW): -lc})])
    # the same points at the floor, floor_below_cg_m under the centre of gravity
    # (a point h below the CG moves by y - h phi: z down, roll right side down +)
    P_fl = P_cb - floor_below_cg_m * point({dof(CARBODY, ROLL): 1.0})[None, :]
    P_bg = np.array([point({dof(1, Y): 1.0}), point({dof(2, Y): 1.0})])
    stroke = asm.stroke_rows[:2]
    full_other = set(range(stroke.shape[1])) - set(lat_dofs)
    if np.abs(stroke[:, sorted(full_other)]).max() > 1e-12:
        raise RuntimeError("the lateral strokes depend on a dropped DOF")
    P_st = stroke[:, lat_dofs]

    def on_pos(P):
        return np.hstack([P, np.zeros((P.shape[0], ntot - nl))])

    def on_vel(P):
        return np.hstack([np.zeros((P.shape[0], nl)), P,
                          np.zeros((P.shape[0], ntot - 2 * nl))])

    P_roll = point({dof(CARBODY, ROLL): 1.0})[None, :]
    Cz = np.vstack([P_cb @ acc_row, on_vel(P_cb[1:]), on_pos(P_st), P_fl @ acc_row,
                    on_vel(P_roll)])
    Dz = np.vstack([P_cb @ acc_u, np.zeros((4, 2)), P_fl @ acc_u, np.zeros((1, 2))])
    Cy = np.vstack([P_cb[1:] @ acc_row, P_roll @ acc_row, P_bg @ acc_row, on_pos(P_st),
                    on_vel(P_st)])
    if accelerometer_tilt:  # the specific force along the body's lateral axis
        g = GRAVITY_M_PER_S2
        Cy[0:2] -= g * on_pos(P_roll)
        Cy[3:5] -= g * on_pos(np.array([point({dof(1 + j, ROLL): 1.0}) for j in range(2)]))
    Dy = np.vstack([P_cb[1:] @ acc_u, P_roll @ acc_u, P_bg @ acc_u, np.zeros((4, 2))])
    # a_u: each body's frame pushes it by -m a_u laterally (at its centre of gravity);
    # the accelerometer rows read the kept DOFs' accelerations it adds
    Ba = np.zeros(ntot)
    for d in lat_dofs:
        if d % N_BODY_DOF == Y:
            Ba[nl + li[d]] = -1.0
    acc_a = Ba[nl:2 * nl]
    Dya = np.concatenate([P_cb[1:] @ acc_a, P_roll @ acc_a, P_bg @ acc_a, np.zeros(4)])
    # kinetic-energy weights (mode classification) on the velocity states
    kin = np.zeros(ntot)
    grp = ["other"] * ntot
    for d in lat_dofs:
        kin[nl + li[d]] = mass[d]
        grp[nl + li[d]] = "carbody" if d < 5 else "running_gear"
    return {"Cz": Cz, "Dz": Dz, "Cy": Cy, "Dy": Dy, "Ba": Ba, "Dya": Dya, "kin": kin,
            "grp": grp}


def quasi_static_tilt(scenario) -> float:
    """What the car body's lateral accelerometers read per unit a_u (m/s^2 per m/s^2) on
    a curve's circle beyond a_u itself: the gravity tilt of its steady roll on the
    suspension, -g phi_qs (the design model's quasi-static state at the scenario's speed;
    hs_passenger: 0.19)."""
    mdl = LateralDesignModel.from_scenario(scenario, accelerometer_tilt=True)
    row = mdl.SENSOR_NAMES.index("carbody_lateral_acc_front")
    return float(mdl.Cy[row] @ mdl.quasi_static() + mdl.Dya[row])


# the weights (>= 0; r_force > 0: the LQR needs R > 0) and the positive scales, noises
# and rates of LateralLQGController, checked by name before any design work
NONNEGATIVE = ("q_stroke", "q_velocity", "q_floor", "q_roll", "floor_below_cg_m", "r_force")


def _check_design_parameters(**kw) -> None:
    for n in NONNEGATIVE:
        v = kw[n]
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{n} = {v} must be >= 0 and finite")
    if kw["r_force"] <= 0:
        raise ValueError(f"r_force = {kw['r_force']} must be > 0 (the LQR needs R > 0)")
    for n, v in kw.items():
        if n not in NONNEGATIVE:
            check_positive(n, v)


class LateralLQGController:
    """LQR gain on a Kalman state estimate of the lateral design model (module doc).

    ``r_force`` weighs (u / force_ref)^2, ``q_stroke`` (stroke / stroke_ref)^2 and
    ``q_velocity`` (v / velocity_ref)^2 against the car-body lateral accelerations in
    m/s^2; ``*_noise`` are the sensor noise standard deviations the filter assumes
    (the bogie accelerometers' is large: they see the wheelsets' and the rails'
    high-frequency content the design model leaves out). ``speed_m_per_s``: the design
    speed. ``centring_onset_m`` (default 0.6 of the vehicle's bump-stop clearance),
    ``centring_stiffness_N_per_m``: the centring loop added to the LQR's force
    (:class:`agents.lateral.StrokeCentring`). Returns the six forces, the vertical ones
    zero.
    """

    models = ("spatial",)

    def __init__(self, scenario, speed_m_per_s: float | None = None,
                 control_rate_hz: float = 500.0, r_force: float = 0.1,
                 force_ref_N: float = 1.0e4, q_stroke: float = 0.01, stroke_ref_m: float = 0.02,
                 q_velocity: float = 0.0, velocity_ref_m_s: float = 0.01,
                 q_floor: float = 0.0, floor_below_cg_m: float = 0.7,
                 q_roll: float = 0.0, roll_rate_ref_rad_s: float = 0.01,
                 force_limit_N: float = math.inf, corner_wavelength_m: float = 100.0,
                 irregularity_rms_m: float = 1.0e-3, cross_level_rms_m: float = 1.0e-3,
                 acc_noise_m_s2: float = 0.002,
                 roll_acc_noise_rad_s2: float = 0.002,
                 bogie_acc_noise_m_s2: float = 0.5, stroke_noise_m: float = 2.0e-4,
                 stroke_rate_noise_m_s: float = 2.0e-3,
                 actuator_bandwidth_hz: float | None = 15.0, sensors=None,
                 name: str = "lqg_lateral", centring_onset_m: float | None = None,
                 centring_stiffness_N_per_m: float = CENTRING_STIFFNESS_N_PER_M,
                 accelerometers: str = "vehicle", bias_bandwidth_hz: float = 0.03):
        _check_design_parameters(
            q_stroke=q_stroke, q_velocity=q_velocity, q_floor=q_floor, q_roll=q_roll,
            floor_below_cg_m=floor_below_cg_m, r_force=r_force, force_ref_N=force_ref_N,
            stroke_ref_m=stroke_ref_m, velocity_ref_m_s=velocity_ref_m_s,
            roll_rate_ref_rad_s=roll_rate_ref_rad_s, control_rate_hz=control_rate_hz,
            corner_wavelength_m=corner_wavelength_m, irregularity_rms_m=irregularity_rms_m,
            cross_level_rms_m=cross_level_rms_m, acc_noise_m_s2=acc_noise_m_s2,
            roll_acc_noise_rad_s2=roll_acc_noise_rad_s2,
            bogie_acc_noise_m_s2=bogie_acc_noise_m_s2, stroke_noise_m=stroke_noise_m,
            stroke_rate_noise_m_s=stroke_rate_noise_m_s, bias_bandwidth_hz=bias_bandwidth_hz)
        if accelerometers not in ACCELEROMETER_MODES:
            raise ValueError(f"accelerometers = {accelerometers!r}; allowed: "
                             f"{', '.join(map(repr, ACCELEROMETER_MODES))}")
        self.accelerometers = accelerometers
        self.bias_bandwidth_hz = float(bias_bandwidth_hz)
        self.limit = check_positive("force_limit_N", force_limit_N, allow_inf=True)
        # the centring loop beside the LQR (agents.lateral.StrokeCentring): the strokes it
        # reads carry a curve's quasi-static offset, which the design model leaves out
        self.centring = StrokeCentring(
            StrokeCentring.onset_for(scenario) if centring_onset_m is None
            else centring_onset_m, centring_stiffness_N_per_m)
        self.name = name
        from vtgym.simulation import check_controller_model

        check_controller_model(self, scenario.model)  # a ConfigError naming both models
        self.control_rate_hz = float(control_rate_hz)
        self.dt = dt = 1.0 / control_rate_hz
        speed_kmh = None if speed_m_per_s is None else 3.6 * check_positive(
            "speed_m_per_s", speed_m_per_s)
        self.model = mdl = LateralDesignModel.from_scenario(
            scenario, speed_kmh, actuator_bandwidth_hz, corner_wavelength_m, irregularity_rms_m,
            cross_level_rms_m, floor_below_cg_m,
            accelerometer_tilt=accelerometers == "vehicle")
        self.speed_m_per_s = mdl.speed_m_per_s
        self.actuator_states = mdl.actuator_states
        Ad, Bd, Qxi = mdl.discretise(dt)
        Wz = np.diag([1.0, 1.0, 1.0] + [q_velocity / velocity_ref_m_s**2] * 2
                     + [q_stroke / stroke_ref_m**2] * 2 + [q_floor] * 3
                     + [q_roll / roll_rate_ref_rad_s**2])
        Ru = r_force / force_ref_N**2 * np.eye(2)
        Q = mdl.Cz.T @ Wz @ mdl.Cz * dt
        N = mdl.Cz.T @ Wz @ mdl.Dz * dt
        R = (mdl.Dz.T @ Wz @ mdl.Dz + Ru) * dt
        self.K, _ = lqr_gain(Ad, Bd, Q + 1e-12 * np.eye(Ad.shape[0]), R, N)
        noise = dict(zip(mdl.SENSOR_NAMES, [acc_noise_m_s2] * 2 + [roll_acc_noise_rad_s2]
                         + [bogie_acc_noise_m_s2] * 2 + [stroke_noise_m] * 2
                         + [stroke_rate_noise_m_s] * 2, strict=True))
        sensors = DEFAULT_SENSORS if sensors is None else tuple(sensors)
        unknown = [s for s in sensors if s not in noise]
        if unknown or not sensors:
            raise ValueError(f"sensors = {list(sensors)}: allowed (non-empty) "
                             f"{', '.join(mdl.SENSOR_NAMES)}")
        self.sensors = sensors
        self.sensor_idx = np.array([mdl.SENSOR_NAMES.index(s) for s in sensors])
        self.Cy, self.Dy = mdl.Cy[self.sensor_idx], mdl.Dy[self.sensor_idx]
        Rv = np.diag([noise[s] ** 2 for s in sensors])
        Qw = Qxi.copy()
        if self.actuator_states:  # the actuator forces are measured: not estimated
            Qw[-2:, -2:] += 1e-6 * np.eye(2)
        self.Rv = Rv
        self.Ad, self.Bd = Ad, Bd
        # the vehicle's accelerometers read a curve's quasi-static part (a_u) beside the
        # design model's motion: one random-walk bias per accelerometer, estimated by the
        # filter (offset-free estimation) and left to the centring loop, not the LQR; its
        # walk set so that a bias alone is tracked with a corner of bias_bandwidth_hz
        # (a scalar random walk in noise r: gain ~ sqrt(q / r), so q = (2 pi f dt)^2 r)
        biased = ([k for k, s in enumerate(sensors) if s in ACCELEROMETER_SENSORS]
                  if accelerometers == "vehicle" else [])
        n, nb = Ad.shape[0], len(biased)
        self.n_bias = nb
        E = np.zeros((len(sensors), nb))
        E[biased, np.arange(nb)] = 1.0
        q_bias = [(2 * math.pi * bias_bandwidth_hz * dt) ** 2 * noise[sensors[k]] ** 2
                  for k in biased]
        self.Ad_est = np.block([[Ad, np.zeros((n, nb))], [np.zeros((nb, n)), np.eye(nb)]])
        self.Bd_est = np.vstack([Bd, np.zeros((nb, 2))])
        self.Cy_est = np.hstack([self.Cy, E])
        # with the vehicle's accelerometers the line data's a_u is a known input: the
        # filter predicts the quasi-static state it causes (offsets, the bodies' roll and
        # its tilt in the readings) and the LQR acts on the deviation from it
        self.uses_line_data = accelerometers == "vehicle"
        if self.uses_line_data:
            Ba_d = discretise_van_loan(mdl.A, np.column_stack([mdl.B, mdl.Ba]), mdl.G, dt)[1]
            self.Bd_a = np.concatenate([Ba_d[:, 2], np.zeros(nb)])
            self.Dya = mdl.Dya[self.sensor_idx]
            self.x_qs_per_a_u = np.concatenate([mdl.quasi_static(), np.zeros(nb)])
        else:
            self.Bd_a = np.zeros(n + nb)
            self.Dya = np.zeros(len(sensors))
            self.x_qs_per_a_u = np.zeros(n + nb)
        self._a_u = 0.0
        Qw_est = np.block([[Qw, np.zeros((n, nb))], [np.zeros((nb, n)), np.diag(q_bias)]])
        self.K_est = np.hstack([self.K, np.zeros((2, nb))])  # the biases are not fed back
        self.L = kalman_gain(self.Ad_est, self.Cy_est, Qw_est + 1e-12 * np.eye(n + nb), Rv)
        # the actuator-force states in the estimate (replaced by the measured force)
        self._force_states = slice(n - 2, n)
        # the estimate as an observation (estimate()): each state over its closed-loop
        # standard deviation, the biases over a curve's a_u scale
        self.estimate_scale = np.concatenate([closed_loop_state_std(Ad, Bd, self.K, Qxi),
                                              np.full(nb, BIAS_SCALE_M_S2)])
        self._biased_names = tuple(f"bias:{sensors[k]}" for k in biased)
        self.reset()

    @property
    def estimate_names(self) -> tuple:
        """Names of :meth:`estimate`'s entries: the design model's states, then the
        accelerometer biases."""
        return tuple(self.model.state_names) + self._biased_names

    def estimate(self) -> np.ndarray:
        """What the LQR acts on, order one: the filter's estimate less the quasi-static
        state of the line's a_u (the deviation), each state over its standard deviation in
        the design model's closed loop, then the accelerometer biases (a curve's a_u as
        the vehicle feels it) over ``BIAS_SCALE_M_S2``. The memory a policy needs beside
        one frame of sensors (``EnvConfig.observe_base_state``; control.md section 7)."""
        deviation = self.x - self.x_qs_per_a_u * self._a_u
        return deviation / self.estimate_scale

    def command_sent(self, forces) -> None:
        """The command actually sent this step (N, the model's six actuators), for the
        next prediction (as an observer, ``EnvConfig.estimator``)."""
        self.u_cmd = np.asarray(forces, float).reshape(-1)[LATERAL].copy()

    def reset(self, seed=None):
        self.x = np.zeros(self.Ad_est.shape[0])
        self._started = False
        self._a_u = 0.0
        self.u_cmd = np.zeros(2)

    @property
    def accelerometer_bias(self) -> np.ndarray:
        """The filter's estimate of the accelerometers' quasi-static part (m/s^2, in the
        order of the biased sensors): a curve's a_u as the vehicle feels it."""
        return self.x[self.Ad.shape[0]:].copy()

    def measurement_vector(self, m) -> np.ndarray:
        roll = np.asarray(m["channels"], float)[CH_ROLL_ACC:CH_ROLL_ACC + 1]
        vehicle = self.accelerometers == "vehicle"
        if vehicle:  # the readings less the line data's a_u (the tilt left to the model)
            line = np.asarray(m["line_lateral_acc"], float)
            body = np.asarray(m["carbody_lateral_accelerometer"], float)[1:3] - line[1:3]
            bogie = np.asarray(m["bogie_lateral_accelerometer"], float) - line[3:5]
        else:
            body = np.asarray(m["carbody_lateral_acc"], float)[1:3]
            bogie = np.asarray(m["bogie_lateral_acc"], float)
        return np.concatenate([body, roll, bogie,
                               np.asarray(m["secondary_lateral_stroke"], float),
                               np.asarray(m["secondary_lateral_stroke_rate"], float)])

    def __call__(self, m) -> np.ndarray:
        u_prev = np.asarray(m["last_action"], float)[LATERAL]  # the force applied
        a_u = float(m["line_lateral_acc"][0]) if self.uses_line_data else 0.0
        if self._started:
            self.x = (self.Ad_est @ self.x + self.Bd_est @ (self.u_cmd if self.actuator_states
                                                            else u_prev)
                      + self.Bd_a * self._a_u)
        elif self.uses_line_data:  # a run may start in a curve: from its quasi-static state
            self.x = self.x_qs_per_a_u * a_u
        self._started = True
        self._a_u = a_u
        y = self.measurement_vector(m)[self.sensor_idx]
        self.x = self.x + self.L @ (y - self.Cy_est @ self.x - self.Dy @ u_prev
                                    - self.Dya * a_u)
        if self.actuator_states:
            self.x[self._force_states] = u_prev
        deviation = self.x - self.x_qs_per_a_u * a_u
        u_lat = np.clip(-self.K_est @ deviation + self.centring(m), -self.limit, self.limit)
        self.u_cmd = u_lat
        u = np.zeros(N_ACTUATORS)
        u[LATERAL] = u_lat
        return u

    # ------------------------------------------------------------------ analysis
    def closed_loop_matrix(self) -> np.ndarray:
        """The discrete closed loop of the design model with this controller: state
        (x_k, x_hat_{k-1}), the recursion of ``__call__`` (prediction with the command,
        update, the actuator states replaced by the plant's); x_hat holds the
        accelerometer biases after the design model's states (the plant has none)."""
        Ad, Bd, K, L = self.Ad, self.Bd, self.K_est, self.L
        Ae, Be, Ce = self.Ad_est, self.Bd_est, self.Cy_est
        C, D = self.Cy, self.Dy
        n, ne = Ad.shape[0], Ae.shape[0]
        keep = np.eye(ne)
        act = np.zeros((ne, n))
        if self.actuator_states:
            f = self._force_states
            keep[f, f] = 0.0
            act[f, f] = np.eye(2)
        # x_hat_k = keep [(I - L Ce)(Ae - Be K) x_hat_{k-1} + L C x_k - L D u_prev] + act x_k
        # with u_prev the plant's actuator force (lag states) or, without them, -K x_hat_{k-1}
        M1 = keep @ (np.eye(ne) - L @ Ce) @ (Ae - Be @ K)
        if not self.actuator_states:
            M1 = M1 + keep @ L @ D @ K
        M2 = keep @ L @ C + act
        top = np.hstack([Ad - Bd @ K @ M2, -Bd @ K @ M1])
        bot = np.hstack([M2, M1])
        return np.vstack([top, bot])

    def damping_ratios(self) -> dict:
        """Least-damped oscillatory modes (> 0.5 Hz) of the design model at the design
        speed: ``{"open_loop": ..., "closed_loop": ..., "speed_kmh"}``, each
        ``{"damping_ratio", "frequency_hz", "eigenvalue", "by_group": {"carbody": ...,
        "running_gear": ...}}`` (see :func:`least_damped`). The closed loop holds the
        plant's and the estimator's modes."""
        mdl = self.model
        k = mdl.n_plant
        lam, vec = np.linalg.eig(mdl.A[:k, :k])
        vec_full = np.zeros((mdl.A.shape[0], k), complex)
        vec_full[:k] = vec
        ol = least_damped(lam, mdl.mode_groups(vec_full))
        z, W = np.linalg.eig(self.closed_loop_matrix())
        keep = np.abs(z) > 1e-12
        z, W = z[keep], W[:, keep]
        lam_cl = np.log(z.astype(complex)) / self.dt
        n = self.Ad.shape[0]
        # classify by the plant part; the estimator's modes by the estimate part
        parts = np.where(np.linalg.norm(W[:n], axis=0) > 1e-6 * np.linalg.norm(W, axis=0),
                         0, 1)
        vecs = np.where(parts[None, :] == 0, W[:n], W[n:2 * n])  # (the biases apart)
        cl = least_damped(lam_cl, mdl.mode_groups(vecs))
        return {"speed_kmh": 3.6 * self.speed_m_per_s, "open_loop": ol, "closed_loop": cl}

    @classmethod
    def from_scenario(cls, scenario, **kw):
        kw.setdefault("control_rate_hz", scenario.control.control_rate_hz)
        kw.setdefault("force_limit_N", scenario.control.actuator_force_limit_N)
        return cls(scenario, **kw)
