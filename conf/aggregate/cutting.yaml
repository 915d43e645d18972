# Feature utilisation: a feature row "is used" by a sample when its normalised map has a cell
# above this threshold (the authors' notebook used 0.7).
threshold: 0.7
# Models compared in the transition figure and the comparison section (keys of `models`).
compared: [c1, c2, clstm]
# Leave-one-object-out models (keys of `models`), one per held-out object.
heldout: [gen_zucchini, gen_potato, gen_carrot]
# Transition sequence (Fig. 4): a test trial of the random split and the block b where its label
# switches; "auto" picks the first trial (in id order) with a 0 -> 1 switch that every compared
# model has samples around. Blocks shown: b + each offset.
transition:
  trial: auto
  block: auto
  offsets: [-4, -1, 0, 1]
# Published Table I F1 (C = 0, C = 1), shown beside ours.
paper_f1:
  c1: {train: [0.85, 0.82], test: [0.85, 0.85]}
  c2: {train: [0.85, 0.82], test: [0.84, 0.85]}
  clstm: {train: [0.87, 0.82], test: [0.83, 0.84]}
  gen_zucchini: {train: [0.85, 0.82], test: [0.91, 0.55]}
# trial-level 95 % intervals: a cluster bootstrap over the test trials and the seeds
bootstrap:
  resamples: 2000
  seed: 0
