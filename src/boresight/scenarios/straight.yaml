# Paper §VII-A target: a vehicle driving north at 5 m/s for 100 s, tracked with a
# down-looking camera (elevation 90 deg, 60 deg field of view) and the baseline guidance.
# The paper leaves the start state open; the aircraft starts 150 m behind and 60 m to the
# side of the target, level at 120 m and 22 m/s.
name: straight
description: "Straight-line target, 5 m/s north (paper §VII-A), down-looking camera, baseline guidance"
duration_s: 100
seed: 0
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: straight, north_m: 0, east_m: 0, speed_mps: 5, heading_deg: 0}
planner:
  kind: baseline
  replan_period_s: 1.0
  baseline: {mode: auto, airspeed_mps: 16}
objective: {method: 2}
