# Study case 1 (docs/model.md §10): the slower drive, udot_r = 8 m/s.
base: base.yaml
scene:
  name: paper-case1
  description: "Study case 1: udot_r 8 m/s, m 5, eps0 0.002, eps_b / eps0 1.5"
impact:
  udot_r: 8
# fig3: the pattern and area distribution of this case
analysis:
  plots: true
