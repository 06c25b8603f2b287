# Ablation of configs/agents/ars_residual_skyhook_vertical.yaml: no skyhook base (the linear
# policy alone, M = 0 is passive), the full force range; 1 M steps.
# python -m agents.train --config configs/agents/ars_ablation_no_base_vertical.yaml
algo: ARS
seed: 0
total_timesteps: 1000000
env:                      # gym.make kwargs of vtgym/VerticalActiveSuspension-v0
  scenario: default       # hs_passenger, ballasted, China HSR spectrum
  speed_range_kmh: [200.0, 350.0]
  spectrum_choices: [china_hsr, german_low]   # vertical_v1's two spectra
  references_by_spectrum:   # each spectrum's passive ride: both score about -1 per step
    german_low: {ride_reference: 1.53e-2}   # agents.calibrate_reward, 8 episodes, 300 km/h
  control_dt_s: 0.005     # 200 Hz (vertical_v1's rate)
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  # no base: the linear policy alone, starting passive
  residual_scale: 1.0
  w_wheel_load: 0.0       # ride only: the dynamic wheel load barely moves with these forces
  w_ride: 1.0
ars:
  n_directions: 8
  top_directions: 4
  step_size: 0.02
  noise_std: 0.03
  episode_s: 5.0
  rollouts_per_iteration: 2
eval:
  seeds: [900001, 900002, 900003, 900001, 900002, 900003]   # never the benchmark's
  speed_kmh: [250.0, 300.0, 350.0, 250.0, 300.0, 350.0]
  spectrum: [china_hsr, china_hsr, china_hsr, german_low, german_low, german_low]
  every_steps: 320000
out_dir: runs/ars_ablation_no_base_vertical
