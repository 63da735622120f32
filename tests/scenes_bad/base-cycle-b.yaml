# Two files that name each other as base.
base: base-cycle-a.yaml
lattice:
  a: 1e-4
