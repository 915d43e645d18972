threshold: 0.7
compared: [p]
heldout: [gen_felt]
transition:
  trial: auto
  block: auto
  offsets: [-1, 0, 4]
paper_f1: {}
