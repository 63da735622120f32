# Snapshot times out of order.
plate:
  size: 0.06
lattice:
  a: 1e-4
output:
  snapshot_times: [0.11, 0.67, 0.26]
