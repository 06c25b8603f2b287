# A dipped rail joint at 20 m on an otherwise perfect track: the P1/P2 forces.
name: dipped_joint
vehicle: hs_passenger
track: ballasted
speed_kmh: 300.0
duration_s: 3.0
excitation:
  spectrum: null
  profile_file: null
  ramp_length_m: 10.0
  defects:
    - {type: dipped_joint, position_m: 20.0, total_angle_rad: 0.002, half_length_m: 0.5}
numerics:
  dt_s: 1.0e-4
  track_window: ring
  window_clearance_m: 20.0
  rail_shortest_half_wavelength_m: null
  rail_static_correction: true
  preroll_s: 0.2
  # every physics step: the record is to show the joint's P1 impact (a few hundred Hz to
  # kHz, under 1 ms wide)
  record_hz: null
control:
  control_rate_hz: 500.0
  actuator_force_limit_N: 10000.0
