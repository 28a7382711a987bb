# 6 mm square peg into a 6.2 mm hole with wide 45 deg chamfers (1.2 mm) both sides,
# turning about z too. Sticky parts: friction 0.45. Position +-0.6 mm, angle +-1.5 deg.
name: wide-chamfer-rz
summary: 6 mm peg, 6.2 mm hole, 1.2 mm chamfers, x y rz, friction 0.45
dofs: [x, y, rz]
moving:
  name: peg
  shape: box
  size: [0.006, 0.016, 0.006]
  position: [0.0, 0.008, 0.0]
environment:
  - name: left
    shape: convex
    vertices:
      - [-0.025, -0.004, -0.004]
      - [-0.025, -0.004,  0.004]
      - [-0.0031, -0.004, -0.004]
      - [-0.0031, -0.004,  0.004]
      - [-0.0031, -0.0012, -0.004]
      - [-0.0031, -0.0012,  0.004]
      - [-0.0043, 0.0, -0.004]
      - [-0.0043, 0.0,  0.004]
      - [-0.025, 0.0, -0.004]
      - [-0.025, 0.0,  0.004]
  - name: right
    shape: convex
    vertices:
      - [0.025, -0.004, -0.004]
      - [0.025, -0.004,  0.004]
      - [0.0031, -0.004, -0.004]
      - [0.0031, -0.004,  0.004]
      - [0.0031, -0.0012, -0.004]
      - [0.0031, -0.0012,  0.004]
      - [0.0043, 0.0, -0.004]
      - [0.0043, 0.0,  0.004]
      - [0.025, 0.0, -0.004]
      - [0.025, 0.0,  0.004]
  - {name: bottom, shape: box, size: [0.060, 0.008, 0.008], position: [0.0, -0.008, 0.0]}
workspace: {x: [-0.003, 0.003], y: [-0.004, 0.003], rz: [-0.08, 0.08]}
start: {configuration: [-0.0015, 0.0015, 0.0], spread: [0.0002, 0.0002, 0.005]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0006, 0.0006, 0.026], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.45
scale_length: 0.016
planning: {directions: 360}
