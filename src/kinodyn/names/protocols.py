"""How a run chooses its epoch: the training protocols of ``train.selection``
(docs/pipeline.md item 13).

- ``validation``: train on the training trials less the validation trials (a seeded 20 %),
  keep the epoch of best validation macro-F1.
- ``last``: the same training, keep the last epoch.
- ``refit``: choose the number of epochs E as ``validation`` does, then train again from the
  same initial weights on *all* training trials for E epochs and keep that model. The test
  side is never read; the validation trials only choose E.
- ``test``: the authors' released protocol (``+experiment=authors_protocol``): train on all
  training trials and keep the epoch of best *test* macro-F1. The test set chose the model, so
  its numbers are optimistic; reports and metrics mark them OPTIMISTIC. Never a default.
"""

from __future__ import annotations

PROTOCOLS: tuple[str, ...] = ("validation", "last", "refit", "test")
#: Protocols whose test numbers are optimistic (the test set chose the model).
OPTIMISTIC: frozenset[str] = frozenset({"test"})


def loop_selection(protocol: str) -> str:
    """The training loop's own selection (:data:`kinodyn.learn.training.SELECTIONS`) in the
    first (or only) training of ``protocol``."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"train.selection must be one of {', '.join(PROTOCOLS)}, "
                         f"got {protocol!r}")
    return "last" if protocol == "last" else "validation"


def carves_validation(protocol: str) -> bool:
    """Whether the first training holds out validation trials (all but ``test``)."""
    loop_selection(protocol)  # checks the name
    return protocol != "test"
