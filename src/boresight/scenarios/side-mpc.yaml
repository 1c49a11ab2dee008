# A side-looking camera (right wing, 30 deg below the horizon) with the MPC on the straight-line
# target of Fig. 6: a banked orbit lets the camera stare at the target continuously.
name: side-mpc
description: "Side-looking camera (az 90, el 30), MPC, straight-line target"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 30, azimuth_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: straight, speed_mps: 5, heading_deg: 0}
planner:
  kind: mpc
  horizon: {kind: fixed, fixed_s: 20}
  baseline: {mode: orbit, direction: right, airspeed_mps: 16}
objective: {method: 1}
