# An impact without its drive speed.
plate:
  size: 0.06
lattice:
  a: 1e-4
dynamics: {}
impact:
  hole_diameter: 2.4e-3
