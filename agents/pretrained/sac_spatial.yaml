algo: SAC
command: python -m agents.train --config configs/agents/sac_spatial.yaml --seed 0
  (then copy runs/sac_spatial/best_model.zip and .yaml here as sac_spatial.zip and
  .yaml)
env:
  actuator: lag
  control_dt_s: 0.005
  episode_s: 10.0
  model: spatial
  scenario: spatial_rigid
  speed_range_kmh:
  - 250.0
  - 400.0
  velocity_estimates: true
seed: 0
total_timesteps: 300000
training_config:
  algo: SAC
  algo_kwargs:
    batch_size: 256
    buffer_size: 300000
    gamma: 0.995
    gradient_steps: 1
    learning_rate: 0.0003
    learning_starts: 10000
    policy_kwargs:
      net_arch:
      - 64
      - 64
      use_sde: false
    tau: 0.005
    train_freq: 1
  checkpoint_every_steps: 100000
  env:
    actuator: lag
    control_dt_s: 0.005
    episode_s: 10.0
    model: spatial
    scenario: spatial_rigid
    speed_range_kmh:
    - 250.0
    - 400.0
    velocity_estimates: true
  eval:
    every_steps: 30000
    seeds:
    - 900001
    - 900002
    - 900003
    speed_kmh:
    - 300.0
    - 350.0
    - 400.0
  n_envs: 8
  out_dir: runs/sac_spatial
  seed: 0
  torch_threads: 1
  total_timesteps: 300000
validation:
- - 30000
  - -3.237336420688432
- - 60000
  - -9.166332845216589
- - 90000
  - -5.718351092682841
- - 120000
  - -2.2988702381125794
- - 150000
  - -1.0069947406320472
- - 180000
  - -2.5049732129342894
- - 210000
  - -1.0928655526927866
- - 240000
  - -1.418642964096574
- - 270000
  - -1.1166166329239668
- - 300000
  - -1.1423350387269735
wall_time_s: 1430.2902586460114
