defaults:
  - /model@gen_zucchini: gen_zucchini
  - /model@gen_potato: gen_potato
  - /model@gen_carrot: gen_carrot
