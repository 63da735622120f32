# Study case 4 (docs/model.md §10): a quarter of the eigenstrain.
base: base.yaml
scene:
  name: paper-case4
  description: "Study case 4: udot_r 15 m/s, m 5, eps0 0.0005, eps_b / eps0 6"
prestress:
  eps0: 0.0005
# fig8: the crack-speed trace of this case
analysis:
  plots: true
