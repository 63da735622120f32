# Uniform eigenstrain on a disk (docs/model.md §3b): the same uniform stress as on the square.
scene:
  name: verify-uniform-disk
  description: "Disk 20 mm across with uniform e = 0.002: expect -9.26 MPa isotropic, rim included"
plate:
  shape: disk
  size: 0.02
lattice:
  a: 1.0e-4
prestress:
  profile: uniform
  eps0: 0.002
