# A name that cannot be a folder.
scene:
  name: "../escape"
plate:
  size: 0.06
lattice:
  a: 1e-4
