# The pushing task's label rule (label/pushing.yaml), on the same trials.
defaults:
  - pushing
