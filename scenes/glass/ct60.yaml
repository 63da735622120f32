# Soda-lime glass at its measured toughness, centre tension about 60 MPa (eps0 0.001951: the centre
# stress at a = 0.1 mm is 30.76 MPa per 0.001 of eps0 for this material and profile).
base: base.yaml
scene:
  name: glass-ct60
  description: "Soda-lime glass, K_Ic 0.75 MPa sqrt(m), centre tension about 60 MPa"
prestress:
  eps0: 0.001951
lattice:
  a: 7.0710678e-5      # 0.071 mm: the threshold must exceed the static elastic strain, which needs a <= 0.0873 mm
