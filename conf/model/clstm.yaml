# EventNetCLSTM: 3 ConvLSTM layers over the 3 most recent images of the same trial.
architecture: eventnet_clstm
split: random
learning_rate: 1.0e-03
epochs: 25
# Training steps under bfloat16 autocast (weights and Adam in float32; validation, test and
# Grad-CAM in float32): 1.8x faster on CPUs with AVX512-BF16/AMX, where its 25 epochs dominate
# the reproduction (README, Performance). float32 gives the plain-precision model.
precision: bfloat16
