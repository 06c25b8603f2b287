algo: SAC
command: python -m agents.train --config configs/agents/sac_spatial.yaml --seed 0 (then
  python -m agents.policy export runs/sac_spatial/best_model.zip
  agents/pretrained/sac_spatial.zip and copy runs/sac_spatial/best_model.yaml here as
  sac_spatial.yaml)
# sac_spatial.zip is the exported actor (agents.policy.ExportedSB3Policy: an .npz archive
# that loads without pickle), not SB3's own .zip; the SB3 file it was exported from
# (sha256 below) is sac_spatial.zip of commit 04e94045261c705b2c2a330c17c6b3148297eb78,
# whose predict(obs, deterministic=True) it equals bit for bit (torch backend)
exported_from_sb3_sha256: 419c7064a0568efd755bba9e12833fdff468ce50a60e3548570b27816e34e696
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
