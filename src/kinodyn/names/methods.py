"""The one registry of explanation methods: config name -> title, kind and how it is computed.

``gradcam.methods`` takes the class-activation methods (kind ``cam``), the ground-truth
benchmark's ``explain_benchmark.methods`` every method; the report titles them from here, and
:mod:`kinodyn.explain` computes each from its fields, never from its name
(docs/pipeline.md items 14 and 17).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

MethodKind = Literal["cam", "input", "baseline"]
Score = Literal["logit", "probability"]
Weighting = Literal["gradcam", "hirescam"]


@dataclass(frozen=True)
class ExplanationMethod:
    """One method. ``cam``: a class-activation map of the network's target layer, from the
    class ``score`` with ``weighting`` ``gradcam`` (``sum_k w_k A_k``, ``w_k`` the spatial mean
    of the gradient) or ``hirescam`` (``sum_k dS/dA_k * A_k``); ``released`` marks the authors'
    released code's variant. ``input``: an attribution to the input cells (captum).
    ``baseline``: a random map, the chance level."""

    name: str
    title: str
    kind: MethodKind
    score: Score = "logit"
    weighting: Weighting = "gradcam"
    released: bool = False


METHODS: dict[str, ExplanationMethod] = {method.name: method for method in (
    ExplanationMethod("paper", "Grad-CAM", "cam"),
    ExplanationMethod("hirescam", "HiResCAM", "cam", weighting="hirescam"),
    ExplanationMethod("released", "Grad-CAM (released code)", "cam", score="probability",
                      released=True),
    ExplanationMethod("integrated_gradients", "Integrated Gradients", "input"),
    ExplanationMethod("occlusion", "Occlusion", "input"),
    ExplanationMethod("random", "random map", "baseline"),
)}

#: The class-activation methods (``gradcam.methods``), the paper's Grad-CAM first.
CAM_METHODS: tuple[str, ...] = tuple(name for name, m in METHODS.items() if m.kind == "cam")
#: Every method, in registry order (``explain_benchmark.methods``).
ALL_METHODS: tuple[str, ...] = tuple(METHODS)


def method_named(name: str) -> ExplanationMethod:
    """The registered method ``name``; ValueError naming the registered ones."""
    if name not in METHODS:
        raise ValueError(f"unknown explanation method {name!r}: one of {', '.join(METHODS)}")
    return METHODS[name]


def method_title(name: str) -> str:
    """How a report names the method ``name`` (an unregistered name is its own title)."""
    return METHODS[name].title if name in METHODS else name
