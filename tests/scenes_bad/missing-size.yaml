# plate.size is required.
plate:
  shape: disk
lattice:
  a: 1e-4
