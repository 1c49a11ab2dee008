# A vehicle drives north at 6 m/s, passes under cover (a 40 m disc of trees around the
# junction at 300 m north) and turns east while hidden: for about 13 s there are no detections
# although the target may be geometrically in view. The filter (UKF) keeps predicting straight
# on; the question is how fast the aircraft finds the target again. The aircraft stays below
# 130 m (a low airspace ceiling): its footprint (~75 m radius) cannot cover every way the target
# may have gone, so where it looks matters. (Allowed to climb to 300 m, the footprint covers the
# junction and the aircraft sees the target the moment it leaves cover, recapture or not.)
name: occlusion-turn
description: "Target turns while under cover (13 s without detections); UKF, MPC with recapture"
duration_s: 100
aircraft: {envelope: {altitude_max_m: 130}}
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: waypoints, speed_mps: 6, points: [[0, 0], [300, 0], [300, 600]]}
occlusions: [{north_m: 300, east_m: 0, radius_m: 40}]
sensor: {profile: ideal}   # 2-px pixel noise and nothing else (sensor.profile: typical, poor)
estimator: {kind: ukf}
planner:
  kind: mpc
  # Under the ceiling as the ops-* built-ins: a fixed 16-s horizon of 20 nodes, the first 8
  # half as long (README, "The horizon under the ceiling"); eq. 27's horizon kept the target
  # 0.797 of the time over seeds 0-3 against 0.884 with these settings.
  horizon: {kind: fixed, fixed_s: 16}
  mpc: {recapture: true, nodes: 20, fine_nodes: 8}
  baseline: {airspeed_mps: 16}
# The horizon's end weighs more under the ceiling, as in the ops-* built-ins.
objective: {weights: {terminal_cos_xi: 4, terminal_offset: 0.3}}
