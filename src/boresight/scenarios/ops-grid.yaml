# Operating conditions: a car driving a street grid -- 120-m blocks, a turn of 90 deg left or
# right at half the intersections, a stop of 2-6 s before a quarter of them, 6-10 m/s between
# (seeded by the scenario's seed) -- under a 120-m ceiling, the MPC flying on the UKF's
# estimate. The filter's constant-velocity model is wrong at every corner; its process noise is
# raised for the manoeuvres.
name: ops-grid
description: "Street grid (6-10 m/s, 120-m blocks, 90-deg turns, stops), 120-m ceiling, MPC on the UKF"
duration_s: 120
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
aircraft: {envelope: {altitude_max_m: 120}}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target:
  kind: grid
  block_m: 120
  speed_min_mps: 6
  speed_max_mps: 10
  turn_probability: 0.5
  stop_probability: 0.25
  stop_min_s: 2
  stop_max_s: 6
sensor: {sigma_px: 2}
estimator: {kind: ukf, q_accel: 1.0, q_turn: 0.05}
planner:
  kind: mpc
  replan_period_s: 1.0
  baseline: {airspeed_mps: 16}
  # Under the ceiling: a fixed 16-s horizon of 20 nodes, the first 8 half as long (0.5 s, where
  # the turn-back is flown), the rest as long as the replan period (the receding shift is exact).
  # Eq. 27 shortens the horizon near the target, and every regrowth leaves the shifted plan
  # holding its last forces open loop (README, "Operating conditions").
  horizon: {kind: fixed, fixed_s: 16}
  # The Lagrangian Hessian convexified node by node: fewer IPOPT iterations at the turn-backs
  # under the ceiling (README, "The convexified Hessian").
  mpc: {nodes: 20, fine_nodes: 8, hessian: convexified}
# Under the ceiling the footprint is ~70 m in radius: the horizon's end state weighs more (aim
# the camera at the target there, looser on where the aim point is), README "Operating conditions".
objective: {method: 2, weights: {terminal_cos_xi: 4, terminal_offset: 0.3}}
