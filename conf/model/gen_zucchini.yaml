# EventNetGen with zucchini held out (leave-one-object-out, H = label.heldout_horizon).
architecture: eventnet_c
split: loo_zucchini
learning_rate: 1.0e-03
epochs: 25
precision: float32
