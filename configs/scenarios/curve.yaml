# A right-hand curve of a Chinese high-speed line: hs_passenger at 300 km/h on ballasted
# track with a random China-HSR profile (all four components on the spatial model).
#
# CURVES ACT ON THE SPATIAL MODEL ONLY, so this preset runs it (`model: spatial` below);
# the vertical model has no track alignment and refuses a scenario with a curve (it would
# run it as tangent track): `--set model=vertical` is an error, `--set curve=null` gives
# the tangent-track run.
#
# Geometry (vtgym.curves): 50 m tangent, 590 m transition (clothoid, curvature and cant
# linear), circular curve R = 7000 m with 175 mm cant, 590 m transition out. At 300 km/h the
# vehicle reaches the circle at 640 m (7.7 s) and runs 360 m (4.3 s) on it within 12 s.
# * R = 7000 m: the general minimum radius of a 350 km/h line (Beijing-Shanghai HSR: 7000 m
#   general, 5500 m difficult sections; "Beijing-Shanghai High-Speed Railway construction
#   summary", main technical standards, m.ibooks.qq.com/read/1026178758/10; the same
#   7000/5500 m for 350 km/h design speed in a summary of the design standards at
#   juke.outofmemory.cn/read/3536356, which does not name the standard).
# * 175 mm: commonly quoted as the maximum design cant of Chinese high-speed lines
#   (TB 10621-2014); the clause was not found in a stored copy: unverified.
# * 590 m transitions: TB 10621-2014 table 3.1.5-1 gives transition lengths by radius and
#   design speed (jianbiaoku.com/webarbs/book/11149/2755535.shtml, table values not in
#   the stored copy); 590 m is chosen (unverified) so that the cant ramp is 0.30 permille
#   and its rate 175 mm / 7.08 s = 24.7 mm/s at 300 km/h (28.8 mm/s at 350 km/h).
# Quasi-static state on the circle (vtgym.curves; equilibrium cant 11.8 V^2/R mm, V km/h,
# R m, for 2b = 1500 mm: the metric default of Autodesk Civil 3D's cant wizard,
# help.autodesk.com/cloudhelp/2015/JPN/Civil3D-UserGuide/files/
# GUID-0B9E9CB4-4547-4257-8202-41BE9778A582.htm): equilibrium speed 322 km/h; at 300 km/h a cant EXCESS of 23.3 mm,
# a_u = -0.152 m/s^2 (towards the outside of the curve); at 350 km/h a deficiency of
# 31.5 mm, a_u = +0.206 m/s^2.
name: curve
model: spatial
vehicle: hs_passenger
track: ballasted
speed_kmh: 300.0
duration_s: 12.0
excitation:
  spectrum: china_hsr
  spectrum_band_m: [2.0, 200.0]
  ramp_length_m: 10.0
  spatial_components: [vertical, alignment, cross_level, gauge]
  defects: []
  lateral_defects: []
curve:
  direction: right
  start_m: 50.0
  transition_in_m: 590.0
  circular_m: 1000.0
  transition_out_m: 590.0
  radius_m: 7000.0
  cant_mm: 175.0
  gauge_mm: 1435.0
  rail_half_spacing_m: 0.75   # cant measured between rail-head centres 1500 mm apart
numerics:
  dt_s: 1.0e-4
control:
  control_rate_hz: 500.0
