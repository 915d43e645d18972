# The class-activation methods computed by stage gradcam, one raw map each (docs/pipeline.md
# items 14 and 18). The FIRST is what the paper's figures use and compare with the paper:
# `paper`, Grad-CAM as the paper states it (differentiate the logit, map = ReLU(sum_k w_k A_k)).
# `hirescam`: sum_k dS/dA_k * A_k cell by cell, the logit's own decomposition for EventNetC;
# `released`: the authors' code (softmax probability, sum_k ReLU(w_k A_k)). Each method is one
# more forward and backward pass over every sample.
methods: [paper, hirescam]
# 256 keeps the ConvLSTM's Grad-CAM under 1.2 GB (2048 took 5.5 GB) and is faster; clstm-s0's
# maps were byte-identical to those of 2048, and no table or figure of the reports changed.
batch_size: 256
