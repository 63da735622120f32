# YAML aliases are refused.
plate:
  size: &s 0.06
lattice:
  a: *s
