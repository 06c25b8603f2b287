# The embedded default scenario: `vtgym simulate` with no arguments runs this.
name: default
vehicle: hs_passenger
track: ballasted
speed_kmh: 300.0
duration_s: 10.0
excitation:
  # A random rail profile from the Chinese high-speed (ballastless-track) spectrum over
  # 2-200 m wavelengths, drawn anew from the run's seed; no local defects.
  spectrum: china_hsr
  spectrum_band_m: [2.0, 200.0]
  rail: mean
  profile_file: null
  ramp_length_m: 10.0
  defects: []
numerics:
  dt_s: 1.0e-4
  track_window: ring
  window_clearance_m: 20.0
  rail_shortest_half_wavelength_m: null
  rail_static_correction: true
  preroll_s: 0.2
  # channels at 2 kHz (sleeper passing, P2, the car body); the indices at the physics rate
  record_hz: 2000.0
  record_forces_at_physics_rate: false
control:
  control_rate_hz: 500.0
  actuator_force_limit_N: 10000.0
