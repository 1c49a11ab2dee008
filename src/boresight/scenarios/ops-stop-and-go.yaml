# Operating conditions: a vehicle in traffic -- 15 s at 8 m/s, brake at 1.5 m/s^2, 8 s at a
# standstill, over and over -- under a 120-m ceiling, the MPC flying on the UKF's estimate. A
# standing target is the hardest for a down-looking camera: the aircraft cannot hover and
# must keep flying over it and turning back.
name: ops-stop-and-go
description: "Stop-and-go target (8 m/s, 15 s go / 8 s stop), 120-m ceiling, MPC on the UKF"
duration_s: 120
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
aircraft: {envelope: {altitude_max_m: 120}}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: stop-and-go, speed_mps: 8, heading_deg: 0, go_s: 15, stop_s: 8, accel_mps2: 1.5}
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
