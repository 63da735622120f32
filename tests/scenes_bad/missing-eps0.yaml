# A prestress section without its amplitude.
plate:
  size: 0.06
lattice:
  a: 1e-4
prestress:
  m: 5
