# Monte Carlo over the aircraft's start: 20 seeds, each drawing the start position, heading,
# altitude and airspeed uniformly from the ranges below (a numpy Generator seeded by the seed,
# so every seed always draws the same start). Box plots show the spread of the metrics.
name: monte-carlo
description: "Random aircraft start states over 20 seeds against the sinusoidal target"
base: paper-sine
seeds: 20
random_initial:
  initial.north_m: {low: -300, high: -50}
  initial.east_m: {low: -150, high: 150}
  initial.heading_deg: {low: -180, high: 180}
  initial.altitude_m: {low: 90, high: 180}
  initial.airspeed_mps: {low: 18, high: 26}
figures: [distributions]
