# EventNetC2: as C1 but for the learning rate (and its own random initialisation).
architecture: eventnet_c
split: random
learning_rate: 5.0e-04
epochs: 25
precision: float32
