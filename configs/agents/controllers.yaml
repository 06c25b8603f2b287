# Controller specs for the benchmark (agents/registry.py). Units in the names; per bogie.
# Gains from `python -m agents.tune --seeds 1001,1002` (tuning seeds, never the
# benchmark's): mean change of the Wb-weighted car-body acceleration against passive over
# the vertical_v1 scenarios, with max P and max dP/P within +5 % of passive everywhere.
passive: {type: passive}
skyhook:            # Karnopp skyhook on top of the passive damper, estimated velocity
  type: skyhook     # swept 2e5..6.4e6: -15 % ... -74.5 % (3.2e6) ... -72 % (6.4e6)
  c_sky_Ns_per_m: 3.2e6
  velocity: estimated
  highpass_hz: 0.2
skyhook_privileged: # the same gain on the simulator's true absolute velocity
  type: skyhook
  c_sky_Ns_per_m: 3.2e6
  velocity: privileged
groundhook:         # damps the bogie's absolute motion. With the actuator in the secondary
  type: groundhook  # it does not lower dP/P on random track (every gain raised it; the
  c_gnd_Ns_per_m: 5.0e3   # least harm is kept); it does at the bogie mode (tests)
  velocity: estimated
  highpass_hz: 2.0
hybrid:             # skyhook + groundhook + passive-damper compensation: swept
  type: hybrid      # c_sky {8e5, 3.2e6} x kappa {0, 1} x c_gnd {1e4, 5e4}: -73.7 % best
  c_sky_Ns_per_m: 3.2e6
  c_gnd_Ns_per_m: 1.0e4
  damper_compensation: 0.0
  velocity: estimated
  highpass_hz: 0.2
lqg:                # LQR + Kalman filter on the linear design model with the actuator lag
  type: lqg         # swept r_force {1e-3, 1e-2, 1e-1} x q_stroke {0.01, 0.1, 1}: -77.8 %
  r_force: 0.01
  q_stroke: 0.01
skyhook_acc:        # the PD on the car body's absolute motion: the skyhook plus acceleration
  type: skyhook     # feedback u = -c_sky v - m_a a (acc_feedback_kg, a "sky mass"). Swept
  c_sky_Ns_per_m: 3.2e6   # c_sky {1.6e6, 3.2e6, 6.4e6} x m_a {0, 5e3, 1e4, 2e4, 3e4, 4e4} kg
  acc_feedback_kg: 2.0e4  # (python -m agents.tune --families skyhook_acc): -84.4 % here, -81.2
  velocity: estimated     # % at 1e4 (the issue's hand PD), -76.1 % at 0; at 3e4 it falls to
  highpass_hz: 0.2        # -42.9 % (the loop through the 15 Hz actuator lag gives out)
skyhook_acc_lqg:    # skyhook_acc on smooth track, the LQG where the actuator saturates: u = (1 - w)
  type: scheduled   # u_skyhook_acc + w u_lqg, w from 0 to 1 as the bogies' running RMS vertical
  smooth: skyhook_acc     # acceleration (1 s) goes from 0.6 to 1.6 m/s^2 (agents.scheduled).
  rough: lqg        # Swept zero_below {0.4, 0.6, 0.8, 1.0, 1.2} x full_at {1.0 ... 2.4} x window
  schedule: {channel: bogie_acc, window_s: 1.0, zero_below: 0.6, full_at: 1.6}
  # {0.5, 1, 3} s on the tuning seeds 1001-1003 of vertical_v1's cases: the Chinese spectrum
  # stays skyhook_acc's; the German one 0.77 / 0.88 / 0.92 of the better of the two at
  # 200 / 300 / 350 km/h (a switch, 1.2 to 1.4, 1.00 / 0.99 / 1.00)
rl_sac:
  type: policy
  path: agents/pretrained/sac_vertical.zip
rl_ars:             # ARS gated linear residual on skyhook_acc_lqg reading its LQG's estimate
  type: policy      # (configs/agents/ars_gated_scheduled_vertical.yaml, seed 0: 3.0 M env
  path: agents/pretrained/ars_vertical.zip   # steps, 12.5 min on one core); the gate split
  # by the front bogie's running RMS acceleration, the base alone where it is fully on;
  # validation seeds 900001-2 at the suite's speeds, both spectra: ratio_to_reference
  # +0.88 against the base (best of 88 iterations)
lateral_skyhook:    # per-bogie lateral skyhook on the vehicle's accelerometers (less the
  type: lateral_skyhook   # line data's a_u and its tilt; leaky integration); swept c_sky
  velocity: accelerometer # {3e5, 1e6, 3e6} x highpass {0.2, 0.5, 1.0} Hz: -73.7 % (Q/P
  c_sky_Ns_per_m: 1.0e6   # +9.3 %, H +10.3 %, curve 34.8 mm against passive's 34.2)
  highpass_hz: 0.2
