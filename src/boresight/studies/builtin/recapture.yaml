# Paper §VI recapture: the target turns while under cover (occlusion-turn). With recapture on,
# the MPC maximises the expected visibility over the sigma points of the predicted target
# distribution while the target is lost; off, it plans for the filter's mean only. Seeds vary
# the detection noise and the filter's start cue.
name: recapture
description: "Sigma-point recapture on/off after an occluded turn (paper §VI), 20 seeds"
base: occlusion-turn
variants:
  recapture-on: ["planner.mpc.recapture=true"]
  recapture-off: ["planner.mpc.recapture=false"]
seeds: 20
figures: [distributions]
