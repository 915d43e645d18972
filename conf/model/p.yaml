# EventNetP (Table I): the paper's CNN on the pushing task.
architecture: eventnet_c
split: random
learning_rate: 3.0e-04
epochs: 30
precision: float32
