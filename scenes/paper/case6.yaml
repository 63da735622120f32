# Study case 6 (docs/model.md §10): profile exponent 2.
base: base.yaml
scene:
  name: paper-case6
  description: "Study case 6: udot_r 15 m/s, m 2, eps0 0.002, eps_b / eps0 1.5"
prestress:
  m: 2
