# EventNetCLSTM: 3 ConvLSTM layers over the 3 most recent images of the same trial.
architecture: eventnet_clstm
split: random
learning_rate: 1.0e-03
epochs: 25
