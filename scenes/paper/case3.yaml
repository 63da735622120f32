# Study case 3 (docs/model.md §10): half the eigenstrain.
base: base.yaml
scene:
  name: paper-case3
  description: "Study case 3: udot_r 15 m/s, m 5, eps0 0.001, eps_b / eps0 3"
prestress:
  eps0: 0.001
