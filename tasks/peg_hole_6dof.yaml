# A 12 mm square peg into a chamfered square blind hole, all six dofs (issue 9). The hole is
# 12.30 mm wide (0.30 mm diametral clearance, 0.15 mm per side), 10 mm deep, its rim chamfered
# 1 mm x 45 deg: four walls laid as a pinwheel around the hole (each wall's hole face spans the
# hole's width), four chamfer strips on top of them, each a convex piece mitred along the hole's
# diagonals, and a floor plate. (A decomposition into four tall pieces mitred along the diagonals
# is the same solid, but Drake's hydroelastic query near their mitre faces cost 50 us per piece
# per step with the peg in the hole, 4x the plant's step; BENCHMARKS.md.) The peg is
# 12 x 12 x 25 mm, its frame at the centre of its bottom face, so its rotations turn it about its
# tip. The hole's pose is known to +-1 mm (over three times the clearance) and +-1 deg about each
# axis; friction 0.3 (steel on steel, dry). The peg starts 2 mm above the hole's mouth. Goal: the
# peg on the floor of the hole (its tip at z = -0.010), at least 8 mm in.
name: peg-hole-6dof
summary: 12 mm square peg into a 12.3 mm chamfered square hole, pose known to +-1 mm and +-1 deg, six dofs, friction 0.3
dofs: [x, y, z, rx, ry, rz]
moving:
  name: peg
  shape: box
  size: [0.012, 0.012, 0.025]
  position: [0.0, 0.0, 0.0125]        # the part frame is the peg's bottom centre
environment:
  # walls below the chamfer, z in [-10, -1] mm; east: x in [6.15, 20] mm, y in [-6.15, 20] mm
  - {name: east,  shape: box, size: [0.01385, 0.02615, 0.009], position: [0.013075, 0.006925, -0.0055]}
  - {name: north, shape: box, size: [0.02615, 0.01385, 0.009], position: [-0.006925, 0.013075, -0.0055]}
  - {name: west,  shape: box, size: [0.01385, 0.02615, 0.009], position: [-0.013075, -0.006925, -0.0055]}
  - {name: south, shape: box, size: [0.02615, 0.01385, 0.009], position: [0.006925, -0.013075, -0.0055]}
  # the chamfer strips, z in [-1, 0] mm; east: the slope from x = 6.15 mm at z = -1 mm to 7.15 mm at the top
  - name: east_chamfer
    shape: convex
    vertices: [[0.00715, -0.00715, 0.0], [0.00715, 0.00715, 0.0], [0.02, -0.02, 0.0], [0.02, 0.02, 0.0],
               [0.00615, -0.00615, -0.001], [0.00615, 0.00615, -0.001], [0.02, -0.02, -0.001], [0.02, 0.02, -0.001]]
  - name: north_chamfer
    shape: convex
    vertices: [[0.00715, 0.00715, 0.0], [-0.00715, 0.00715, 0.0], [0.02, 0.02, 0.0], [-0.02, 0.02, 0.0],
               [0.00615, 0.00615, -0.001], [-0.00615, 0.00615, -0.001], [0.02, 0.02, -0.001], [-0.02, 0.02, -0.001]]
  - name: west_chamfer
    shape: convex
    vertices: [[-0.00715, 0.00715, 0.0], [-0.00715, -0.00715, 0.0], [-0.02, 0.02, 0.0], [-0.02, -0.02, 0.0],
               [-0.00615, 0.00615, -0.001], [-0.00615, -0.00615, -0.001], [-0.02, 0.02, -0.001], [-0.02, -0.02, -0.001]]
  - name: south_chamfer
    shape: convex
    vertices: [[-0.00715, -0.00715, 0.0], [0.00715, -0.00715, 0.0], [-0.02, -0.02, 0.0], [0.02, -0.02, 0.0],
               [-0.00615, -0.00615, -0.001], [0.00615, -0.00615, -0.001], [-0.02, -0.02, -0.001], [0.02, -0.02, -0.001]]
  - {name: floor, shape: box, size: [0.040, 0.040, 0.005], position: [0.0, 0.0, -0.0125]}
workspace: {x: [-0.003, 0.003], y: [-0.003, 0.003], z: [-0.0105, 0.004],
            rx: [-0.05, 0.05], ry: [-0.05, 0.05], rz: [-0.05, 0.05]}
start: {configuration: [0.0, 0.0, 0.002, 0.0, 0.0, 0.0], spread: [0.0003, 0.0003, 0.0003, 0.005, 0.005, 0.005]}
goal: {contacts: [floor], region: {z: [-0.0105, -0.008]}}
uncertainty: {position: [0.001, 0.001, 0.001, 0.0175, 0.0175, 0.0175], force_magnitude: 0.5, force_angle: 0.17}
friction: 0.3
scale_length: 0.015
