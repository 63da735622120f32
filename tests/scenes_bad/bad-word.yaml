# A misspelt plane condition.
material:
  plane: strian
plate:
  size: 0.06
lattice:
  a: 1e-4
