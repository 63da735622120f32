# One scene per file.
plate:
  size: 0.06
lattice:
  a: 1e-4
---
plate:
  size: 0.05
