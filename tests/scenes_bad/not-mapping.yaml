# A section given as a number.
material: 70e9
plate:
  size: 0.06
lattice:
  a: 1e-4
