# nu = 0.3 in plane strain: k_t < 0.
material:
  nu: 0.3
  plane: strain
plate:
  size: 0.06
lattice:
  a: 1e-4
