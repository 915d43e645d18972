# EventNetCLSTM: 3 ConvLSTM layers over the 3 most recent images of the same trial.
architecture: eventnet_clstm
split: random
learning_rate: 1.0e-03
epochs: 25
# float32, like every model: its bytes are the same on every x86-64 CPU with the numerics
# pinned (kinodyn.numerics). Setting the precision to bfloat16 trains the steps under autocast,
# faster only on a CPU with native bfloat16 (AVX512-BF16/AMX) and with KINODYN_NUMERICS=native;
# its bytes then depend on the CPU, and the train stage says so in its log.
precision: float32
