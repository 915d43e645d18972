# Report settings of the sweeps (experiment/sweep.yaml; see cutting.yaml for what each key
# means): EventNetC1 alone, no held-out model. The sweep report (python -m kinodyn.sweep_report)
# draws its intervals with `bootstrap` of the experiments it reads.
threshold: 0.7
compared: [c1]
heldout: []
transition:
  trial: auto
  block: auto
  offsets: [-4, -1, 0, 1]
paper_f1:
  c1: {train: [0.85, 0.82], test: [0.85, 0.85]}
# trial-level 95 % intervals: a cluster bootstrap over the test trials and the seeds
bootstrap:
  resamples: 2000
  seed: 0
