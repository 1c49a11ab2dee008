# paper-straight flown by the Aerosonde with aerodynamics (Beard & McLain appendix E) through the
# inner loop. Its envelope is the one the airframe can fly: it cannot fly level below
# 18.7 m/s inside a 12-deg angle of attack (airspeed 20 m/s, alpha up to 15 deg, below the
# 27-deg stall), and in coordinated flight its side force is a few newtons, so the planner
# may not plan flat turns on side force (fy_max 3 N). The down camera's turn-backs are flown
# at up to 60 deg of bank (PX4's fixed-wing roll limit FW_R_LIM: default 50, settable 35-65
# or more): +0.055 / +0.066 in view against 45 deg over 8 starts each (README, "Turn-back
# planning for a wing"; aero-side flies 60 too).
name: aero-straight
description: Paper Fig. 6 straight target, flown by the Aerosonde with aerodynamics
duration_s: 100
initial:
  north_m: -150
  east_m: -60
  altitude_m: 120
  airspeed_mps: 22
  heading_deg: 0
camera:
  elevation_deg: 90
  azimuth_deg: 0
  fov_deg: 60
  max_range_m: 600
target:
  kind: straight
  north_m: 0
  east_m: 0
  speed_mps: 5
  heading_deg: 0
planner:
  kind: mpc
  replan_period_s: 1.0
  # Turn-back planning (as the ops-* scenarios): at 20 m/s or more and without flat turns the
  # aircraft must fly past the target and turn back; a fixed horizon whose first 8 nodes are
  # half as long plans the turn-backs, where eq. 27 shortens the horizon near the target
  # (README, "Turn-back planning for a wing": +0.07..0.10 in view on this envelope); 12 s on
  # the wing rather than the ops-* scenarios' 16 (its 20 nodes finer: +0.03..0.04 on the UKF)
  horizon: {kind: fixed, fixed_s: 12}
  # the planned normal force capped at the wing's lift at the angle-of-attack limit, the bound
  # the inner loop's pull-up limit holds: no plan asks for a pull-up the wing cannot fly
  # (README, "Turn-back planning for a wing": the angle of attack kept within its limit)
  mpc: {nodes: 20, fine_nodes: 8, lift_cap: true}
  baseline:
    airspeed_mps: 22
objective:
  method: 2
  weights: {terminal_cos_xi: 4, terminal_offset: 0.3}
plant:
  kind: aerosonde
aircraft:
  envelope:
    airspeed_min_mps: 20
    alpha_max_deg: 15
    fy_max_N: 3
    roll_max_deg: 60
