# @package _global_
# The colormap and horizon sweeps on the real cutting data (README "What the colormap and the
# horizon change"), cheap enough for 2 cores: EventNetC1 alone (its three seeds train together
# as one ensemble), a light trust study without reduced networks, no held-out model. Its
# reports go to reports/cutting_sweep/ inside each experiment, never over reports/cutting/.
# One job of the sweep: python -m kinodyn.sweep --multirun +experiment=sweep encode.colormap=…
defaults:
  - override /dataset: cutting
  # EventNetC1 alone (Table I's, on the random split): the cutting dataset's other models dropped
  - override /model@models.c2: null
  - override /model@models.clstm: null
  - override /model@models.gen_zucchini: null
  - override /model@models.gen_potato: null
  - override /model@models.gen_carrot: null
  - _self_
dataset:
  name: cutting_sweep
# one training process: the three seeds train as one ensemble (kinodyn.learn.ensemble), and
# a sweep's two jobs at once (hydra.launcher.n_jobs=2) fill the two cores
train:
  workers: 1
# The trust study of the sweeps: EventNetC1 with small samples, no reduced networks (sized as
# the smoke dataset's, for one sweep job on 2 cores).
trust:
  models: [c1]
  reduction_reference: c1
  reduced: []
  max_samples: 64
  label_randomisation_epochs: 1
  label_randomisation_samples: 256
# The report: EventNetC1 alone, no held-out model. The sweep report (python -m
# kinodyn.sweep_report) draws its intervals with `bootstrap` of the experiments it reads.
aggregate:
  compared: [c1]
  heldout: []
  # EventNetC1's published F1 alone. An interpolation, since it REPLACES the dataset's table
  # (a mapping written here would be merged into it, keeping the other models' rows).
  paper_f1: "${oc.create:{c1: {train: [0.85, 0.82], test: [0.85, 0.85]}}}"
