algo: ARS
command: python -m agents.train --config configs/agents/ars_cloned_gated_lqg_strokes_spatial.yaml
  --seed 0
env:
  actuator: lag
  actuators:
  - lateral
  base_controller:
    accelerometers: vehicle
    q_roll: 1.0
    q_velocity: 1.0
    r_force: 0.1
    sensors:
    - carbody_lateral_acc_front
    - carbody_lateral_acc_rear
    - bogie_lateral_acc_front
    - bogie_lateral_acc_rear
    - lateral_stroke_front
    - lateral_stroke_rear
    - lateral_stroke_rate_front
    - lateral_stroke_rate_rear
    type: lqg_lateral
  control_dt_s: 0.005
  episode_s: 10.0
  model: spatial
  observe_base_state: true
  residual_scale: 2.0
  scenario: spatial
  speed_range_kmh:
  - 250.0
  - 400.0
  velocity_estimates: true
  velocity_highpass_hz: 0.5
  w_axle_force: 0.01
  w_derailment: 0.01
  w_effort: 0.002
  w_ride_lateral: 1.0
  w_ride_vertical: 0.0
  w_wheel_load: 0.0
iterations: 27
seed: 0
total_timesteps: 2000000
training_config:
  algo: ARS
  ars:
    episode_s: 4.0
    gate:
      full_at: 0.6
      observation: curvature_ahead_0m
      window_s: 0.5
    hinge: 2.0
    n_directions: 8
    noise_std: 0.01
    objective: ratio_to_reference
    references:
    - lqg_lateral
    - modal_skyhook
    rollouts_per_iteration: 1
    step_size: 0.005
    top_directions: 4
    warm_start:
      dagger_iterations: 3
      gated_labels: true
      ridge: 0.001
      rollouts: 1
      teachers:
      - null
      - null
      - c_sway_Ns_per_m: 1000000.0
        c_yaw_Ns_per_m: 10000000.0
        highpass_hz: 0.5
        type: modal_skyhook
        velocity: estimated
  env:
    actuator: lag
    actuators:
    - lateral
    base_controller:
      accelerometers: vehicle
      q_roll: 1.0
      q_velocity: 1.0
      r_force: 0.1
      sensors:
      - carbody_lateral_acc_front
      - carbody_lateral_acc_rear
      - bogie_lateral_acc_front
      - bogie_lateral_acc_rear
      - lateral_stroke_front
      - lateral_stroke_rear
      - lateral_stroke_rate_front
      - lateral_stroke_rate_rear
      type: lqg_lateral
    control_dt_s: 0.005
    episode_s: 10.0
    model: spatial
    observe_base_state: true
    residual_scale: 2.0
    scenario: spatial
    speed_range_kmh:
    - 250.0
    - 400.0
    velocity_estimates: true
    velocity_highpass_hz: 0.5
    w_axle_force: 0.01
    w_derailment: 0.01
    w_effort: 0.002
    w_ride_lateral: 1.0
    w_ride_vertical: 0.0
    w_wheel_load: 0.0
  env_variants:
  - eval:
      seeds:
      - 900001
      - 900002
      - 900001
      - 900002
      - 900001
      - 900002
      speed_kmh:
      - 250.0
      - 250.0
      - 350.0
      - 350.0
      - 400.0
      - 400.0
    speed_range_kmh:
    - 250.0
    - 400.0
  - eval:
      seeds:
      - 900001
      - 900002
      speed_kmh:
      - 320.0
      - 320.0
    overrides:
      track.spatial.track_gauge_m: 1.43
      vehicle.spatial.back_to_back_m: 1.36
      vehicle.spatial.wheel_profile: S1002
    speed_range_kmh:
    - 300.0
    - 335.0
  - curve_radius_range_m:
    - 5000.0
    - 7000.0
    episode_s: 12.0
    eval:
      seeds:
      - 900001
      - 900002
      - 900003
      speed_kmh:
      - 320.0
      - 350.0
      - 350.0
    overrides:
      curve.start_m: 10.0
    scenario: curve
    speed_range_kmh:
    - 300.0
    - 350.0
  eval:
    every_steps: 150000
    seeds:
    - 900001
    - 900002
    speed_kmh:
    - 300.0
    - 350.0
  out_dir: runs/ars_cloned_gated_lqg_strokes_spatial
  seed: 0
  total_timesteps: 2000000
validation:
- - 72000
  - -0.665521672908421
- - 288000
  - -0.48450735336418066
- - 432000
  - -0.19950769467270554
- - 576000
  - -0.3052001984662717
- - 720000
  - -0.2727735121487105
- - 864000
  - -0.13765332670004185
- - 1008000
  - -0.08812556671521488
- - 1152000
  - -0.04383520304547687
- - 1296000
  - -0.9874029014838829
- - 1440000
  - 0.040826446279926876
- - 1584000
  - -0.4197996724787921
- - 1728000
  - 0.03960719840053837
- - 1872000
  - 0.08302186941015716
- - 2016000
  - 0.13987903070810004
wall_time_s: 1770.3003549575806
