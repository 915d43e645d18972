"""The one registry of network architectures: name -> class, input kind, title, smallest block.

The params' rules (:mod:`kinodyn.pipeline.params`: which names ``models.*.architecture`` and
``trust.reduced`` accept), training (:func:`kinodyn.learn.models.build_model`,
:func:`kinodyn.learn.reduced.build_reduced`), the trust study and the report (titles) all read
it. It imports no torch, so the params' checks (run
by every stage) stay light: a class is imported from its module when it is built.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Literal

InputKind = Literal["image", "sequence"]
Role = Literal["model", "reduced"]


@dataclass(frozen=True)
class Architecture:
    """One network: ``role`` ``model`` is trainable as ``models.<key>.architecture``,
    ``reduced`` only as a reduced network of the trust study (``trust.reduced``)."""

    name: str
    module: str
    class_name: str
    input_kind: InputKind
    title: str
    min_block_size: int
    role: Role

    def model_class(self) -> type:
        return getattr(importlib.import_module(self.module), self.class_name)


_MODELS = "kinodyn.learn.models"
_REDUCED = "kinodyn.learn.reduced"

#: Every architecture, by name. Smallest blocks: (1,5) and (1,3) kernels remove 6 columns, a
#: single (1,5) kernel 4; the ConvLSTM's convolutions are size-preserving.
ARCHITECTURES: dict[str, Architecture] = {spec.name: spec for spec in (
    Architecture("eventnet_c", _MODELS, "EventNetC", "image", "EventNetC", 7, "model"),
    Architecture("eventnet_clstm", _MODELS, "EventNetCLSTM", "sequence", "EventNetCLSTM", 1,
                 "model"),
    Architecture("reduced_net1", _REDUCED, "ReducedNet1", "image", "ReducedNet1", 7, "reduced"),
    Architecture("reduced_net2", _REDUCED, "ReducedNet2", "image", "ReducedNet2", 7, "reduced"),
    Architecture("reduced_net3", _REDUCED, "ReducedNet3", "image", "ReducedNet3", 5, "reduced"),
)}

#: The paper's names of the configured model keys (``models.<key>``) it reports.
PAPER_TITLES: dict[str, str] = {"c1": "EventNetC1", "c2": "EventNetC2", "clstm": "EventNetCLSTM",
                                "p": "EventNetP"}


def names(role: Role) -> tuple[str, ...]:
    """The architecture names of one role, in registry order."""
    return tuple(name for name, spec in ARCHITECTURES.items() if spec.role == role)


def architecture(name: str, role: Role) -> Architecture:
    """The registered architecture ``name`` of ``role``; ValueError naming the allowed ones."""
    spec = ARCHITECTURES.get(name)
    if spec is None or spec.role != role:
        what = "model" if role == "model" else "reduced model"
        raise ValueError(f"unknown {what} {name!r}: one of {', '.join(names(role))}")
    return spec


def model_title(key: str) -> str:
    """The paper's name of a model key (``gen_<object>``: EventNetGen with that object out) or
    of a reduced network; any other key is its own title."""
    if key.startswith("gen_"):
        return f"EventNetGen ({key[4:].replace('_', ' ')} out)"
    spec = ARCHITECTURES.get(key)
    if spec is not None and spec.role == "reduced":
        return spec.title
    return PAPER_TITLES.get(key, key)
