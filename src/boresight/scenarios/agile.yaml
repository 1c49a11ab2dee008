# A seeded random agile ground vehicle (accelerations up to 1 m/s^2, turns up to 15 deg/s,
# 0-9 m/s, new inputs every 2-8 s) tracked with a side-looking camera on the baseline orbit.
# The filter's process noise is raised to match the manoeuvres.
name: agile
description: "Random agile target (seeded), side-looking camera, baseline orbit"
duration_s: 120
seed: 7
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 30, azimuth_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: agile, speed_mps: 6, heading_deg: 0, max_accel_mps2: 1.0,
         max_turn_rate_dps: 15, speed_min_mps: 0, speed_max_mps: 9}
estimator: {kind: ukf, q_accel: 1.0, q_turn: 0.05}
planner: {kind: baseline, baseline: {mode: orbit, direction: right, airspeed_mps: 16}}
