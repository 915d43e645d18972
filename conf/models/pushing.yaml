# EventNetP on the random split, and one model per held-out surface.
defaults:
  - /model@p: p
  - /model@gen_cork: gen_cork
  - /model@gen_sandpaper: gen_sandpaper
  - /model@gen_felt: gen_felt
  - /model@gen_gouache_paper: gen_gouache_paper
  - /model@gen_crafting_paper: gen_crafting_paper
