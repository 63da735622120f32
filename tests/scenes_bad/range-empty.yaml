# A colour range with vmin > vmax.
plate:
  size: 0.06
lattice:
  a: 1e-4
render:
  range: [1, -1]
