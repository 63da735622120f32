# A window needs four numbers.
plate:
  size: 0.06
lattice:
  a: 1e-4
render:
  window: [0, 0, 1e-3]
