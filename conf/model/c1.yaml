# EventNetC1 (Table I): the paper's CNN on the random split.
architecture: eventnet_c
split: random
learning_rate: 1.0e-03
epochs: 25
precision: float32
