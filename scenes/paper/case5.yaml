# Study case 5 (docs/model.md §10): profile exponent 3.
base: base.yaml
scene:
  name: paper-case5
  description: "Study case 5: udot_r 15 m/s, m 3, eps0 0.002, eps_b / eps0 1.5"
prestress:
  m: 3
