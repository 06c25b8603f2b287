# RLlib PPO (new API stack) on the spatial active suspension task (all six actuators):
#   python -m agents.train --backend rllib --config configs/agents/ppo_rllib_spatial.yaml \
#       [--address ray://HOST:10001]
# Each env runner steps num_envs_per_env_runner runs in vtgym's native vector env (one
# compiled kernel, next-step autoreset); scale out with num_env_runners (one core each).
# The env and validation are sac_spatial.yaml's (SB3); best_model.zip is a TorchScript
# policy that `vtgym benchmark` and vtgym.simulate run (agents/policy.py).
algo: PPO
backend: rllib
seed: 0
total_timesteps: 2000000
env:                      # gym.make kwargs of vtgym/SpatialActiveSuspension-v0
  model: spatial
  scenario: spatial_rigid # rigid track: the vehicle and contact of the full model (see sac_spatial.yaml)
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
rllib:
  num_env_runners: 2
  num_envs_per_env_runner: 8
  rollout_fragment_length: 256
  threads_per_worker: 1
  training:               # AlgorithmConfig.training kwargs
    lr: 3.0e-4
    gamma: 0.995
    lambda_: 0.95
    train_batch_size: 4096
    minibatch_size: 512
    num_epochs: 10
    clip_param: 0.2
    vf_clip_param: 100.0
    entropy_coeff: 0.0
  model: {fcnet_hiddens: [64, 64], fcnet_activation: tanh}
eval:
  seeds: [900001, 900002, 900003]   # validation seeds (never the benchmark's)
  speed_kmh: [300.0, 350.0, 400.0]
  every_steps: 100000
checkpoint_every_steps: 500000
out_dir: runs/ppo_rllib_spatial
