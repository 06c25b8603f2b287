algo: ARS
command: python -m agents.train --config configs/agents/ars_residual_scheduled_spatial.yaml
  --seed 0
env:
  actuator: lag
  actuators:
  - lateral
  base_controller: lqg_lateral_strokes_modal_skyhook
  control_dt_s: 0.005
  episode_s: 10.0
  model: spatial
  observe_base_state: true
  residual_scale: 1.0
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
iterations: 29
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
    - lqg_lateral_strokes_modal_skyhook
    rollouts_per_iteration: 1
    step_size: 0.005
    top_directions: 4
  env:
    actuator: lag
    actuators:
    - lateral
    base_controller: lqg_lateral_strokes_modal_skyhook
    control_dt_s: 0.005
    episode_s: 10.0
    model: spatial
    observe_base_state: true
    residual_scale: 1.0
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
  out_dir: runs/ars_residual_scheduled_spatial
  seed: 0
  total_timesteps: 2000000
validation:
- - 68000
  - 0.0
- - 272000
  - -0.008920530685317729
- - 408000
  - 0.007959186669955135
- - 544000
  - 0.03104430506471644
- - 680000
  - 0.07082502813817211
- - 884000
  - 0.12020254157337101
- - 1020000
  - 0.13369508298998864
- - 1156000
  - 0.12716321316698656
- - 1292000
  - 0.16633086206713463
- - 1428000
  - 0.15436057557457186
- - 1632000
  - 0.17302028740347442
- - 1768000
  - 0.1784175151367863
- - 1904000
  - 0.1914644779063266
- - 2040000
  - 0.20961666351975453
wall_time_s: 2865.513861179352
