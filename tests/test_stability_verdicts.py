"""The hunting analysis gives a usable verdict (issue 33): steep cones and every shipped
wheel-rail pair give a result or an error naming the cause, the elastic track's modes are
told apart from the vehicle's, a non-linear sweep too short to judge says so, track
overrides on rigid track give one message, and the linear critical speed's dependence on
conicity and yaw damping against an independent planar model with Kalker's linear creep."""

import math

import numpy as np
import pytest
import scipy.optimize

from vtgym import hunting as H
from vtgym.config import ConfigError

CONE = "vehicle.spatial.wheel_profile"
YAW_DAMPER = "vehicle.spatial.yaw_damper_damping_Ns_per_m"
FLAT = {  # every body's CG at axle height: no lateral-roll coupling through the heights
    "vehicle.spatial.carbody_cg_above_secondary_m": 0.0,
    "vehicle.spatial.secondary_above_bogie_cg_m": 0.0,
    "vehicle.spatial.bogie_cg_above_axle_m": 0.0}


def _model(overrides):
    cfg, contact = H._hunting_setup("hunting", overrides, keep_lateral_defects=False)
    return H._build_model(cfg, contact=contact)


# ----------------------------------------------------------------------------- steep cones
@pytest.mark.parametrize("tan_gamma", [0.15, 0.2, 0.3])
def test_steep_cones_have_a_running_state_and_a_critical_speed(tan_gamma):
    """tan gamma 0.15 and 0.2 had failed at every speed with 'Singular matrix': from zero
    spin the cone's rolling-radius offset saturated the longitudinal creep and the Newton
    step ran into full slip. Now the running state rolls without creep at the contact's
    rolling radius and the bogie hunting mode crosses zero damping in the sweep."""
    m = _model({CONE: f"cone:{tan_gamma}"})
    v = 300 / 3.6
    X, V = H.steady_running_state(m, v)
    F = m.forces(X, V, 0.0)
    spin = H._spin_dofs()
    assert np.abs(F[m.static_dofs]).max() < 1e-2 and np.abs(F[spin]).max() < 1e-2
    assert np.allclose(V[spin], H._rolling_spin_rates(m, v), rtol=1e-3)
    crit = H.critical_speed_linear(speeds="200:500:50", model=m)
    assert crit["status"] == "crossing" and crit["mode"] == "running_gear"
    assert 250 < crit["speed_kmh"] < 450


def test_a_running_state_that_cannot_converge_names_the_dof_and_the_profile():
    m = _model({CONE: "cone:0.1"})
    with pytest.raises(RuntimeError, match=r"did not converge: residual .* N in .*cone:0.1"):
        H.steady_running_state(m, 300 / 3.6, tol_N=1e-30)  # a tolerance no state meets


@pytest.mark.slow
def test_every_shipped_wheel_rail_pair_gives_a_result_or_a_named_error():
    """Each wheel preset on each rail preset (the hunting vehicle, rigid track, the rail
    set through the rigid track's contact keys): a finite least-damped vehicle mode at
    300 km/h, or a ConfigError / RuntimeError that names the cause."""
    from vtgym.contact.profiles import rail_presets, wheel_presets

    results = {}
    for wheel in wheel_presets():
        for rail in rail_presets():
            try:
                row = H.linear_stability(speeds=[300.0], overrides={
                    CONE: wheel, "track.spatial.rail_profile": rail})[0]
            except (ConfigError, RuntimeError) as exc:
                assert len(str(exc)) > 20  # a sentence, not a bare numpy error
                results[wheel, rail] = str(exc)
                continue
            assert math.isfinite(row["max_real_1_per_s"])
            assert 0.3 < row["frequency_hz"] < 10.0
            results[wheel, rail] = row["max_real_1_per_s"]
    assert all(isinstance(r, float) for r in results.values()), results


# ----------------------------------------------------------------------------- track modes
@pytest.mark.slow
def test_track_modes_are_reported_apart_from_the_vehicles():
    """S1002 at gauge 1432 mm on ballasted track had read 'unstable already at 150 km/h'
    from a 680 Hz rail mode (+0.25 1/s: the creep pumped a rail whose velocity was missing
    from the creepages, issue 33). The track's modes are reported in their own columns,
    far above the vehicle's frequencies, and the criterion is the vehicle's: its modes are
    stable at 150 km/h; with the rail's velocity in the creepages the track's are damped."""
    rows = H.linear_stability(speeds=[150.0], overrides={
        "track": "ballasted", "track.spatial.track_gauge_m": 1.432})
    r = rows[0]
    assert r["max_real_kind"] != "track"
    assert r["max_real_1_per_s"] < 0
    assert r["track_max_real_frequency_hz"] > 20.0
    assert r["track_max_real_1_per_s"] < 0.0  # reported apart, and damped


