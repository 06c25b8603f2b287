# The shipped rl_ars (agents/pretrained/ars_vertical.zip): Augmented Random Search
# (agents/ars.py), a gated linear residual on skyhook_acc_lqg, the scheduled classical
# controller (skyhook_acc on smooth track, the LQG where the 10 kN actuator saturates,
# blended by the bogies' running RMS vertical acceleration: agents/scheduled.py), reading
# the base's LQG estimate (observe_base_state), trained on both vertical_v1 spectra with
# their benchmark seeds held out.
# python -m agents.train --config configs/agents/ars_gated_scheduled_vertical.yaml --seed 0
# (3.0 M env steps, 88 iterations, 12.5 min on one core of the shared 2-core machine)
# The policy: command = base + clip(M [(1 - g) x, g x]) * residual_scale * limit, the sum
# clipped to the limit; x = (obs - mean) / std; g = clip((RMS(bogie_acc_front, 1 s) -
# 0.35) / (0.6 - 0.35), 0, 1), the observation in its own units: 0 on the Chinese
# spectrum, 1 on most of the German one at 300-350 km/h. The gate is split (the two laws'
# gains apart) and its second law is held at zero (base_when_full): where the track is
# rough the policy is its base, the better law there; the first law is searched. M starts
# at zero, so training starts at the base, the best classical controller of every
# vertical_v1 case. The objective (ratio_to_reference): each training profile scores minus
# the log of its mean ride cost over the base's on the same profile, losses weighed three
# times (hinge 2). The earlier recipe (a residual on skyhook_acc, gated by the command's
# RMS): ars_gated_skyhook_acc_estimator_vertical.yaml; docs/learning.md.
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
  base_controller: skyhook_acc_lqg   # the scheduled classical (agents.scheduled)
  observe_base_state: true   # the LQG's estimate inside the base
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
  references: [skyhook_acc_lqg]
  hinge: 2.0              # a profile where the policy loses counts three times
  gate: {observation: bogie_acc_front, window_s: 1.0, zero_below: 0.35, full_at: 0.6, split: true, base_when_full: true}
eval:                     # the suite's speeds, seeds never the benchmark's
  seeds: [900001, 900002, 900001, 900002, 900001, 900002,
          900001, 900002, 900001, 900002, 900001, 900002]
  speed_kmh: [200.0, 200.0, 300.0, 300.0, 350.0, 350.0,
              200.0, 200.0, 300.0, 300.0, 350.0, 350.0]
  spectrum: [china_hsr, china_hsr, china_hsr, china_hsr, china_hsr, china_hsr,
             german_low, german_low, german_low, german_low, german_low, german_low]
  every_steps: 192000
out_dir: runs/ars_gated_scheduled_vertical
