# Inherits a file with an error: the message names that file and its line.
base: nu-unstable.yaml
impact: false
