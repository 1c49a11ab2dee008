# Paper §VII-A / Fig. 7: fixed 30-s and 40-s look-ahead horizons against the dynamic horizon of
# eq. 27, same start and target.
#
# TODO(mpc-horizon): the planner's horizon settings are not final, so the variants below are
# STAND-INS that only change the simulated time (the paper's caption does say "simulation
# times of 30 and 40 seconds"). When `planner.kind: mpc` and its horizon paths exist, replace
# each variant's overrides, e.g.
#   fixed-30s: ["planner.kind=mpc", "planner.horizon.kind=fixed", "planner.horizon.T_s=30"]
#   fixed-40s: ["planner.kind=mpc", "planner.horizon.kind=fixed", "planner.horizon.T_s=40"]
#   dynamic:   ["planner.kind=mpc", "planner.horizon.kind=dynamic"]
name: horizons
description: "Fixed 30/40 s vs dynamic look-ahead horizon (paper Fig. 7) -- STAND-IN, see TODO"
base: straight
variants:
  fixed-30s: ["duration_s=30"]
  fixed-40s: ["duration_s=40"]
  dynamic: ["duration_s=100"]
seeds: 1
figures: [horizons]
