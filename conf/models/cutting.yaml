# The cutting models of Table I: C1, C2, CLSTM on the random split; Gen per held-out object.
defaults:
  - /model@c1: c1
  - /model@c2: c2
  - /model@clstm: clstm
  - /model@gen_zucchini: gen_zucchini
  - /model@gen_potato: gen_potato
  - /model@gen_carrot: gen_carrot
