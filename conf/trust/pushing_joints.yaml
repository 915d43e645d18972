# The trust study of EventNetP (trust/pushing.yaml) without the model reduction.
defaults:
  - pushing
  - _self_
reduced: []
