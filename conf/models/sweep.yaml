# EventNetC1 alone (Table I's, on the random split): the model of the colormap and horizon
# sweeps (experiment/sweep.yaml).
defaults:
  - /model@c1: c1
