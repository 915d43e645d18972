# The same simulated trials as dataset=pushing.
defaults:
  - pushing
