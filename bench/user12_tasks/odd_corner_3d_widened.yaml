# odd_corner_3d.yaml with workspace.y widened to the -0.007 that the goal-near-workspace warning suggests (branch user12).
# A 23 x 17 x 31 mm box into the corner of two walls and a floor (z up), three translations.
name: odd-corner-3d-widened
summary: 23 x 17 x 31 mm box into a floor/two-wall corner
dofs: [x, y, z]
moving: {name: box, shape: box, size: [0.023, 0.017, 0.031], position: [0.0115, 0.0085, 0.0155]}
environment:
  - {name: floor,  shape: box, size: [0.15, 0.15, 0.02], position: [0.06, 0.06, -0.01]}
  - {name: wall_x, shape: box, size: [0.02, 0.15, 0.10], position: [-0.01, 0.06, 0.05]}
  - {name: wall_y, shape: box, size: [0.15, 0.02, 0.10], position: [0.06, -0.01, 0.05]}
workspace: {x: [-0.004, 0.03], y: [-0.007, 0.03], z: [-0.004, 0.03]}
start: {configuration: [0.018, 0.022, 0.015], spread: [0.002, 0.002, 0.002]}
goal: {contacts: [floor, wall_x, wall_y]}
uncertainty: {position: [0.0025, 0.0035, 0.002], force_magnitude: 0.6, force_angle: 0.2}
friction: 0.2
planning: {resolution: 0.5, directions: 360}
