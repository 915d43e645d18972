# Grad-CAM as the paper states it: differentiate the logit, map = ReLU(sum_k w_k A_k).
# variant: released uses the authors' code instead (softmax probability, sum_k ReLU(w_k A_k)).
variant: paper
batch_size: 2048
