# A section that does not exist.
plate:
  size: 0.06
lattice:
  a: 1e-4
prestres:
  eps0: 0.002
