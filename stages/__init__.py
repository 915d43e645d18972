"""The pipeline's stages, one module each (``python -m stages.<name>``, as dvc.yaml runs them).

Importing the package pins the process's numerics first (:mod:`kinodyn.numerics`), before any
stage module loads NumPy or torch.
"""

from kinodyn.numerics import pin_numerics

pin_numerics()
