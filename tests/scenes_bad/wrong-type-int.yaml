# A fraction where a whole number belongs.
plate:
  size: 0.06
lattice:
  a: 1e-4
render:
  crf: 20.5
