# Drake-side fixture (not a shipped task): the IndustReal rectangular 8 mm peg, 7.964 x 6.910 mm,
# above an 8.1444 mm slot 9 mm deep (0.18 mm clearance), in the plane x-y with the turn rz.
# The part frame is the peg's bottom centre; the slot's mouth is at the origin.
name: peg-slot-rz
summary: rectangular 8 mm peg above a 8.1444 mm slot, x, y and the turn rz
dofs: [x, y, rz]
moving:
  name: peg
  shape: box
  size: [0.007964, 0.020, 0.006910]
  position: [0.0, 0.010, 0.0]
environment:
  - {name: left,   shape: box, size: [0.020, 0.009, 0.020], position: [-0.0140722, -0.0045, 0.0]}
  - {name: right,  shape: box, size: [0.020, 0.009, 0.020], position: [0.0140722, -0.0045, 0.0]}
  - {name: bottom, shape: box, size: [0.050, 0.010, 0.020], position: [0.0, -0.014, 0.0]}
workspace: {x: [-0.012, 0.012], y: [-0.010, 0.010], rz: [-0.3, 0.3]}
start: {configuration: [0.0, 0.004, 0.0], spread: [0.0005, 0.0005, 0.01]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0005, 0.0005, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.2
