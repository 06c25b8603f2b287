# TD3 residual on the tuned skyhook, ride-only reward normalised by its running return std, +-1 kN, slow actor.
# TD3 residual on the tuned LQG (vertical task): the action, scaled to 20 % of the force
# limit (residual_scale), adds to the LQG's command (env option base_controller); the actor
# starts at a zero residual (the policy starts as the LQG) and explores with a Gaussian
# noise of 10 % of the residual's range.
# python -m agents.train --config configs/agents/td3_residual_lqg_vertical.yaml
algo: TD3
seed: 0
n_envs: 8
total_timesteps: 200000
torch_threads: 1
env:                      # gym.make kwargs of vtgym/VerticalActiveSuspension-v0
  scenario: default       # hs_passenger, ballasted, China HSR spectrum
  speed_range_kmh: [200.0, 350.0]
  control_dt_s: 0.005     # 200 Hz
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  base_controller: skyhook  # configs/agents/controllers.yaml: 3.2 MN s/m, estimated v
  w_wheel_load: 0.0       # the dynamic wheel load barely moves with secondary forces: noise
  w_ride: 1.0
  residual_scale: 0.1     # the residual: +-1 kN of the 10 kN actuator
action_noise_std: 0.1     # 100 N
policy_init: {zero_mean: true}
algo_kwargs:
  learning_rate: 1.0e-4
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 256    # TD3 acts uniformly at random before this: keep it short
  policy_delay: 16        # the actor moves 16x slower than the critic learns
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003]   # validation seeds (never the benchmark's)
  speed_kmh: [250.0, 300.0, 350.0]
  every_steps: 20000
checkpoint_every_steps: 100000
out_dir: runs/td3_residual_skyhook_vertical_norm
normalize_reward: true
