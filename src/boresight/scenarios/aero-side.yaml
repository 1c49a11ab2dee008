# side-mpc flown by the Aerosonde with aerodynamics (Beard & McLain appendix E) through the
# inner loop. Its envelope is the one the airframe can fly: it cannot fly level below
# 18.7 m/s inside a 12-deg angle of attack (airspeed 20 m/s, alpha up to 15 deg, below the
# 27-deg stall), and in coordinated flight its side force is a few newtons, so the planner
# may not plan flat turns on side force (fy_max 3 N). Banks up to 60 deg (PX4's fixed-wing roll
# limit FW_R_LIM: default 50, settable 35-65 or more): over 8 starts 0.952 -> 0.970 in view
# against 45 deg, and in wind +0.005 on average (README, "Turn-back planning for a wing").
name: aero-side
description: Side-looking camera with the MPC, flown by the Aerosonde with aerodynamics
duration_s: 100
initial:
  north_m: -150
  east_m: -60
  altitude_m: 120
  airspeed_mps: 22
  heading_deg: 0
camera:
  elevation_deg: 30
  azimuth_deg: 90
  fov_deg: 60
  max_range_m: 600
target:
  kind: straight
  speed_mps: 5
  heading_deg: 0
planner:
  kind: mpc
  horizon:
    kind: fixed
    fixed_s: 20
  baseline:
    mode: orbit
    direction: right
    airspeed_mps: 22
  # the planned normal force capped at the wing's lift at the angle-of-attack limit: the plan
  # never pulls harder than the wing can, which in 10 m/s of wind keeps the orbit; the first 8
  # of the 20 nodes half as long, which resolves the first acquisition and the wind's
  # corrections of the orbit (README, "Plants, wind and the inner loop"); and when the target
  # is out of view a guess that turns toward it, which brings it back when a gust has swept the
  # orbit far downwind (a 20-s horizon of constant-bank guesses never sees it again there)
  mpc: {lift_cap: true, fine_nodes: 8, pursuit_guess: true}
objective:
  method: 1
plant:
  kind: aerosonde
aircraft:
  envelope:
    airspeed_min_mps: 20
    alpha_max_deg: 15
    fy_max_N: 3
    roll_max_deg: 60
