# Residual TD3 on the lateral LQG (spatial task, lateral actuators): the recipe of
# td3_residual_skyhook_vertical.yaml on the best classical lateral controller.
# python -m agents.train --config configs/agents/td3_residual_lqg_lateral_spatial.yaml
# Trained on the rigid-track spatial model for sample budget (the benchmark is ballasted).
algo: TD3
seed: 0
n_envs: 8
total_timesteps: 200000
torch_threads: 1
env:                      # gym.make kwargs of vtgym/SpatialActiveSuspension-v0
  model: spatial
  scenario: spatial_rigid
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005     # 200 Hz (spatial_v1's rate)
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  actuators: [lateral]
  base_controller: lqg_lateral
  residual_scale: 0.1     # +-1 kN
  w_wheel_load: 0.0       # lateral ride, Q/P and H only: vertical terms off (no vertical
  w_ride_vertical: 0.0    # actuators enabled)
action_noise_std: 0.1
policy_init: {zero_mean: true}
normalize_reward: true
algo_kwargs:
  learning_rate: 1.0e-4
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 256
  policy_delay: 16
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003]
  speed_kmh: [300.0, 350.0, 400.0]
  every_steps: 20000
checkpoint_every_steps: 200000
out_dir: runs/td3_residual_lqg_lateral_spatial
