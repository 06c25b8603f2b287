"""What the vehicle's lateral accelerometers read in a curve (issue 33), against the line's
data: :meth:`SpatialModel.line_lateral_acceleration` carries the reading's kinematic part."""

import numpy as np


def test_the_line_data_carry_the_accelerometers_kinematic_part():
    """SpatialModel.line_lateral_acceleration (a_u from the curve's data and the speed,
    the frame's yaw acceleration times the lever above each bogie): subtracted from what
    the accelerometers read it leaves, beside the track-relative acceleration, only the
    gravity tilt of each body's roll on its track frame, -g_n phi (a transition, rigid
    track, 1 s in)."""
    import vtgym  # noqa: F401
    from vtgym import load_scenario
    from vtgym.physics import make_model
    from vtgym.physics.spatial.vehicle import CARBODY, ROLL, dof

    cfg = load_scenario("curve").replace(**{
        "model": "spatial", "track": "rigid", "excitation.spectrum": None,
        "speed_kmh": 250.0, "curve.radius_m": 2000.0, "curve.cant_mm": 100.0,
        "curve.start_m": 10.0, "curve.transition_in_m": 150.0})
    model = make_model(cfg, n_envs=1, distance_m=120.0)
    model.set_excitation(cfg, 0, None, random=False)
    model.reset()
    model.step(int(1.0 / model.dt))
    m = model.measurement(0)
    line = m["line_lateral_acc"]
    assert 0.1 < line[0] < 1.5  # in the transition: a real quasi-static part
    assert line[1] != line[2]  # the front ahead of the rear on the ramp
    tilt = m["carbody_lateral_accelerometer"] - m["carbody_lateral_acc"] - line[:3]
    phi = model.X[0, dof(CARBODY, ROLL)]
    assert np.allclose(tilt, -9.81 * phi, rtol=0.02, atol=1e-6)
