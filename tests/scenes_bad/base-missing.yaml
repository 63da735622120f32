# A base file that does not exist.
base: no-such-file.yaml
plate:
  size: 0.06
