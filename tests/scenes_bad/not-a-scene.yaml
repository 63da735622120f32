# A list, not a mapping of sections.
- plate
- lattice
