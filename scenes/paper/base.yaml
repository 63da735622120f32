# The values the study's six cases share (docs/model.md §10); each case file states what differs.
scene:
  name: paper-base
  description: "Study's common set-up: glass, 60 mm square, a = 0.1 mm, R = 0.84 L, 2.4 mm hole"
material:
  E: 70e9
  nu: 0.2
  rho: 2500
  plane: strain
plate:
  shape: square
  size: 0.06
lattice:
  a: 1.0e-4
prestress:
  profile: study
  eps0: 0.002
  m: 5
  R_over_L: 0.84
static:
  tol: 1.0e-10
impact:
  hole_diameter: 2.4e-3
  udot_r: 15
fracture:
  eps_b: 0.003
  measure: total
  crack_faces: study   # the study's algorithm as published (docs/model.md §3c)
dynamics:
  dt_factor: 0.45
  zeta: 0.1
  t_end: 1.2
output:
  static_h5: false     # only case 2 needs static.h5 (fig1); the static cache serves re-runs
analysis:
  plots: false         # per-run panels only where `rupert paper` uses them (cases 1, 2, 4)
