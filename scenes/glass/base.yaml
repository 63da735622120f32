# Soda-lime glass at its measured toughness on the study's set-up (docs/validation.md): the
# study's 60 mm square, profile (m 5, R = 0.84 L), 2.4 mm hole and drive (udot_r 15 m/s), with
# the threshold from K_Ic at the spacing (docs/model.md §5a).  Each ctNN.yaml sets eps0 for a
# centre tension of about NN MPa.
base: ../paper/base.yaml
scene:
  name: glass-base
  description: "Soda-lime glass, K_Ic 0.75 MPa sqrt(m), the study's plate, profile and impact"
material:
  E: 72e9
  nu: 0.22
  rho: 2500
  plane: strain
lattice:
  a: 2.0e-4            # ct30's coarsest usable spacing; ct45 and ct60 set their own (docs/validation.md)
fracture:
  K_Ic: 0.75e6         # Pa sqrt(m): G_c = K_Ic^2 / E' = 7.43 J/m^2
  measure: elastic     # the stress-carrying strain: the eigen-expansion carries no stress
  crack_faces: free    # the consistent reading; the bench also runs study
analysis:
  plots: true
