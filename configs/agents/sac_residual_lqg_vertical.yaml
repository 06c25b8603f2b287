# SAC residual on the tuned LQG (vertical task), ride-only reward: the action, scaled to
# 10 % of the force limit, adds to the LQG's command; the actor starts at a zero residual
# with an exploration std of 0.1 (of the residual's range) and a low entropy target.
# python -m agents.train --config configs/agents/sac_residual_lqg_vertical.yaml
algo: SAC
seed: 0
n_envs: 8
total_timesteps: 200000
torch_threads: 1
env:                      # gym.make kwargs of vtgym/VerticalActiveSuspension-v0
  scenario: default
  speed_range_kmh: [200.0, 350.0]
  control_dt_s: 0.005     # 200 Hz
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  base_controller: lqg
  residual_scale: 0.1     # +-1 kN
  w_wheel_load: 0.0       # the dynamic wheel load barely moves with secondary forces: noise
  w_ride: 1.0
policy_init: {zero_mean: true, initial_std: 0.1}
algo_kwargs:
  learning_rate: 1.0e-4
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 256    # SAC acts uniformly at random before this: keep it short
  target_entropy: -6.0    # 3 nats per action below SAC's default -dim(A): little exploration
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003]
  speed_kmh: [250.0, 300.0, 350.0]
  every_steps: 20000
out_dir: runs/sac_residual_lqg_vertical
