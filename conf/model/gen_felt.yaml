# EventNetP with the felt surface held out (leave-one-surface-out).
architecture: eventnet_c
split: loo_felt
learning_rate: 3.0e-04
epochs: 30
precision: float32
