# Closed-form check (docs/model.md §3b): disk of radius b = 30 mm, e = eps0 (r/b)^2, a = b/300.
scene:
  name: verify-disk-quadratic
  description: "Disk b = 30 mm with e(r) = 0.002 (r/b)^2 at a = b/300, against the closed form"
plate:
  shape: disk
  size: 0.06          # diameter: b = 0.03 m
lattice:
  a: 1.0e-4           # b / 300
prestress:
  profile: power
  eps0: 0.002
  m: 2
  R_over_L: 0.5       # R = b
