# The ground-truth benchmark of the explanation methods (stage explain_benchmark,
# docs/pipeline.md item 18): simulated pushing trials, whatever the dataset, so it runs
# offline; blocks of encode.block_size drawn with encode.colormap, as the dataset's images.
seed: 0
n_trials: 6
# the last trials test (the others train and fit the scaler)
test_trials: 2
# one EventNetC per task (Adam, batch 64, the last epoch kept)
epochs: 4
learning_rate: 1.0e-03
# the shortcut task's labels: the pushing rule (conf/label/pushing.yaml)
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
# planted cause: a zigzag (+a, -a, ...) in this row's columns start .. start + width - 1, its
# sign the (random) label, a = amplitude x the row's standard deviation over training blocks
planted:
  row: F_y
  start: 3
  width: 4
  amplitude: 1.0
# shortcut: one extra row at 0.5 + contrast (label 1) or 0.5 - contrast (label 0) in this
# share of the training samples (the opposite elsewhere), random at test
shortcut:
  agreement: 0.95
  contrast: 0.5
# test samples explained (a seeded choice) and Integrated Gradients' steps
max_samples: 256
ig_steps: 16
methods: [paper, hirescam, released, integrated_gradients, occlusion, random]
