# A recorded car track shipped with boresight (t, north, east every 2 s, interpolated):
# drives north at 8 m/s, turns onto east, then weaves. Side-looking camera, baseline orbit.
name: recorded-car
description: "Recorded car track (bundled CSV), side-looking camera, baseline orbit"
duration_s: 120
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 30, azimuth_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: recorded, path: "builtin:sample_track"}
planner: {kind: baseline, baseline: {mode: orbit, direction: right, airspeed_mps: 16}}
