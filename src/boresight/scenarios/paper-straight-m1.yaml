# Method-1 variant (angle off the optical axis, eq. 20) of the scenario below.
# Paper §VII-A, Fig. 6: a target driving north at 5 m/s for 100 s, Method 2 (ground-point
# distance, eq. 26), receding-horizon MPC with the dynamic look-ahead of eq. 27.
# Values the paper leaves open: a down-looking camera (elevation 90 deg) with a 60 deg field
# of view and a 600 m detection range; the aircraft (Aerosonde) starts level at 120 m and
# 22 m/s, 150 m behind and 60 m to the side of the target; replanning every 1 s.
name: paper-straight-m1
description: "Paper Fig. 6: straight-line target 5 m/s north, Method 1 (eq. 20), MPC, dynamic horizon"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, azimuth_deg: 0, fov_deg: 60, max_range_m: 600}
target: {kind: straight, north_m: 0, east_m: 0, speed_mps: 5, heading_deg: 0}
planner:
  kind: mpc
  replan_period_s: 1.0
  horizon: {kind: dynamic, max_s: 20, min_s: 12, gain_s_per_m: 1.0}
  baseline: {airspeed_mps: 16}
objective: {method: 1}
