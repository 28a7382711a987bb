# Drake-side fixture (not a shipped task): the peg of peg_slot_rz.yaml standing along z above
# the same slot cut along y, with the dofs x, z and the turn ry about the horizontal y axis.
# The part frame is the peg's bottom centre; the slot's mouth is at the origin.
name: peg-slot-ry
summary: rectangular 8 mm peg above a 8.1444 mm slot, x, z and the turn ry
dofs: [x, z, ry]
moving:
  name: peg
  shape: box
  size: [0.007964, 0.006910, 0.020]
  position: [0.0, 0.0, 0.010]
environment:
  - {name: left,   shape: box, size: [0.020, 0.020, 0.009], position: [-0.0140722, 0.0, -0.0045]}
  - {name: right,  shape: box, size: [0.020, 0.020, 0.009], position: [0.0140722, 0.0, -0.0045]}
  - {name: bottom, shape: box, size: [0.050, 0.020, 0.010], position: [0.0, 0.0, -0.014]}
workspace: {x: [-0.012, 0.012], z: [-0.010, 0.010], ry: [-0.3, 0.3]}
start: {configuration: [0.0, 0.004, 0.0], spread: [0.0005, 0.0005, 0.01]}
goal: {contacts: [bottom]}
uncertainty: {position: [0.0005, 0.0005, 0.0175], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.2
