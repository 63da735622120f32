# The scene's name given twice, at the top and under scene.
name: one
scene:
  name: two
plate:
  size: 0.06
lattice:
  a: 1e-4
