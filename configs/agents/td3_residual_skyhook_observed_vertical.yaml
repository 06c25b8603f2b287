# Residual TD3 on the tuned skyhook that observes the skyhook's command (vertical task),
# trained on both vertical_v1 spectra.
# python -m agents.train --config configs/agents/td3_residual_skyhook_observed_vertical.yaml --seed 0
# Why observe the base: on the rough German spectrum at 300-350 km/h the 3.2 MN s/m skyhook
# saturates the 10 kN actuator (bang-bang forces; LQG is 40 % better there); a residual that
# sees the command can back off where it saturates, instead of reconstructing the command
# from the sensors. Result (README, learning section): it drifted below its base,
# -0.070 -> -0.084 ... -0.092 per step. The rest as td3_residual_skyhook_vertical_norm.yaml: the residual
# (+-3 kN, residual_scale 0.3) starts at zero, explores with 10 % of its range, a slow actor
# (policy_delay 16), the ride-only reward, each spectrum's reward normalised by its own
# passive ride (references_by_spectrum), then by the running return std.
algo: TD3
seed: 0
n_envs: 8
total_timesteps: 300000
torch_threads: 1
env:                      # gym.make kwargs of vtgym/VerticalActiveSuspension-v0
  scenario: default       # hs_passenger, ballasted, China HSR spectrum
  speed_range_kmh: [200.0, 350.0]
  spectrum_choices: [china_hsr, german_low]   # vertical_v1's two spectra (its seeds held out)
  references_by_spectrum:   # each spectrum's passive ride: both score about -1 per step
    german_low: {ride_reference: 1.53e-2}   # agents.calibrate_reward, 8 episodes, 300 km/h
  control_dt_s: 0.005     # 200 Hz (vertical_v1's rate)
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  base_controller: skyhook  # configs/agents/controllers.yaml: 3.2 MN s/m, estimated v
  observe_base_command: true
  residual_scale: 0.3
  w_wheel_load: 0.0
  w_ride: 1.0
action_noise_std: 0.1
policy_init: {zero_mean: true}
normalize_reward: true
algo_kwargs:
  learning_rate: 1.0e-4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 256    # TD3 acts uniformly at random before this: keep it short
  policy_delay: 16
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003, 900001, 900002, 900003]   # never the benchmark's
  speed_kmh: [250.0, 300.0, 350.0, 250.0, 300.0, 350.0]
  spectrum: [china_hsr, china_hsr, china_hsr, german_low, german_low, german_low]
  every_steps: 25000
checkpoint_every_steps: 300000
out_dir: runs/td3_residual_skyhook_observed_vertical
