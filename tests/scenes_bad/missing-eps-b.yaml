# A fracture section without its breaking strain.
plate:
  size: 0.06
lattice:
  a: 1e-4
fracture:
  measure: total
