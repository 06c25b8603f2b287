algo: ARS
command: python -m agents.train --config configs/agents/ars_gated_scheduled_vertical.yaml
  --seed 0
env:
  actuator: lag
  base_controller: skyhook_acc_lqg
  control_dt_s: 0.005
  episode_s: 10.0
  observe_base_state: true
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
  w_effort: 0.0
  w_ride: 1.0
  w_wheel_load: 0.0
iterations: 88
seed: 0
total_timesteps: 3000000
training_config:
  algo: ARS
  ars:
    episode_s: 5.0
    gate:
      base_when_full: true
      full_at: 0.6
      observation: bogie_acc_front
      split: true
      window_s: 1.0
      zero_below: 0.35
    hinge: 2.0
    n_directions: 8
    noise_std: 0.03
    objective: ratio_to_reference
    references:
    - skyhook_acc_lqg
    rollouts_per_iteration: 2
    step_size: 0.005
    top_directions: 4
  env:
    actuator: lag
    base_controller: skyhook_acc_lqg
    control_dt_s: 0.005
    episode_s: 10.0
    observe_base_state: true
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
    w_effort: 0.0
    w_ride: 1.0
    w_wheel_load: 0.0
  eval:
    every_steps: 192000
    seeds:
    - 900001
    - 900002
    - 900001
    - 900002
    - 900001
    - 900002
    - 900001
    - 900002
    - 900001
    - 900002
    - 900001
    - 900002
    spectrum:
    - china_hsr
    - china_hsr
    - china_hsr
    - china_hsr
    - china_hsr
    - china_hsr
    - german_low
    - german_low
    - german_low
    - german_low
    - german_low
    - german_low
    speed_kmh:
    - 200.0
    - 200.0
    - 300.0
    - 300.0
    - 350.0
    - 350.0
    - 200.0
    - 200.0
    - 300.0
    - 300.0
    - 350.0
    - 350.0
  out_dir: runs/ars_gated_scheduled_vertical
  seed: 0
  total_timesteps: 3000000
validation:
- - 34000
  - 0.0
- - 238000
  - 0.35325230821951276
- - 442000
  - 0.6881305279905682
- - 612000
  - 0.665059999297478
- - 816000
  - 0.6631855151729708
- - 1020000
  - 0.868674757853284
- - 1190000
  - 0.7745523513295876
- - 1394000
  - 0.8793301849310214
- - 1598000
  - 0.6631325340189994
- - 1768000
  - 0.5891243197913384
- - 1972000
  - 0.49386012315783256
- - 2176000
  - 0.558464312415994
- - 2346000
  - 0.325187460748217
- - 2550000
  - 0.5070858668002808
- - 2754000
  - 0.38760707337514333
- - 2924000
  - 0.46432140138596106
- - 3026000
  - 0.580035854670462
wall_time_s: 749.235996723175
