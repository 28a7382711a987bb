# My fixture from CAD: a block with a V-entry slot, exported as STL in millimetres.
# An 8 mm peg goes into the 8.4 mm slot. Position known to +-1.5 mm (the V catches it).
name: vblock-mesh-2d
summary: 8 mm peg into the V-entry slot of an STL block (mm)
dofs: [x, y]
moving:
  name: peg
  shape: box
  size: [0.008, 0.020, 0.008]
  position: [0.0, 0.010, 0.0]
environment:
  - {name: vblock, shape: mesh, file: vblock.stl, scale: 0.001}
workspace: {x: [-0.007, 0.007], y: [-0.011, 0.005]}
start: {configuration: [0.003, 0.002], spread: [0.0005, 0.0005]}
goal: {contacts: [vblock], region: {y: [-0.0095, -0.0085]}}
uncertainty: {position: [0.0015, 0.0015], force_magnitude: 0.5, force_angle: 0.15}
friction: 0.1
