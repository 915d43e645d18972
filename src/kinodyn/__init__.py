"""Kinodynamic images: interpretable outcome prediction for contact-rich manipulation.

The one-call loader for notebooks is :func:`kinodyn.load_split`; it is imported on first use,
so ``import kinodyn`` (and so every stage) does not load the ingest chain. So is
:class:`kinodyn.Predictor` (:mod:`kinodyn.online.predictor`: a trained run on new trials or a
live stream of rows).

Layout: :mod:`kinodyn.data` (stages simulate to label), :mod:`kinodyn.learn` (train),
:mod:`kinodyn.explain` (gradcam, trust), :mod:`kinodyn.report` (aggregate),
:mod:`kinodyn.pipeline` (what every stage shares), :mod:`kinodyn.tools` (benchmark, diff,
sweep); :mod:`kinodyn.config` composes params.yaml.

Importing the package first pins the process's numerics (:mod:`kinodyn.numerics`: the AVX2
code paths and one thread per library), so that every ``kinodyn <subcommand>`` computes
like the stages do.
"""

from __future__ import annotations

from typing import Any

from kinodyn.numerics import pin_numerics

pin_numerics()

__all__ = ["Predictor", "SplitData", "load_split"]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name == "Predictor":
        from kinodyn.online.predictor import Predictor

        return Predictor
    if name in __all__:
        from kinodyn.data import loader

        return getattr(loader, name)
    raise AttributeError(f"module 'kinodyn' has no attribute {name!r}")
