# A vehicle that drives 15 s at 8 m/s and stops for 8 s, over and over; down-looking camera.
name: stop-and-go
description: "Stop-and-go target (8 m/s, 15 s go / 8 s stop), down-looking camera, baseline"
duration_s: 100
initial: {north_m: -150, east_m: -60, altitude_m: 120, airspeed_mps: 22, heading_deg: 0}
camera: {elevation_deg: 90, fov_deg: 60, max_range_m: 600}
target: {kind: stop-and-go, speed_mps: 8, heading_deg: 0, go_s: 15, stop_s: 8, accel_mps2: 1.5}
planner: {kind: baseline, baseline: {airspeed_mps: 16}}
