# Under the 120-m ceiling in wind: the street-grid car of ops-grid (each seed its own route of
# blocks, turns and stops) with a steady wind drawn per seed -- 0-10 m/s from any direction --
# and light Dryden turbulence, the MPC on the UKF's estimate and on the on-board wind estimate.
# Box plots show the spread; summary.csv has each case's wind.
name: ops-wind
description: "Street-grid car, 120-m ceiling, a random steady wind (0-10 m/s, any direction) + light turbulence, 40 seeds"
base: ops-grid
seeds: 40
overrides: ["wind.turbulence=light"]
random_initial:
  wind.speed_mps: {low: 0, high: 10}
  wind.from_deg: {low: 0, high: 360}
figures: [distributions]
