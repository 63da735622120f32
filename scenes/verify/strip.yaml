# Dynamic fracture in a strip under fixed grips (docs/model.md §6a, docs/validation.md): a
# strip of soda-lime glass 20 mm wide and 120 mm long held by grips at uy = +-d on its long
# edges (ux free), with a 5 mm flaw along the rows from the left edge, midway between two rows.  The
# grips act in the static stage and stay held; the flaw's tip is over the threshold there and
# runs at the first step.  d = 1.23 um gives G = sigma^2 W / (2 M) = 11.2 J/m^2, about 1.5 G_c
# (G_c = K_Ic^2 / E' = 7.43 J/m^2).  `rupert bench strip` runs G / G_c from 0.8 to 4.
scene:
  name: verify-strip
  description: "Fixed-grip strip with an edge flaw at G/G_c = 1.5: a running crack and its speed"
material:
  E: 72e9
  nu: 0.22
  rho: 2500
  plane: strain
plate:
  shape: rectangle
  size: 0.12
  height: 0.02
lattice:
  a: 1.0e-4
fracture:
  K_Ic: 0.75e6
boundary:
  top: {uy: 1.23e-6}
  bottom: {uy: -1.23e-6}
flaws:
  - {x: -0.057525, y: 0, length: 0.00505, angle: 0}   # from a/2 outside the left edge
dynamics:
  t_end: 3.0      # 2 t c_r / L: a crack at 0.7 c_r crosses the 115 mm ligament by 2.74
  zeta: 0.6       # per 2 c_r / L: 0.1 per 2 c_r / W, as rupert bench strip
