# Not shipped: the first run of the recipe that ships as rl_ars_spatial
# (ars_cloned_gated_lqg_strokes_spatial.yaml); its best-validation policy loses the suite's
# curve, 1.15 of the modal skyhook, on the bump stops (docs/learning.md). Augmented Random Search
# (agents/ars.py) from a behaviour-cloned start (ars.warm_start, agents/behaviour_cloning.py),
# a gated linear residual on the lateral LQG with the strokes among its sensors, on the two
# lateral actuators of vtgym/SpatialActiveSuspension-v0 (the vertical ones passive).
# python -m agents.train --config configs/agents/ars_cloned_gated_lqg_strokes_spatial_short_curve.yaml --seed 0
# The base: lqg_lateral's weights with the strokes added to its sensors, 12-16 % better
# than lqg_lateral on spatial_v1's tangent cases but twice the modal skyhook's a_w in its
# curve, where it lets the car body onto the bump stops (docs/learning.md); not a suite
# controller. The policy: command = base + clip(M [x, w x]) * 2 * limit, the sum clipped to
# the limit (residual_scale 2: the residual can override a base saturated the other way);
# x = (obs - mean) / std; w = min(1, RMS(curvature at the leading wheelset, 0.5 s) / 0.6),
# the observation in units of 1/5000 m: 0 on tangent track, 1 on any circle of R <= 8300 m.
# The warm start (DAgger, three iterations): on tangent track the base itself, in the curve
# base + w (modal skyhook - base), the modal skyhook on the env's own velocity estimates
# (the suite's law: 0.0124 against 0.0126 m/s^2 in its curve), so that the search starts
# from the better classical law of each; then ARS against the better of lqg_lateral and
# modal_skyhook on each training profile (ratio_to_reference, hinge 2).
# Trained on the ballasted track, the suite's LMA / 60N pair and the high-conicity S1002
# pair of high_conicity_320 (contact_choices, tangent), and a right-hand curve R 5000-7000 m
# with the suite's 590 m transitions (9 s: the transition's end within the rollout, not
# the circle's 3 s more of the suite's 12 s case); validated on two episodes per variant.
algo: ARS
seed: 0
total_timesteps: 1500000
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
  contact_choices:
    - {}
    - {wheel_profile: S1002, back_to_back_m: 1.360, track_gauge_m: 1.430}
env_variants:
  - {}
  - scenario: curve
    speed_range_kmh: [300.0, 350.0]
    contact_choices: null
    curve_radius_range_m: [5000.0, 7000.0]
    overrides: {curve.start_m: 10.0}
    episode_s: 9.0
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
out_dir: runs/ars_cloned_gated_lqg_strokes_spatial_short_curve
