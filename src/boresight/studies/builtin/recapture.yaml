# Paper §VI recapture: the target turns while under cover (occlusion-turn). With recapture on,
# the MPC maximises the expected visibility over the sigma points of the predicted target
# distribution while the target is lost; off, it plans for the filter's mean only. Seeds vary
# the detection noise and the filter's start cue.
name: recapture
description: "Sigma-point recapture on/off after an occluded turn (paper §VI), 13-s and 27-s covers, 20 seeds"
base: occlusion-turn
# The scenario's 40-m cover hides the target for ~13 s; the "wood" variants hide it under an
# 80-m cover for ~27 s, longer than the aircraft can keep every way out of the junction in view.
variants:
  recapture-on: ["planner.mpc.recapture=true"]
  recapture-off: ["planner.mpc.recapture=false"]
  wood-recapture-on: ["planner.mpc.recapture=true",
                      "occlusions=[{north_m: 300, east_m: 0, radius_m: 80}]"]
  wood-recapture-off: ["planner.mpc.recapture=false",
                       "occlusions=[{north_m: 300, east_m: 0, radius_m: 80}]"]
seeds: 20
figures: [distributions]
