# A dotted key in a file: render.queue_mb set with the render section left off.
plate:
  size: 0.06
lattice:
  a: 1e-4
render.queue_mb: 641