modal_skyhook:      # sway and yaw of the car body damped separately
  type: modal_skyhook     # swept c_sway {3e5, 1e6} x c_yaw {3e6, 1e7} x highpass {0.5, 1}:
  velocity: accelerometer # -81.9 % (Q/P +12.4 %, H +16.0 %, curve 30.5 mm)
  c_sway_Ns_per_m: 1.0e6
  c_yaw_Ns_per_m: 1.0e7
  highpass_hz: 0.5
spatial_vertical_skyhook:  # vertical skyhook per bogie (N s/m per bogie, half on each side)
  type: spatial_skyhook    # swept c_sky {1.6e6, 3.2e6, 6.4e6, 1.28e7}: Wb -89.2 % at 6.4e6
  velocity: estimated      # (within +5 % on Q/P, H, dP/P); Wd lateral unchanged
  highpass_hz: 0.2
  c_sky_Ns_per_m: 6.4e6
modal_skyhook_vertical:    # the chosen modal skyhook + the chosen vertical skyhook ("both"):
  type: spatial_combined   # Wd -81.9 %, Wb -89.2 % (Q/P +12.1 %, H +16.4 %); its dP/P +5.1 %
  velocity: accelerometer  # is 0.1 point beyond the vertical +5 %: composed, not tuned, and
  c_sway_Ns_per_m: 1.0e6   # kept (the sweep record has it as not admissible)
  c_yaw_Ns_per_m: 1.0e7
  lateral_highpass_hz: 0.5
  c_sky_vertical_Ns_per_m: 6.4e6
  vertical_highpass_hz: 0.2
lqg_lateral:        # LQR + Kalman filter on the linearised lateral subsystem, designed at
  type: lqg_lateral # the scenario's speed, on the vehicle's accelerometers (the line data's
  accelerometers: vehicle  # a_u a known input, tilt and bias states in the filter);
  q_velocity: 1.0   # swept r_force {0.01, 0.1} x q_roll {0.3, 1, 3} (q_velocity 1):
  r_force: 0.1      # -86.1 % (Q/P +7.4 %, H +15.0 %, curve 23.4 mm); q_roll 0.3: -89.4 %
  q_roll: 1.0       # but its car-body roll mode less damped than passive's
lqg_lateral_strokes:  # lqg_lateral with the secondary lateral strokes and their rates among
  type: lqg_lateral   # its sensors: on tangent track 0.83 / 0.86 / 0.86 of lqg_lateral's a_w
  accelerometers: vehicle   # at 250 / 350 / 400 km/h (tuning seeds 1001-1003), high conicity
  q_velocity: 1.0     # 0.98; in the curve it lets the car body take its quasi-static offset
  r_force: 0.1        # onto the bump stops (2.0 of lqg_lateral's a_w there): a tangent law
  q_roll: 1.0
  sensors: [carbody_lateral_acc_front, carbody_lateral_acc_rear, bogie_lateral_acc_front,
            bogie_lateral_acc_rear, lateral_stroke_front, lateral_stroke_rear,
            lateral_stroke_rate_front, lateral_stroke_rate_rear]
lqg_lateral_strokes_modal_skyhook:  # lqg_lateral_strokes on tangent track, the modal
  type: scheduled     # skyhook in a curve, blended by the line data's |a_u| (the unbalanced
  smooth: lqg_lateral_strokes   # lateral acceleration, known ahead from the line's data):
  rough: modal_skyhook          # w = min(1, |a_u| / 0.2 m/s^2). Swept full_at {0.1, 0.2,
  schedule: {channel: line_lateral_acc, window_s: 0.0, zero_below: 0.0, full_at: 0.2}
  # 0.4} on the tuning seeds: 0.1 and 0.2 the same to three digits (the curve 0.99 of the
  # modal skyhook's a_w), 0.4 1.07; on tangent track and at high conicity it is
  # lqg_lateral_strokes
rl_ars_spatial:     # ARS gated linear residual on lqg_lateral_strokes_modal_skyhook, the
  type: policy      # scheduled classical (configs/agents/ars_residual_scheduled_spatial.yaml,
  path: agents/pretrained/ars_spatial.zip   # seed 0: 2.0 M env steps, 48 min on one core
  # beside another training); the lateral actuators, gated by the curvature at the leading
  # wheelset; validation ratio_to_reference +0.21 against the base (best of 29 iterations,
  # the last)
# rl_sac_spatial (SAC on the six spatial actuators, configs/agents/sac_spatial.yaml) is not
# shipped: on spatial_v1 it was worse than passive laterally (+15 % Wd a_w on the six
# held-out seeds), and a shipped policy must beat passive by >= 30 % on its primary ride
# axis (tests/test_shipped_policies.py)
