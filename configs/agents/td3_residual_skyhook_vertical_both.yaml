# Residual TD3 on the skyhook (+-1 kN) trained on both vertical_v1 spectra, each spectrum's
# reward normalised by its own passive ride (references_by_spectrum), then by the return std.
# Residual TD3 on the tuned skyhook (vertical task): the shipped learned vertical policy.
# python -m agents.train --config configs/agents/td3_residual_skyhook_vertical.yaml --seed 0
# The recipe (each part measured; see the README's learning section):
#  - residual control on the tuned skyhook (env base_controller: skyhook, 3.2 MN s/m per
#    bogie on the estimated car-body velocity), the residual scaled to +-1 kN of the 10 kN
#    actuator (residual_scale 0.1), the actor starting at a zero residual (policy_init);
#  - the ride-only reward (w_wheel_load 0: the dynamic wheel load barely moves with
#    secondary forces and only adds noise to the critic's targets), normalised by the
#    running std of the discounted return (normalize_reward);
#  - TD3 with a slow actor (policy_delay 16) and exploration noise of 10 % of the residual.
algo: TD3
seed: 0
n_envs: 8
total_timesteps: 200000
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
  base_controller: skyhook
  residual_scale: 0.1
  w_wheel_load: 0.0
  w_ride: 1.0
action_noise_std: 0.1
policy_init: {zero_mean: true}
normalize_reward: true
algo_kwargs:
  learning_rate: 1.0e-4
  buffer_size: 400000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 256    # TD3 acts uniformly at random before this: keep it short
  policy_delay: 16
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003]   # validation seeds (never the benchmark's)
  speed_kmh: [250.0, 300.0, 350.0]
  every_steps: 20000
checkpoint_every_steps: 200000
out_dir: runs/td3_res_sky01_refs
