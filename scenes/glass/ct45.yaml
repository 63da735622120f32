# Soda-lime glass at its measured toughness, centre tension about 45 MPa (eps0 0.001463: the centre
# stress at a = 0.1 mm is 30.76 MPa per 0.001 of eps0 for this material and profile).
base: base.yaml
scene:
  name: glass-ct45
  description: "Soda-lime glass, K_Ic 0.75 MPa sqrt(m), centre tension about 45 MPa"
prestress:
  eps0: 0.001463
lattice:
  a: 1.41421356e-4      # 0.141 mm: the threshold must exceed the static elastic strain, which needs a <= 0.155 mm
