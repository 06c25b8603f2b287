# SAC on the spatial active suspension task, all six actuators (lateral per bogie, vertical
# left/right per bogie): python -m agents.train --config configs/agents/sac_spatial.yaml
# Trained on the rigid-track spatial model (the vehicle, its wheel-rail contact and the
# lateral/vertical irregularity are the full model's; the track is not elastic): 6 us per
# physics step against 30-50 us on the ballasted track, which buys the samples a 2-core
# machine can give SAC in under an hour. The benchmark (spatial_v1) runs it on the
# ballasted track.
algo: SAC
seed: 0
n_envs: 8
total_timesteps: 300000
torch_threads: 1
env:                      # gym.make kwargs of vtgym/SpatialActiveSuspension-v0
  model: spatial
  scenario: spatial_rigid # hs_passenger (LMA/60N), rigid track, China HSR irregularity
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005     # 200 Hz, the benchmark's rate
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
algo_kwargs:
  learning_rate: 3.0e-4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.995            # a 1 s horizon: longer than the car-body sway and yaw periods
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  policy_kwargs: {net_arch: [64, 64]}
eval:
  seeds: [900001, 900002, 900003]   # validation seeds (never the benchmark's)
  speed_kmh: [300.0, 350.0, 400.0]
  every_steps: 30000
checkpoint_every_steps: 100000
out_dir: runs/sac_spatial
