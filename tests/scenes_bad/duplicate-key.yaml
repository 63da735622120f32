# The same key twice in one section.
plate:
  size: 0.06
  size: 0.05
lattice:
  a: 1e-4
