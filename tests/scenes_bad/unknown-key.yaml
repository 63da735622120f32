# A misspelt key: 'youngs' for 'E'.
material:
  youngs: 70e9
plate:
  size: 0.06
lattice:
  a: 1e-4
