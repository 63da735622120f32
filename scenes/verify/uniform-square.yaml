# Uniform eigenstrain on a square (docs/model.md §3b): a uniform isotropic residual stress everywhere.
scene:
  name: verify-uniform-square
  description: "Square 20 mm with uniform e = 0.002: expect -9.26 MPa isotropic at every node"
plate:
  shape: square
  size: 0.02
lattice:
  a: 1.0e-4
prestress:
  profile: uniform
  eps0: 0.002
