algo: SAC
command: python -m agents.train --config configs/agents/sac_vertical.yaml --seed 0 (then
  python -m agents.policy export runs/sac_vertical/best_model.zip
  agents/pretrained/sac_vertical.zip and copy runs/sac_vertical/best_model.yaml here as
  sac_vertical.yaml)
# sac_vertical.zip is the exported actor (agents.policy.ExportedSB3Policy: an .npz archive
# that loads without pickle), not SB3's own .zip; the SB3 file it was exported from
# (sha256 below) is sac_vertical.zip of commit 04e94045261c705b2c2a330c17c6b3148297eb78,
# whose predict(obs, deterministic=True) it equals bit for bit (torch backend)
exported_from_sb3_sha256: 9af45e6c5377110ab6f7e728c8519388e9da5f617da6cfe546d1dac60db32c38
env:
  actuator: lag
  control_dt_s: 0.005
  episode_s: 10.0
  scenario: default
  speed_range_kmh:
  - 200.0
  - 350.0
  velocity_estimates: true
seed: 0
total_timesteps: 400000
training_config:
  algo: SAC
  algo_kwargs:
    batch_size: 256
    buffer_size: 400000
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
    scenario: default
    speed_range_kmh:
    - 200.0
    - 350.0
    velocity_estimates: true
  eval:
    every_steps: 40000
    seeds:
    - 900001
    - 900002
    - 900003
    speed_kmh:
    - 250.0
    - 300.0
    - 350.0
  n_envs: 8
  out_dir: runs/sac_vertical
  seed: 0
  torch_threads: 1
  total_timesteps: 400000
validation:
- - 40000
  - -4.427079435469085
- - 80000
  - -9.038071068805168
- - 120000
  - -1.7658315418128552
- - 160000
  - -0.6280638973071707
- - 200000
  - -0.739662850561739
- - 240000
  - -0.7517381505496942
- - 280000
  - -0.7618721042814371
- - 320000
  - -0.9101743242310602
- - 360000
  - -0.7075597793996818
- - 400000
  - -0.6508512012284958
wall_time_s: 1246.4182877540588
