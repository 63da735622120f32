# Video frames need even sizes.
plate:
  size: 0.06
lattice:
  a: 1e-4
render:
  width: 641
