# Report settings of the pushing task (see cutting.yaml for what each key means).
threshold: 0.7
compared: [p]
heldout: [gen_cork, gen_sandpaper, gen_felt, gen_gouache_paper, gen_crafting_paper]
transition:
  trial: auto
  block: auto
  offsets: [-1, 0, 4]
paper_f1:
  p: {train: [0.99, 0.95], test: [0.97, 0.95]}
# trial-level 95 % intervals: a cluster bootstrap over the test trials and the seeds
bootstrap:
  resamples: 2000
  seed: 0
