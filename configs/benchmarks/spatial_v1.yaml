# vtgym controller benchmark, spatial model, version 3. Versioned: change a field and the
# version goes up (results of different versions do not compare).
#
# Explicit cases (agents/benchmark.py, `cases:`): each a base scenario, a speed and dotted-key
# scenario overrides; the suite then sets the duration (unless the case gives one), the
# control rate, the model and the actuator force limit for every case.
name: spatial_v1
model: spatial
version: 5                      # 2: six seeds (the seed rule: agents/benchmark.py); 3:
                                # rl_sac_spatial left out (worse than passive, not shipped);
                                # 4: rl_ars_spatial in (the classical runs unchanged); 5:
                                # lqg_lateral_strokes and the scheduled
                                # lqg_lateral_strokes_modal_skyhook in, rl_ars_spatial
                                # retrained on the latter
description: >
  hs_passenger on the ballasted two-rail track (the `spatial` preset: LMA wheels on 60N
  1:40, Shen-Hedrick-Elkins creep) with the four components of the China high-speed
  spectrum (vertical, alignment, cross-level, gauge): tangent track at 250, 350 and
  400 km/h; a 5500 m curve with 175 mm cant at 350 km/h (88 mm cant deficiency); a
  high-conicity wheel-rail pair (S1002 at a tight gauge) at 92.6 % of its linear critical
  speed. Irregularity seeds are held out:
  the training env draws its profile seeds at or above 2**32, validation uses
  900001-900003, tuning 1001-1003.
base_scenario: spatial
duration_s: 10.0
control_rate_hz: 200.0          # the RL env's control_dt_s 0.005
force_limit_N: 10000.0          # per actuator (2 lateral, 4 vertical)
actuator_bandwidth_hz: 15.0     # first-order lag, as the env's actuator: lag
actuator_rate_limit_N_per_s: 1.0e6
stroke_limit_m: 0.035           # vertical (secondary_stroke, mean of the sides)
lateral_stroke_limit_m: 0.04    # hs_passenger's lateral bump-stop clearance
seeds: [20260001, 20260002, 20260003, 20260004, 20260005, 20260006]
controllers: [passive, lateral_skyhook, modal_skyhook, spatial_vertical_skyhook,
              modal_skyhook_vertical, lqg_lateral, lqg_lateral_strokes,
              lqg_lateral_strokes_modal_skyhook, rl_ars_spatial]
plot_case: {case: tangent_350, seed: 20260001}
cases:
  - name: tangent_250
    speed_kmh: 250.0
    description: tangent, ballasted, China HSR spectrum
  - name: tangent_350
    speed_kmh: 350.0
    description: tangent, ballasted, China HSR spectrum
  - name: tangent_400
    speed_kmh: 400.0
    description: tangent, ballasted, China HSR spectrum
  # configs/scenarios/curve.yaml (China HSR spectrum 2-200 m, four components) on the
  # spatial model; R 5500 m is the "difficult section" minimum radius of a 350 km/h line
  # (see curve.yaml). Equilibrium cant v^2/(g R) * 1500 mm = 262.8 mm at 350 km/h, so the
  # cant deficiency is 87.8 mm and the unbalanced lateral acceleration 0.574 m/s^2
  # (vtgym.curves.cant_deficiency_mm, unbalanced_lateral_acceleration), above the
  # usual design values of Chinese high-speed lines (unverified): a load case for the
  # lateral actuators that must not fight the quasi-static curving force. Geometry: 10 m
  # tangent, 590 m transition (reached at 6.2 s), then the circle: 5.8 s of the 12 s run
  # on it (the passive lateral stroke settles at about -25 mm of the 40 mm clearance).
  - name: curve_r5500
    scenario: curve
    speed_kmh: 350.0
    duration_s: 12.0
    overrides: {curve.radius_m: 5500.0, curve.start_m: 10.0}
    description: >
      right-hand curve R 5500 m, cant 175 mm, 590 m transitions, ballasted, China HSR
      spectrum; cant deficiency 87.8 mm (a_u 0.57 m/s^2) at 350 km/h; on the circle from
      6.2 s
  # A high-conicity pair near its critical speed: hs_passenger (its yaw dampers intact) with
  # S1002 wheels (= LMB/S1002CN) at the UIC back-to-back 1360 mm on 60N 1:40 at a tight
  # 1430 mm gauge (12 mm less flangeway clearance than LMA / 1353 / 1435). Equivalent
  # conicity (vtgym.contact.wheelset_conicity, harmonic) 0.271 / 0.195 / 0.166 at 1 / 2 /
  # 3 mm (the default LMA pair: 0.026 / 0.026 / 0.029). Linear critical speed on this
  # ballasted track (vtgym.hunting.critical_speed_linear, 250:650:50 then Brent): 345.5
  # km/h, a 13.6 Hz running-gear (wheelset) mode; 320 km/h is 92.6 % of it. With the
  # irregularity the passive vehicle stays stable (wheelsets within +-2.7 mm, no limit
  # cycle) but lateral ride and bogie acceleration are about double the tangent_350 case.
  # (The `hunting` preset's vehicle, S1002 / 1360 / 1435 with the degraded 100 kN s/m yaw
  # damper, has its linear critical speed at 470.3 km/h on this track (474.6 km/h rigid);
  # at 430 km/h the irregularity kicks it into its subcritical flange-contact limit cycle.)
  - name: high_conicity_320
    speed_kmh: 320.0
    overrides:
      vehicle.spatial.wheel_profile: S1002
      vehicle.spatial.back_to_back_m: 1.360
      track.spatial.track_gauge_m: 1.430
    description: >
      tangent, ballasted, China HSR spectrum; S1002 wheels, back-to-back 1360 mm, 60N 1:40
      at 1430 mm gauge: equivalent conicity 0.20 at 2 mm (0.27 at 1 mm), linear critical
      speed 345.5 km/h (13.6 Hz wheelset mode); run at 92.6 % of it