def test_an_unstable_track_mode_is_flagged_not_taken_for_the_critical_speed():
    row = {"speed_kmh": 300.0, "least_damping_ratio": 0.05, "frequency_hz": 3.0,
           "mode": "running_gear", "max_real_1_per_s": -1.0, "hunting_damping_ratio": 0.05,
           "hunting_frequency_hz": 3.0, "track_max_real_1_per_s": 0.25,
           "track_max_real_frequency_hz": 680.0}
    lin = {"speed_kmh": None, "status": "stable", "bracket": (300.0, None)}
    text = H.HuntingResult("x", [row], lin).format_summary()
    assert "linear critical     none: stable up to 300 km/h" in text
    assert "track modes         UNSTABLE" in text and "680 Hz" in text


# ----------------------------------------------------------------------------- short sweeps
def _rows(**per_speed):
    return [dict({"speed_kmh": float(k)}, **v) for k, v in per_speed.items()]


def test_a_run_is_judged_only_when_its_time_constant_fits_the_run():
    def meas(amp, g):
        return {"amplitude_mm": amp, "growth": g, "off_rail": False, "leading_mm": amp}

    # 480 km/h on the preset: Re lambda = +0.053 1/s, a 1 mm disturbance reads 1.2 mm
    assert not H._resolved(meas(1.2, 0.053), 4.0, 0.05, start_mm=1.0)
    assert H._resolved(meas(1.2, 0.053), 20.0, 0.05, start_mm=1.0)  # 1/g = 19 s < 20 s
    assert H._resolved(meas(6.7, 0.0), 4.0, 0.05, start_mm=1.0)  # grew to a limit cycle
    assert H._resolved(meas(0.2, -0.35), 4.0, 0.05, start_mm=1.0)  # decays
    assert H._resolved(meas(6.7, -0.01), 4.0, 0.05)  # a limit cycle that holds
    assert not H._resolved(meas(6.0, -0.1), 4.0, 0.05)  # one that drifts slowly
    assert H._resolved({"off_rail": True, "growth": math.inf, "amplitude_mm": math.inf},
                       4.0, 0.05)


def test_a_verdict_resting_on_runs_too_short_is_undetermined():
    """No hysteresis among the judged runs and one run not judged: no verdict, and the
    summary names the run and its time constant; with judged hysteresis the verdict holds
    whatever the unjudged runs."""
    lin = {"speed_kmh": 474.6, "status": "crossing", "mode": "running_gear",
           "frequency_hz": 3.6}
    rows = _rows(**{
        "440": {"grows_up": False, "sustained_up": False, "resolved_up": True,
                "growth_up_1_per_s": -0.35, "sustained_down": False, "resolved_down": True,
                "growth_down_1_per_s": -0.4, "amplitude_down_mm": 0.1},
        "480": {"grows_up": True, "sustained_up": True, "resolved_up": False,
                "growth_up_1_per_s": 0.053, "sustained_down": True, "resolved_down": False,
                "growth_down_1_per_s": 0.06, "amplitude_down_mm": 1.3}})
    nl = H.critical_speed_nonlinear(rows)
    assert nl["speed_kmh"] is None  # the unjudged 480 km/h runs are no limit cycle
    case = H.classify(lin, nl, rows, 4.0)
    assert case.startswith("undetermined (runs too short to judge at 480 km/h")
    assert "18.9 s" in case and "4 s runs" in case
    for r in rows:
        r.update({k: 0.0 for k in ("least_damping_ratio", "frequency_hz", "max_real_1_per_s",
                                   "hunting_damping_ratio", "hunting_frequency_hz")})
        r["mode"] = "running_gear"
    text = H.HuntingResult("x", rows, lin, nl, None, {"duration_s": 4.0}).format_summary()
    assert "too short           2 run(s) not judged, 480 km/h up (1/|growth| 18.9 s)" in text
    assert "supercritical" not in text
    rows[0].update({"sustained_down": True, "growth_down_1_per_s": 0.0,
                    "amplitude_down_mm": 6.7})  # judged hysteresis at 440 km/h
    assert H.classify(lin, H.critical_speed_nonlinear(rows), rows, 4.0) == "subcritical"


