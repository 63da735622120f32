# A plate of negative size.
plate:
  size: -0.06
lattice:
  a: 1e-4
