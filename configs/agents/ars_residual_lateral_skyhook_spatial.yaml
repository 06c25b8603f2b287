# Augmented Random Search (agents/ars.py): a linear residual on the lateral skyhook, the
# two lateral actuators of the spatial model (vertical ones passive).
# python -m agents.train --config configs/agents/ars_residual_lateral_skyhook_spatial.yaml --seed 0
# The base: the env's built-in skyhook on the estimated car-body lateral velocities above
# the bogies, 1.0 MN s/m with the 0.5 Hz high-pass (the shipped lateral_skyhook); M starts
# at zero. The reward is the spatial task's (lateral and vertical ride, Q/P, wheel
# unloading, H against Prud'homme), so a lower lateral a_w bought with Q/P or H is paid for.
# Trained on the default LMA pair and on the high-conicity S1002 pair of spatial_v1's
# high_conicity_320 case (contact_choices), 250-400 km/h, tangent rigid track (the benchmark
# runs it on the ballasted track: the lateral dynamics are the vehicle's).
algo: ARS
seed: 0
total_timesteps: 2000000
env:                      # gym.make kwargs of vtgym/SpatialActiveSuspension-v0
  model: spatial
  scenario: spatial_rigid # hs_passenger (LMA/60N), rigid track (35 DOF: 5x the ballasted speed), China HSR
  speed_range_kmh: [250.0, 400.0]
  control_dt_s: 0.005     # 200 Hz, the benchmark's rate
  episode_s: 10.0
  velocity_estimates: true
  velocity_highpass_hz: 0.5
  actuator: lag
  actuators: [lateral]
  base_skyhook_Ns_per_m: 1.0e6
  residual_scale: 0.5
  contact_choices:
    - {}
    - {wheel_profile: S1002, back_to_back_m: 1.360, track_gauge_m: 1.430}
ars:
  n_directions: 8
  top_directions: 4
  step_size: 0.02
  noise_std: 0.03
  episode_s: 4.0
  rollouts_per_iteration: 2
eval:
  seeds: [900001, 900002, 900003]   # never the benchmark's
  speed_kmh: [250.0, 350.0, 400.0]
  every_steps: 256000
out_dir: runs/ars_residual_lateral_skyhook_spatial
