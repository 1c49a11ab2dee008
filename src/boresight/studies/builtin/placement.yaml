# Paper §IV / Fig. 3: camera placement. The camera elevation (30 forward-down ... 90 straight
# down ... 150 backward-down) against a sinusoidal target with the Method-1 objective (eq. 20);
# the figure overlays every path (3-D and top views) and the table compares how complex each is.
name: placement
description: "Camera elevation 30-150 deg vs a sinusoidal target, Method 1 (paper Fig. 3)"
base: paper-sine-m1
grid:
  camera.elevation_deg: [30, 60, 90, 120, 150]
seeds: 1
overrides: ["objective.method=1", "estimator.kind=truth"]
figures: [placement]
