# Paper §VII-A / Fig. 7: fixed 30-s and 40-s look-ahead horizons against the dynamic horizon of
# eq. 27, same start and target; 1-s shooting nodes throughout (20, 30, 40 nodes).

name: horizons
description: "Fixed 30/40 s vs dynamic look-ahead horizon (paper Fig. 7)"
base: paper-straight
variants:
  fixed-30s: ["planner.horizon.kind=fixed", "planner.horizon.fixed_s=30", "planner.mpc.nodes=30"]
  fixed-40s: ["planner.horizon.kind=fixed", "planner.horizon.fixed_s=40", "planner.mpc.nodes=40"]
  dynamic: ["planner.horizon.kind=dynamic"]
seeds: 1
figures: [horizons]