@pytest.mark.slow
def test_the_issues_short_sweep_no_longer_reads_supercritical(capsys):
    """`vtgym hunting --speeds 360,400,440,480 --duration 4` had printed 'supercritical'
    and 463.8 km/h: the 480 km/h run's slow growth from the disturbance (1/g = 19 s) was
    taken for the limit cycle and followed down. Now that run is reported as not judged,
    the downward sweep starts from the flange-contact limit cycle, and the fold near
    376 km/h of the README's longer sweep is found: subcritical."""
    from vtgym.cli import main

    assert main(["hunting", "--speeds", "360,400,440,480", "--duration", "4"]) == 0
    text = capsys.readouterr().out
    assert "bifurcation         subcritical" in text
    assert "too short           1 run(s) not judged, 480 km/h up" in text
    nl = next(ln for ln in text.splitlines() if ln.startswith("non-linear critical"))
    assert 360 < float(nl.split()[2]) < 400


@pytest.mark.slow
def test_a_limit_cycle_start_that_leaves_the_rail_is_not_followed_down():
    """A flangeless cone (tan gamma 0.2) above its linear critical speed (347.5 km/h): the
    1 mm run grows slowly (not judged in 3 s), the 6 mm start leaves the rail. The
    downward sweep had followed the parked, centred run and read 0 mm; now the speed is
    marked off the rail downwards and no lower speed is read from it."""
    res = H.nonlinear_sweep("hunting", [330.0, 360.0], {CONE: "cone:0.2"}, duration_s=3.0,
                            refine=False)
    low, high = res["rows"]
    assert high["resolved_up"] is False and high["off_rail_down"]
    assert math.isnan(low["amplitude_down_mm"]) and not low["sustained_down"]


# ----------------------------------------------------------------------------- overrides
def test_track_overrides_on_rigid_track_give_one_message():
    """The rigid track has no elastic rail: a rail parameter is refused by name (the config
    layer had asked for the whole track.spatial section, then refused it as unknown); the
    contact-geometry keys set the wheel-rail pair."""
    for over in ({"track.spatial.rail_lateral_second_moment_m4": 5e-6},
                 {"track.spatial.track_gauge_m": 1.432,
                  "track.spatial.rail_lateral_second_moment_m4": 5e-6},
                 {"track.spatial": {"rail_lateral_second_moment_m4": 5e-6}}):
        with pytest.raises(ConfigError, match=r"^track.spatial.rail_lateral_second_moment_m4"
                                              r": the rigid track has no elastic rail"):
            H._hunting_setup("hunting", over)
    cfg, contact = H._hunting_setup("hunting", {"track.spatial.track_gauge_m": 1.432})
    assert cfg.track.type == "rigid" and contact == {"track_gauge_m": 1.432}
    with pytest.raises(ConfigError, match="track.spatial.track_gauge_m = 0.5 is outside"):
        H._build_model(cfg, contact={"track_gauge_m": 0.5})
    with pytest.raises(ConfigError, match="hunting_analysis"):
        H.hunting_scenario("hunting", {"track.spatial.track_gauge_m": 1.432})
    # on an elastic track the same keys go to its config as before
    cfg, contact = H._hunting_setup("hunting", {"track": "ballasted",
                                                "track.spatial.track_gauge_m": 1.432})
    assert contact == {} and cfg.track.spatial.track_gauge_m == 1.432


def test_a_rigid_tracks_gauge_reaches_the_contact():
    """Gauge 1432 mm with S1002 at 1360 mm back to back: the flangeway shrinks by 3 mm, the
    conicity rises and the linear critical speed falls (474.6 -> ~427 km/h)."""
    wide = H.critical_speed_linear(speeds="400:520:40", model=_model({}))
    tight = H.critical_speed_linear(speeds="360:520:40",
                                    model=_model({"track.spatial.track_gauge_m": 1.432}))
    assert tight["speed_kmh"] < 0.95 * wide["speed_kmh"]


