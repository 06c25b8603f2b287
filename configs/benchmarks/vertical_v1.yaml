# vtgym controller benchmark, vertical model, version 3. Versioned: change a field and
# the version goes up (results of different versions do not compare).
name: vertical_v1
model: vertical                 # the coupled model (a field added without a version change: the
                                # cases are the same runs as before)
version: 3                      # 2: six seeds (the seed rule: agents/benchmark.py); 3:
                                # skyhook_acc_lqg (scheduled) in, rl_ars retrained on it
description: >
  hs_passenger half vehicle on the ballasted track; China high-speed spectrum (TB/T 3352)
  and the rougher German low-interference spectrum (about 3.6 times the RMS at 2-120 m);
  200, 300 and 350 km/h. Irregularity seeds are held out: the training env draws its
  profile seeds at or above 2**32, validation uses 900001-900003, tuning 1001-1003.
base_scenario: default
duration_s: 10.0
control_rate_hz: 200.0          # the RL env's control_dt_s 0.005
force_limit_N: 10000.0
actuator_bandwidth_hz: 15.0     # first-order lag, as the env's actuator: lag
actuator_rate_limit_N_per_s: 1.0e6
stroke_limit_m: 0.035
speeds_kmh: [200.0, 300.0, 350.0]
spectra:
  - {name: china_hsr, spectrum: china_hsr}
  - {name: german_low, spectrum: german_low}
seeds: [20260001, 20260002, 20260003, 20260004, 20260005, 20260006]
controllers: [passive, skyhook, skyhook_privileged, groundhook, hybrid, lqg, skyhook_acc,
              skyhook_acc_lqg, rl_sac, rl_ars]
plot_case: {spectrum: china_hsr, speed_kmh: 300.0, seed: 20260001}
