# A word where a number belongs.
plate:
  size: 0.06
lattice:
  a: fine
