# Grad-CAM as the paper states it: differentiate the logit, map = ReLU(sum_k w_k A_k).
# variant: released uses the authors' code instead (softmax probability, sum_k ReLU(w_k A_k)).
variant: paper
# 256 keeps the ConvLSTM's Grad-CAM under 1.2 GB (2048 took 5.5 GB) and is faster; clstm-s0's
# maps were byte-identical to those of 2048, and no table or figure of the reports changed.
batch_size: 256
