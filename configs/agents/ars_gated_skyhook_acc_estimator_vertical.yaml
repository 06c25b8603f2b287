# The earlier rl_ars (vertical_v1 version 2; the shipped one is now
# ars_gated_scheduled_vertical.yaml's, on the scheduled classical): Augmented Random Search
# (agents/ars.py), a gated linear residual on skyhook_acc (the skyhook plus acceleration
# feedback, the best classical controller on four of vertical_v1's six cases) that also
# reads the LQG's Kalman estimate (estimator: lqg, an observer predicting with the command
# sent, designed for each run's speed), trained on both vertical_v1 spectra with their
# benchmark seeds held out.
# python -m agents.train --config configs/agents/ars_gated_skyhook_acc_estimator_vertical.yaml --seed 0
# The policy: command = skyhook_acc + clip(M [x, g x]) * residual_scale * limit, the sum
# clipped to the limit; x = (obs - mean) / std, g the running RMS (1 s window) of the front
# actuator's last command over its standard deviation: two linear laws blended by how hard
# the actuator is driven, where one linear law had to average skyhook_acc's (best on
# smooth track, 3.5-6 times better than the LQG there) and the LQG's (best where the 10 kN
# actuator saturates, German spectrum at 300 and 350 km/h). M starts at zero, so training
# starts at skyhook_acc. The observation: the accelerometers, strokes and their rates, the
# leaky-integrated absolute velocities, the last command, and the LQG's estimate.
# The objective (ars.objective ratio_to_reference): each training profile scores minus the
# log of its mean ride cost over the least cost of skyhook_acc and the LQG on the same
# profile, the log ratios above 0 weighed three times (hinge 2). The ungated recipe
# (ars_residual_skyhook_acc_estimator_vertical.yaml) reached 1.20 / 1.36 of the LQG at
# German 300 / 350 km/h; this one docs/learning.md.
algo: ARS
seed: 0
total_timesteps: 3000000   # env steps, all rollouts together (83 iterations)
env:                      # gym.make kwargs of vtgym/VerticalActiveSuspension-v0
  scenario: default       # hs_passenger, ballasted, China HSR spectrum
  speed_range_kmh: [200.0, 350.0]
  spectrum_choices: [china_hsr, german_low]   # vertical_v1's two spectra
  references_by_spectrum:   # each spectrum's passive ride: both score about -1 per step
    german_low: {ride_reference: 1.53e-2}   # agents.calibrate_reward, 8 episodes, 300 km/h
  control_dt_s: 0.005     # 200 Hz (vertical_v1's rate)
  episode_s: 10.0
  velocity_estimates: true
  actuator: lag
  base_controller: skyhook_acc   # the best classical controller on four of the six cases
  estimator: lqg          # the LQG filter beside the policy: its estimate in the observation
  residual_scale: 0.5     # +-5 kN of the 10 kN actuator (the sum is clipped to the limit)
  w_wheel_load: 0.0       # ride only: the dynamic wheel load barely moves with these forces
  w_ride: 1.0
  w_effort: 0.0           # the task's 0.02 is three times skyhook_acc's ride cost on china_hsr
ars:
  n_directions: 8
  top_directions: 4
  step_size: 0.005
  noise_std: 0.03
  episode_s: 5.0
  rollouts_per_iteration: 2
  objective: ratio_to_reference   # each profile against the best of these classical ones
  references: [skyhook_acc, lqg]   # on the same profile (the suite's best per case)
  hinge: 2.0              # a profile where the policy loses counts three times
  gate: {observation: last_action_front, window_s: 1.0}   # the command's RMS: saturation
eval:                     # the suite's speeds, seeds never the benchmark's
  seeds: [900001, 900002, 900001, 900002, 900001, 900002,
          900001, 900002, 900001, 900002, 900001, 900002]
  speed_kmh: [200.0, 200.0, 300.0, 300.0, 350.0, 350.0,
              200.0, 200.0, 300.0, 300.0, 350.0, 350.0]
  spectrum: [china_hsr, china_hsr, china_hsr, china_hsr, china_hsr, china_hsr,
             german_low, german_low, german_low, german_low, german_low, german_low]
  every_steps: 192000
out_dir: runs/ars_gated_skyhook_acc_estimator_vertical
