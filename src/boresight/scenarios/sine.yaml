# Paper §VII-B target: advancing north at 5 m/s while weaving 50 m to either side with a
# 40-s period (the paper does not give amplitude or period), down-looking camera, baseline.
name: sine
description: "Sinusoidal target (50 m, 40 s, 5 m/s north), down-looking camera, baseline guidance"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: sinusoid, speed_mps: 5, heading_deg: 0, amplitude_m: 50, period_s: 40}
planner: {kind: baseline, baseline: {airspeed_mps: 16}}
