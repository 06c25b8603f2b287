# RLlib SAC (new API stack) on the spatial active suspension task (all six actuators):
#   python -m agents.train --backend rllib --config configs/agents/sac_rllib_spatial.yaml
# The env and validation are sac_spatial.yaml's (SB3); see ppo_rllib_vertical.yaml.
algo: SAC
backend: rllib
seed: 0
total_timesteps: 300000
env:                      # gym.make kwargs of vtgym/SpatialActiveSuspension-v0
  model: spatial
  scenario: spatial_rigid # rigid track: the vehicle and contact of the full model (see sac_spatial.yaml)
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
rllib:
  num_env_runners: 1
  num_envs_per_env_runner: 8
  rollout_fragment_length: 1
  threads_per_worker: 1
  training:
    actor_lr: 3.0e-4
    critic_lr: 3.0e-4
    alpha_lr: 3.0e-4
    gamma: 0.995
    tau: 0.005
    train_batch_size_per_learner: 256
    num_steps_sampled_before_learning_starts: 10000
    replay_buffer_config: {type: PrioritizedEpisodeReplayBuffer, capacity: 300000}
  model: {fcnet_hiddens: [64, 64], fcnet_activation: relu}
eval:
  seeds: [900001, 900002, 900003]
  speed_kmh: [300.0, 350.0, 400.0]
  every_steps: 30000
checkpoint_every_steps: 100000
out_dir: runs/sac_rllib_spatial
