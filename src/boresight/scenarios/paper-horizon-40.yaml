# Paper §VII-A, Fig. 7: the straight-line target of Fig. 6 with a fixed 40-s look-ahead
# horizon instead of the dynamic one; same start, same target, Method 2.
name: paper-horizon-40
description: "Paper Fig. 7: straight-line target, fixed 40 s horizon, Method 2, MPC"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: straight, north_m: 0, east_m: 0, speed_mps: 5, heading_deg: 0}
planner:
  kind: mpc
  replan_period_s: 1.0
  horizon: {kind: fixed, fixed_s: 40}
  mpc: {nodes: 40}  # 1-s nodes, as at the default 20-s horizon
  baseline: {airspeed_mps: 16}
objective: {method: 2}
