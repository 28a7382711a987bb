# Peg into a hole with a chamfer on the left edge only: 2 mm wide, 1 mm deep (about 27 deg
# from horizontal). The right edge is sharp. 0.3 mm clearance, position known to +-1 mm.
name: asym-chamfer-2d
summary: 8 mm peg, 8.3 mm hole, left edge chamfered 2 x 1 mm, right edge sharp
dofs: [x, y]
moving:
  name: peg
  shape: box
  size: [0.008, 0.020, 0.010]
  position: [0.0, 0.010, 0.0]
environment:
  - name: left
    shape: convex
    vertices:
      - [-0.030, -0.008, -0.005]
      - [-0.030, -0.008,  0.005]
      - [-0.00415, -0.008, -0.005]
      - [-0.00415, -0.008,  0.005]
      - [-0.00415, -0.001, -0.005]
      - [-0.00415, -0.001,  0.005]
      - [-0.00615, 0.0, -0.005]
      - [-0.00615, 0.0,  0.005]
      - [-0.030, 0.0, -0.005]
      - [-0.030, 0.0,  0.005]
  - {name: right,  shape: box, size: [0.026, 0.008, 0.010], position: [0.01715, -0.004, 0.0]}
  - {name: bottom, shape: box, size: [0.070, 0.010, 0.010], position: [0.0, -0.013, 0.0]}
workspace: {x: [-0.010, 0.006], y: [-0.010, 0.006]}
start: {configuration: [-0.005, 0.003], spread: [0.0005, 0.0005]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.001, 0.001], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.15
