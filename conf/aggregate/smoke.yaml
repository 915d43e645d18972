threshold: 0.7
compared: [p]
heldout: [gen_felt]
transition:
  trial: auto
  block: auto
  offsets: [-1, 0, 4]
paper_f1: {}
# trial-level 95 % intervals: a cluster bootstrap over the test trials and the seeds
bootstrap:
  resamples: 2000
  seed: 0
