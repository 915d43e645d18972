"""Using a trained run outside the pipeline: per block P(C = 1), class and main feature, for a
trial folder (batch) or a live stream of rows (:class:`~kinodyn.online.predictor.Predictor`),
and the ONNX export for controllers without Python (:mod:`kinodyn.online.export`).

``kinodyn.Predictor`` loads this on first use (``import kinodyn`` stays light).
"""
