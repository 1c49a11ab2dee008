# paper-sine flown by the Piper J-3 Cub of the JSBSim flight-dynamics engine (the jsbsim extra)
# through the inner loop: the planner's mass, inertia, envelope and lift curve come from the
# aircraft's own files (README, "Flying a JSBSim aircraft"). At 1.4 x the Aerosonde's slowest
# speed the same turn geometry needs about twice the height: 400 m keeps the 600-m camera range
# over the longest pass. Turn-back planning as the aero-* built-ins: a fixed 16-s horizon whose
# first 8 nodes are half as long, and a heavier terminal aim.
name: cub-sine
description: "Paper Fig. 8 sinusoidal target, flown by the JSBSim J-3 Cub at 400 m (jsbsim extra)"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 400, airspeed_mps: 25, heading_deg: 0}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: sinusoid, speed_mps: 5, heading_deg: 0, amplitude_m: 50, period_s: 40}
sensor: {profile: ideal}
estimator: {kind: ukf}
planner:
  kind: mpc
  replan_period_s: 1.0
  horizon: {kind: fixed, fixed_s: 16}
  mpc: {nodes: 20, fine_nodes: 8}
  baseline: {airspeed_mps: 25}
objective: {method: 2, weights: {terminal_cos_xi: 4, terminal_offset: 0.3}}
plant: {kind: jsbsim}
