# Two files that name each other as base.
base: base-cycle-b.yaml
plate:
  size: 0.06
