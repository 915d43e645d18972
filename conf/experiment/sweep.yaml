# @package _global_
# The colormap and horizon sweeps on the real cutting data (README "What the colormap and the
# horizon change"), cheap enough for 2 cores: EventNetC1 alone (its three seeds train together
# as one ensemble), a light trust study without reduced networks, no held-out model. Its
# reports go to reports/cutting_sweep/ inside each experiment, never over reports/cutting/.
# One job of the sweep: python -m kinodyn.sweep --multirun +experiment=sweep encode.colormap=…
defaults:
  - override /dataset: cutting
  - override /label: cutting
  - override /models: sweep
  - override /trust: sweep
  - override /aggregate: sweep
  - _self_
dataset:
  name: cutting_sweep
# one training process: the three seeds train as one ensemble (kinodyn.learn.ensemble), and
# a sweep's two jobs at once (hydra.launcher.n_jobs=2) fill the two cores
train:
  workers: 1
