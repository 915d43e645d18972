defaults:
  - /model@c1: c1
  - /model@c2: c2
  - /model@clstm: clstm
