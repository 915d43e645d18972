# The ground-truth benchmark of the explanation methods (stage explain_benchmark,
# docs/pipeline.md item 18): simulated pushing trials, whatever the dataset, so it runs
# offline; blocks of encode.block_size drawn with encode.colormap, as the dataset's images.
# Every seed simulates its own trials and trains its own models; the report's intervals and
# tiers are over these seeds (kinodyn.explain.groundtruth_verdict).
seeds: [0, 1, 2, 3, 4]
n_trials: 6
# the last trials test (the others train and fit the scaler)
test_trials: 2
# one EventNetC per task and seed (Adam, batch 64, the last epoch kept)
epochs: 4
learning_rate: 1.0e-03
# the shortcut task's labels: the pushing rule (conf/label/pushing.yaml)
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
# three planted causes in one row, each with random labels, a = amplitude x the row's standard
# deviation over training blocks: zigzag (+a, -a, ...) of sign the label in columns
# start .. start + width - 1 (inside every conv3 column's receptive field, and relational);
# the same zigzag in edge_start .. edge_start + edge_width - 1 (the block's last columns: only
# the last conv3 columns see it, so a CAM can localise it in time); offset: +a or -a (the
# label's sign) over start .. start + width - 1 (each cell alone tells the label)
planted:
  row: F_y
  start: 3
  width: 4
  edge_start: 8
  edge_width: 2
  amplitude: 1.0
# shortcut: one extra row at 0.5 + contrast (label 1) or 0.5 - contrast (label 0) in this
# share of the training samples (the opposite elsewhere), random at test. The reliance gate:
# a seed whose model loses less test accuracy than min_accuracy_drop when the marker is
# random does not rely on it, and its detection rate is not scored
shortcut:
  agreement: 0.95
  contrast: 0.5
  min_accuracy_drop: 0.1
# test samples explained per task and seed (a seeded choice), the first standard_samples of
# them also scored by the standard metrics (Quantus, captum; zigzag task), and Integrated
# Gradients' steps
max_samples: 64
standard_samples: 32
ig_steps: 16
methods: [paper, hirescam, released, integrated_gradients, occlusion, random]
