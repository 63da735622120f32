# A lattice spacing of zero.
plate:
  size: 0.06
lattice:
  a: 0
