# A plain chamfered slot, the case that broke plans tuned on our own tasks (issue 7): a 10 mm
# peg into a 10.4 mm slot, 10 mm deep, both entry edges bevelled at 45 degrees over 1.5 mm,
# the position known to +-1.5 mm (almost four times the clearance), frictionless. The peg
# starts above and to the left. Made by pfplan.families.slot_document (see tests/test_families.py).
name: chamfer-slot-2d
summary: 10 mm peg into a slot with 0.4 mm clearance and 1.5 mm 45-degree chamfers on both entry edges; position
  known to +-1.5 mm
dofs: [x, y]
moving:
  name: peg
  shape: box
  size: [0.01, 0.03, 0.03]
  position: [0.0, 0.015, 0.0]
environment:
- name: left
  shape: convex
  vertices:
  - [-0.035, -0.01, -0.015]
  - [-0.035, -0.01, 0.015]
  - [-0.0052, -0.01, -0.015]
  - [-0.0052, -0.01, 0.015]
  - [-0.0052, -0.0015, -0.015]
  - [-0.0052, -0.0015, 0.015]
  - [-0.0067, 0.0, -0.015]
  - [-0.0067, 0.0, 0.015]
  - [-0.035, 0.0, -0.015]
  - [-0.035, 0.0, 0.015]
- name: right
  shape: convex
  vertices:
  - [0.0052, -0.01, -0.015]
  - [0.0052, -0.01, 0.015]
  - [0.035, -0.01, -0.015]
  - [0.035, -0.01, 0.015]
  - [0.035, 0.0, -0.015]
  - [0.035, 0.0, 0.015]
  - [0.0067, 0.0, -0.015]
  - [0.0067, 0.0, 0.015]
  - [0.0052, -0.0015, -0.015]
  - [0.0052, -0.0015, 0.015]
- name: bottom
  shape: box
  size: [0.07, 0.02, 0.03]
  position: [0.0, -0.02, 0.0]
workspace:
  x: [-0.0167, 0.0107]
  y: [-0.0155, 0.0095]
start:
  configuration: [-0.006, 0.004]
  spread: [0.00075, 0.00075]
goal:
  contacts: [bottom]
uncertainty:
  position: [0.0015, 0.0015]
  force_magnitude: 0.5
  force_angle: 0.15
friction: 0.0
planning: {surface_step: 0.355}
