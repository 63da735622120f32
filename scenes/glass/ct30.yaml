# Soda-lime glass at its measured toughness, centre tension about 30 MPa (eps0 0.0009755: the centre
# stress at a = 0.1 mm is 30.76 MPa per 0.001 of eps0 for this material and profile).
base: base.yaml
scene:
  name: glass-ct30
  description: "Soda-lime glass, K_Ic 0.75 MPa sqrt(m), centre tension about 30 MPa"
prestress:
  eps0: 0.0009755
