# A 60 mm plate at a = 10 nm: about 4e13 nodes.
plate:
  size: 0.06
lattice:
  a: 1e-8
