# The earlier rl_ars_spatial (spatial_v1 version 4; the shipped one is now
# ars_residual_scheduled_spatial.yaml's, on the scheduled classical): Augmented Random Search
# (agents/ars.py) from a behaviour-cloned start (ars.warm_start, agents/behaviour_cloning.py),
# a gated linear residual on the lateral LQG with the strokes among its sensors, on the two
# lateral actuators of vtgym/SpatialActiveSuspension-v0 (the vertical ones passive).
# python -m agents.train --config configs/agents/ars_cloned_gated_lqg_strokes_spatial.yaml --seed 0
# (2.0 M env steps, 27 iterations, 30 min on one core of the shared 2-core machine)
# The base: lqg_lateral's weights with the strokes added to its sensors, 12-16 % better
# than lqg_lateral on spatial_v1's tangent cases but twice the modal skyhook's a_w in its
# curve, where it lets the car body onto the bump stops (docs/learning.md); not a suite
# controller then (now lqg_lateral_strokes). The policy: command = base + clip(M [x, w x])
# * 2 * limit, the sum clipped to
# the limit (residual_scale 2: the residual can override a base saturated the other way);
# x = (obs - mean) / std; w = min(1, RMS(curvature at the leading wheelset, 0.5 s) / 0.6),
# the observation in units of 1/5000 m: 0 on tangent track, 1 on any circle of R <= 8.3 km.
# The warm start (DAgger, three iterations): on tangent track the base itself, in the curve
# base + w (modal skyhook - base), the modal skyhook on the env's own velocity estimates
# (the suite's law: 0.0124 against 0.0126 m/s^2 in its curve), so that the search starts
# from the better classical law of each; then ARS against the better of lqg_lateral and
# modal_skyhook on each training profile (ratio_to_reference, hinge 2).
# Trained on what spatial_v1 runs, as three variants each iteration: tangent with the
# suite's LMA / 60N pair at 250-400 km/h; tangent with the high-conicity pair of
# high_conicity_320 at 300-335 km/h (below its 345.5 km/h critical speed; the base designed
# on that pair, as the suite's LQG is); the right-hand curve R 5000-7000 m with the suite's
# 590 m transitions over the suite's 12 s. Validated per variant (never on the suite's
# seeds): tangent at 250 / 350 / 400 km/h and high conicity at 320 on seeds 900001-2, the
# curve at 320 / 350 / 350 on 900001-3.
algo: ARS
seed: 0
total_timesteps: 2000000
env:
  model: spatial
  scenario: spatial
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005
  episode_s: 10.0
  velocity_estimates: true
  velocity_highpass_hz: 0.5
  actuator: lag
  actuators: [lateral]
  base_controller:
    type: lqg_lateral
    accelerometers: vehicle
    q_velocity: 1.0
    r_force: 0.1
    q_roll: 1.0
    sensors: [carbody_lateral_acc_front, carbody_lateral_acc_rear, bogie_lateral_acc_front,
              bogie_lateral_acc_rear, lateral_stroke_front, lateral_stroke_rear,
              lateral_stroke_rate_front, lateral_stroke_rate_rear]
  observe_base_state: true
  residual_scale: 2.0
  w_ride_lateral: 1.0
  w_derailment: 0.01
  w_axle_force: 0.01
  w_ride_vertical: 0.0
  w_wheel_load: 0.0
  w_effort: 0.002
env_variants:
  - speed_range_kmh: [250.0, 400.0]   # tangent, the suite's pair (LMA / 60N)
    eval: {seeds: [900001, 900002, 900001, 900002, 900001, 900002],
           speed_kmh: [250.0, 250.0, 350.0, 350.0, 400.0, 400.0]}
  - speed_range_kmh: [300.0, 335.0]   # tangent, the high-conicity pair, below its 345.5 km/h
    overrides: {vehicle.spatial.wheel_profile: S1002, vehicle.spatial.back_to_back_m: 1.360,
                track.spatial.track_gauge_m: 1.430}   # as high_conicity_320 (the base designed on it)
    eval: {seeds: [900001, 900002], speed_kmh: [320.0, 320.0]}
  - scenario: curve
    speed_range_kmh: [300.0, 350.0]
    curve_radius_range_m: [5000.0, 7000.0]
    overrides: {curve.start_m: 10.0}
    episode_s: 12.0         # as the suite's curve: the circle's first 5 s in the rollout
    eval: {seeds: [900001, 900002, 900003], speed_kmh: [320.0, 350.0, 350.0]}
ars:
  n_directions: 8
  top_directions: 4
  step_size: 0.005
  noise_std: 0.01
  episode_s: 4.0
  rollouts_per_iteration: 1
  objective: ratio_to_reference
  references: [lqg_lateral, modal_skyhook]
  hinge: 2.0
  gate: {observation: curvature_ahead_0m, window_s: 0.5, full_at: 0.6}
  warm_start:
    teachers:
      - null                # tangent: the base (a zero residual)
      - null
      - type: modal_skyhook # the curve: the modal skyhook on the env's velocity estimates
        velocity: estimated
        c_sway_Ns_per_m: 1.0e6
        c_yaw_Ns_per_m: 1.0e7
        highpass_hz: 0.5
    dagger_iterations: 3
    gated_labels: true
    rollouts: 1
    ridge: 1.0e-3
eval:
  seeds: [900001, 900002]
  speed_kmh: [300.0, 350.0]
  every_steps: 150000
out_dir: runs/ars_cloned_gated_lqg_strokes_spatial