# ----------------------------------------------------------------------------- independent
def planar_model(p: dict, speed_m_per_s: float) -> np.ndarray:
    """The state matrix of an independent planar model of the vehicle: car body, two
    bogies and four wheelsets, each lateral y and yaw psi (14 DOF; x forward, y right, z
    down), no roll, the suspension's springs and dampers as elements between body points
    at their lateral offsets (the primary per axle box, the secondary and yaw dampers per
    side), and Kalker's linear creep (f11, f22; no spin) on conical wheels of equivalent
    conicity lambda: per wheelset F_y = -2 f22 (y'/V - psi),
    M_z = -2 e f11 (e psi'/V + lambda y / r0) (Wickens's wheelset)."""
    n = 14
    M = np.diag([p["mc"], p["Icz"]] + [p["mb"], p["Ibz"]] * 2 + [p["mw"], p["Iwz"]] * 4)
    K = np.zeros((n, n))
    C = np.zeros((n, n))

    def element(entries, k, c=0.0):
        r = np.zeros(n)
        for i, a in entries:
            r[i] += a
        K[:] += k * np.outer(r, r)
        C[:] += c * np.outer(r, r)

    for j, xb in enumerate((p["l"], -p["l"])):
        yb, pb = 2 + 2 * j, 3 + 2 * j
        for s in (1.0, -1.0):
            element([(yb, 1), (0, -1), (1, -xb)], p["ksy"], p["csy"])  # secondary lateral
            element([(pb, -s * p["b2"]), (1, s * p["b2"])], p["ksx"])  # air spring, long.
            element([(pb, -s * p["byd"]), (1, s * p["byd"])], 0.0, p["cyd"])  # yaw damper
        for i, xw in enumerate((p["a"], -p["a"])):
            w = 6 + 2 * (2 * j + i)
            for s in (1.0, -1.0):
                element([(w, 1), (yb, -1), (pb, -xw)], p["kpy"])  # primary lateral
                element([(w + 1, -s * p["b1"]), (pb, s * p["b1"])], p["kpx"])  # long.
    V = speed_m_per_s
    for k in range(4):
        y, ps = 6 + 2 * k, 7 + 2 * k
        C[y, y] += 2 * p["f22"] / V
        K[y, ps] -= 2 * p["f22"]
        C[ps, ps] += 2 * p["e"] ** 2 * p["f11"] / V
        K[ps, y] += 2 * p["e"] * p["f11"] * p["lam"] / p["r0"]
    Mi = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])


def planar_critical_kmh(p: dict) -> float:
    def re(kmh):
        lam = np.linalg.eigvals(planar_model(p, kmh / 3.6))
        return lam[np.abs(lam.imag) > 2 * math.pi * H.MIN_OSCILLATION_HZ].real.max()

    v = np.arange(100.0, 1201.0, 20.0)
    r = np.array([re(x) for x in v])
    i = int(np.nonzero((r[:-1] < 0) & (r[1:] >= 0))[0][0])
    return scipy.optimize.brentq(re, v[i], v[i + 1], xtol=0.05)


def planar_parameters(model) -> dict:
    """The vehicle's parameters, and the contact's: the pair's small-amplitude equivalent
    conicity and contact half-distance, Kalker's coefficients of the centred contact's Hertz
    ellipse at the static wheel load (the contact library's Hertz and Kalker tables: the
    equations of motion are what is independent here)."""
    from vtgym.contact import wheelset_conicity
    from vtgym.contact.creep import kalker_coefficients
    from vtgym.contact.hertz import Material, hertz_contact, relative_curvatures

    sc = model.scenario
    v, sp, ct = sc.vehicle, sc.vehicle.spatial, sc.contact
    lam, e, _ = wheelset_conicity(model.wheelset_geometry, 1e-3)
    c = model.wheelset_geometry.solve(0.0).main("right")
    A, B = relative_curvatures(c.rolling_radius_m, c.wheel_slope, c.wheel_curvature_1pm,
                               c.rail_curvature_1pm)
    hz = hertz_contact(A, B, model.assembly.wheel_load_N / math.cos(c.contact_angle_rad),
                       Material(ct.shear_modulus_Pa, ct.poisson_ratio))
    c11, c22, _, _ = kalker_coefficients(hz.a_m / hz.b_m, ct.poisson_ratio)
    gab = ct.shear_modulus_Pa * hz.a_m * hz.b_m
    return dict(mc=v.carbody_mass_kg, Icz=sp.carbody_yaw_inertia_kgm2, mb=v.bogie_mass_kg,
                Ibz=sp.bogie_yaw_inertia_kgm2, mw=v.wheelset_mass_kg,
                Iwz=sp.wheelset_yaw_inertia_kgm2, l=v.half_bogie_spacing_m,
                a=v.half_wheelbase_m, ksy=sp.secondary_lateral_stiffness_N_per_m,
                csy=sp.secondary_lateral_damping_Ns_per_m,
                ksx=sp.secondary_longitudinal_stiffness_N_per_m,
                b2=sp.secondary_half_spacing_m, byd=sp.yaw_damper_half_spacing_m,
                cyd=sp.yaw_damper_damping_Ns_per_m,
                kpy=sp.primary_lateral_stiffness_N_per_m,
                kpx=sp.primary_longitudinal_stiffness_N_per_m, b1=sp.primary_half_spacing_m,
                f11=gab * c11, f22=gab * c22, e=e, lam=lam, r0=c.rolling_radius_m)


