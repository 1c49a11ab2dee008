# Monte Carlo over the aircraft's start under the 120-m ceiling: 40 seeds, each drawing the start
# position, heading, altitude (under the ceiling) and airspeed uniformly from the ranges below,
# against the weaving target of ops-sine on its UKF (README, "The convexified Hessian").
name: ops-monte-carlo
description: "Random aircraft start states under the 120-m ceiling against the weaving target"
base: ops-sine
seeds: 40
random_initial:
  initial.north_m: {low: -300, high: -50}
  initial.east_m: {low: -150, high: 150}
  initial.heading_deg: {low: -180, high: 180}
  initial.altitude_m: {low: 90, high: 115}
  initial.airspeed_mps: {low: 18, high: 26}
figures: [distributions]
