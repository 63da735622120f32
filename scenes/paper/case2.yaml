# Study case 2 (docs/model.md §10): the reference case, the base's values, with the outputs its panels need.
base: base.yaml
scene:
  name: paper-case2
  description: "Study case 2: udot_r 15 m/s, m 5, eps0 0.002, eps_b / eps0 1.5"
# fig1 (static.h5), fig3, fig7, fig8 (analysis panels), fig5 (the four snapshots) and the
# whole-plate movie
output:
  static_h5: true
  snapshot_times: [0.11, 0.26, 0.67, 1.2]
analysis:
  plots: true
render:
  width: 1280
  height: 720
  field: sigma_max
