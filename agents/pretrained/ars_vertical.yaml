algo: ARS
command: python -m agents.train --config configs/agents/ars_residual_skyhook_vertical.yaml
  --seed 0 (then copy runs/ars_residual_skyhook_vertical/best_model.zip and .yaml
  here as ars_vertical.zip and .yaml)
env:
  actuator: lag
  base_skyhook_Ns_per_m: 3200000.0
  control_dt_s: 0.005
  episode_s: 10.0
  references_by_spectrum:
    german_low:
      ride_reference: 0.0153
  residual_scale: 0.5
  scenario: default
  spectrum_choices:
  - china_hsr
  - german_low
  speed_range_kmh:
  - 200.0
  - 350.0
  velocity_estimates: true
  w_ride: 1.0
  w_wheel_load: 0.0
iterations: 93
seed: 0
total_timesteps: 3000000
training_config:
  algo: ARS
  ars:
    episode_s: 5.0
    n_directions: 8
    noise_std: 0.03
    rollouts_per_iteration: 2
    step_size: 0.02
    top_directions: 4
  env:
    actuator: lag
    base_skyhook_Ns_per_m: 3200000.0
    control_dt_s: 0.005
    episode_s: 10.0
    references_by_spectrum:
      german_low:
        ride_reference: 0.0153
    residual_scale: 0.5
    scenario: default
    spectrum_choices:
    - china_hsr
    - german_low
    speed_range_kmh:
    - 200.0
    - 350.0
    velocity_estimates: true
    w_ride: 1.0
    w_wheel_load: 0.0
  eval:
    every_steps: 320000
    seeds:
    - 900001
    - 900002
    - 900003
    - 900001
    - 900002
    - 900003
    spectrum:
    - china_hsr
    - china_hsr
    - china_hsr
    - german_low
    - german_low
    - german_low
    speed_kmh:
    - 250.0
    - 300.0
    - 350.0
    - 250.0
    - 300.0
    - 350.0
  out_dir: runs/ars_residual_skyhook_vertical
  seed: 0
  total_timesteps: 3000000
validation:
- - 32000
  - -0.06947342056661683
- - 352000
  - -0.04058489948238371
- - 672000
  - -0.03823307851742198
- - 992000
  - -0.038674879018660215
- - 1312000
  - -0.04093155956848726
- - 1632000
  - -0.037842175790038624
- - 1952000
  - -0.0430077911546192
- - 2272000
  - -0.041830060809700496
- - 2592000
  - -0.05262437586354866
- - 2912000
  - -0.042777200418785244
- - 3008000
  - -0.04042405931188284
wall_time_s: 944.8627445697784
