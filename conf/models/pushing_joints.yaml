# EventNetP on the random split and one model with felt held out, now on 11-row images.
defaults:
  - /model@p: p
  - /model@gen_felt: gen_felt
