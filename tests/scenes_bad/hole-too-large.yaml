# A hole as wide as the plate.
plate:
  size: 0.01
lattice:
  a: 1e-4
dynamics: {}
impact:
  udot_r: 15
  hole_diameter: 0.01