def _critical_pair(overrides):
    m = _model(overrides)
    crit = H.critical_speed_linear(speeds="150:800:50", model=m)
    assert crit["status"] == "crossing" and crit["mode"] == "running_gear"
    return crit["speed_kmh"], planar_critical_kmh(planar_parameters(m))


@pytest.mark.slow
def test_critical_speed_against_an_independent_planar_model():
    """The linear critical speed vs conicity (cones, tan gamma 0.05-0.3) and yaw damping,
    vtgym against the planar model (measured, yaw damper 1e5 N s/m, km/h):

    ========  =====================  ================================
    tan g     vtgym / planar         vtgym flat (CGs at axle height)
    ========  =====================  ================================
    0.05      398 / 459  (-13 %)     473  (+2.9 %)
    0.10      380 / 440  (-14 %)     445  (+1.3 %)
    0.15      367 / 410  (-11 %)     423  (+3.2 %)
    0.20      348 / 370  (-6 %)      398  (+7.4 %)
    0.25      329 / 330  (0 %)       375  (+14 %)
    0.30      312 / 291  (+7 %)      355  (+22 %)
    ========  =====================  ================================

    Where the planar model holds its assumptions (no roll, little spin: the bodies' CGs put
    at axle height in vtgym) the two agree within 4 % up to tan gamma 0.15 and part above
    it, vtgym higher. What the planar model leaves out and the cone makes large is the
    centred contact's spin creepage sin(delta)/r0 (0.11, 0.43, 0.62 1/m at tan gamma 0.05,
    0.2, 0.3): its lateral force per wheel is 2.3, 10, 15 kN (FASTSIM; 13, 59, 88 % of
    mu N), opposite on the two wheels, and it partly saturates the contact (SHE's lateral
    creep slope 91, 65, 50 % of Kalker's f22). The slope alone is not why vtgym is higher
    (the planar model with SHE's slopes falls to 205 km/h at 0.3): the rest comes with the
    spin forces themselves, which only the spatial model has (their preload acting through
    the contact geometry as the wheelset moves: not isolated here), and it depends on the
    creep law (vtgym flat, linear law: 533, 583, 581 km/h at 0.05, 0.2, 0.3, where SHE
    gives 473, 398, 355). With the real heights
    vtgym's critical speed is 11-14 % lower at small conicity: the car body's and bogies'
    roll couple into the lateral motion through the secondary suspension at its height (the
    planar model has none); the two errors cross near tan gamma 0.25, so agreement there is
    a coincidence. Both models show the yaw dampers' dominance: at 1e5 N s/m the critical
    speed falls with conicity, at 2e5 it rises from 0.05 to 0.1 (vtgym 457 -> 490,
    planar 567 -> 621 km/h), and doubling the damper raises it in both."""
    flat = {t: _critical_pair({CONE: f"cone:{t}", **FLAT}) for t in (0.05, 0.1, 0.15, 0.3)}
    for t in (0.05, 0.1, 0.15):
        assert flat[t][0] == pytest.approx(flat[t][1], rel=0.04), t
    assert flat[0.3][0] > 1.10 * flat[0.3][1]
    real = {t: _critical_pair({CONE: f"cone:{t}"}) for t in (0.05, 0.1, 0.15, 0.3)}
    for t in (0.05, 0.1, 0.15):
        assert 0.80 < real[t][0] / real[t][1] < 0.95, t
    for model in (0, 1):  # the same trend with conicity in both, at either height
        for series in (flat, real):
            v = [series[t][model] for t in (0.05, 0.1, 0.15, 0.3)]
            assert all(a > b for a, b in zip(v, v[1:], strict=False)), (model, v)
    stiff = {t: _critical_pair({CONE: f"cone:{t}", YAW_DAMPER: 2e5}) for t in (0.05, 0.1)}
    for model in (0, 1):
        assert stiff[0.1][model] > stiff[0.05][model]  # the trend turns with the damper
        for t in (0.05, 0.1):
            assert stiff[t][model] > 1.10 * real[t][model]
