# An impact needs the dynamic stage.
plate:
  size: 0.06
lattice:
  a: 1e-4
impact:
  udot_r: 15
