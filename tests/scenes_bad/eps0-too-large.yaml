# An eigenstrain beyond the small-strain model.
plate:
  size: 0.06
lattice:
  a: 1e-4
prestress:
  eps0: 0.5
