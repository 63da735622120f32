# A flow list that is never closed.
plate:
  size: 0.06
lattice:
  a: [1e-4
