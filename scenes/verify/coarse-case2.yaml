# Study case 2 at a = 0.6 mm (101 x 116 nodes): the whole pipeline in seconds.
base: ../paper/case2.yaml
scene:
  name: verify-coarse-case2
  description: "Study case 2 at a = 0.6 mm, for quick checks of the whole pipeline"
lattice:
  a: 6.0e-4
