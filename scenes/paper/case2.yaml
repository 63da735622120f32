# Study case 2 (MODEL §7): the reference case; every value is the base's.
base: base.yaml
scene:
  name: paper-case2
  description: "Study case 2: udot_r 15 m/s, m 5, eps0 0.002, eps_b / eps0 1.5"
