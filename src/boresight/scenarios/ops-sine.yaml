# Operating conditions: the paper's sinusoidal target (5 m/s north, weaving ±50 m with a 40-s
# period) under a 120-m ceiling (the usual legal limit for small UAVs, 400 ft), the MPC flying
# on the UKF's estimate from 2-px detections at 10 Hz. At 120 m the 60-deg down-looking
# camera sees a ground disc of ~69 m radius instead of ~173 m at 300 m: an aircraft at its
# 15-m/s minimum airspeed overtakes the target and must turn back, and a down-looking camera
# cannot see the inside of its own turn.
# Start as in the paper: level at 120 m and 22 m/s, 150 m behind and 60 m to the side.
name: ops-sine
description: "Sinusoidal target (5 m/s, ±50 m, 40 s), 120-m ceiling, MPC on the UKF"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
aircraft: {envelope: {altitude_max_m: 120}}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: sinusoid, speed_mps: 5, heading_deg: 0, amplitude_m: 50, period_s: 40}
sensor: {sigma_px: 2}
estimator: {kind: ukf}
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
