# Operating conditions: a target that stands still (a parked car, a boat at anchor, a person
# waiting) under a 120-m ceiling (400 ft), the MPC flying on the UKF's estimate from 2-px
# detections at 10 Hz. The aircraft cannot stay over it (15-m/s minimum airspeed) and a
# down-looking strapdown camera looks out of every turn, so it flies chords along the edge of
# the ~69-m footprint with short turns between them: the reward is sharper for a slow target
# (planner.mpc.tau_slow, README "Operating conditions"). Start as in the paper: level at 120 m
# and 22 m/s, 150 m behind and 60 m to the side.
name: ops-still
description: "Still target, 120-m ceiling, MPC on the UKF"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
aircraft: {envelope: {altitude_max_m: 120}}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: straight, north_m: 0, east_m: 0, speed_mps: 0, heading_deg: 0}
sensor: {sigma_px: 2}
estimator: {kind: ukf}
planner:
  kind: mpc
  replan_period_s: 1.0
  baseline: {airspeed_mps: 16}
  # the operational planner: a fixed 16-s horizon of 20 nodes, the first 8 half as long
  horizon: {kind: fixed, fixed_s: 16}
  # The Lagrangian Hessian convexified node by node: fewer IPOPT iterations at the turn-backs
  # under the ceiling (README, "The convexified Hessian").
  mpc: {nodes: 20, fine_nodes: 8, hessian: convexified}
objective: {method: 2, weights: {terminal_cos_xi: 4, terminal_offset: 0.3}}
