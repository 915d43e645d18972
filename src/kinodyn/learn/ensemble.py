"""Vectorised ensemble training: K networks of one architecture, one step updating all of them.

Member k is what :func:`kinodyn.learn.training.train_classifier` makes of its own model, data
and :class:`~kinodyn.learn.training.TrainConfig`: its own initial weights, its own batch order
(a ``torch.Generator`` seeded with its ``config.seed``, a fresh permutation of its own training
samples each epoch), its own learning rate and Adam state, its own validation data and epoch
selection. Only the arithmetic is shared: each step stacks one batch of every member into a
``(K, B, ...)`` tensor and runs one batched forward pass (:mod:`kinodyn.learn.ensemble_forward`),
one backward pass and one Adam update of the ``(K, P)`` parameter matrix. Float rounding differs
from the one-model loop (about 1e-7 per step); nothing else does.

Members may have different numbers of training samples: a member whose epoch has run out of
batches sits the remaining steps out (zero weight in the loss, no Adam step, its step count
kept), so its trajectory is exactly its own loop's.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional

from kinodyn.learn.ensemble_forward import Parameters, eventnet_c_logits
from kinodyn.learn.models import EventNetC
from kinodyn.learn.training import (
    EpochRecord,
    TrainConfig,
    TrainResult,
    deterministic_algorithms,
    training_autocast,
    validation_record,
)
from kinodyn.pipeline.progress import Progress

logger = logging.getLogger(__name__)

BatchedForward = Callable[[Parameters, torch.Tensor], torch.Tensor]
#: Adam's defaults in torch.optim.Adam, which the one-model loop uses.
BETAS, EPS = (0.9, 0.999), 1e-8
VALIDATION_BATCH = 256


def batched_forward(model: nn.Module) -> BatchedForward:
    """The batched forward pass of ``model``'s architecture (ValueError if there is none)."""
    if type(model) is EventNetC:
        return eventnet_c_logits
    raise ValueError(f"no vectorised ensemble for {type(model).__name__}")


class StackedParameters:
    """The members' parameters as one matrix ``flat`` ``(K, P)``, the network's parameter order
    along P; :meth:`views` are ``{name: (K, *shape)}`` views into it, each a leaf of its own (so
    that backward writes each gradient once, with no scatter into a ``(K, P)`` zero matrix)."""

    def __init__(self, models: Sequence[nn.Module]) -> None:
        first = dict(models[0].named_parameters())
        for model in models[1:]:
            shapes = {name: value.shape for name, value in model.named_parameters()}
            if shapes != {name: value.shape for name, value in first.items()}:
                raise ValueError("ensemble members must have the same parameter shapes")
        if {name for name, _ in models[0].named_buffers()}:
            raise ValueError("ensemble members must have no buffers")
        self.shapes = {name: value.shape for name, value in first.items()}
        self.flat = torch.stack([torch.cat([value.detach().reshape(-1) for value in
                                            model.parameters()]) for model in models])

    def views(self, requires_grad: bool = False) -> Parameters:
        out, start = {}, 0
        for name, shape in self.shapes.items():
            size = math.prod(shape)
            view = self.flat[:, start : start + size].view(len(self.flat), *shape)
            out[name] = view.requires_grad_(True) if requires_grad else view
            start += size
        return out

    def gradient(self, views: Parameters) -> torch.Tensor:
        """The ``(K, P)`` gradient gathered from the leaves of :meth:`views`."""
        grads = [view.grad for view in views.values()]
        assert all(grad is not None for grad in grads)
        return torch.cat([grad.reshape(len(self.flat), -1) for grad in grads], dim=1)

    def state_dict(self, row: torch.Tensor) -> dict[str, torch.Tensor]:
        """One member's ``(P,)`` row as its network's ``state_dict`` (contiguous copies)."""
        out, start = {}, 0
        for name, shape in self.shapes.items():
            size = math.prod(shape)
            out[name] = row[start : start + size].detach().reshape(shape).clone()
            start += size
        return out


class MaskedAdam:
    """``torch.optim.Adam`` (defaults, no weight decay) of every row of a ``(K, P)`` leaf at
    once, each row with its own learning rate and step count; a row whose ``active`` entry is 0
    is left exactly as it was (parameters, moments and step count)."""

    def __init__(self, flat: torch.Tensor, learning_rates: Sequence[float]) -> None:
        self.flat = flat
        self.lr = torch.tensor(learning_rates, dtype=torch.float64,
                               device=flat.device).unsqueeze(1)
        self.steps = torch.zeros(len(flat), 1, dtype=torch.float64, device=flat.device)
        self.m = torch.zeros_like(flat, requires_grad=False)
        self.v = torch.zeros_like(flat, requires_grad=False)

    @torch.no_grad()
    def step(self, grad: torch.Tensor, active: torch.Tensor) -> None:
        """One Adam step with ``grad`` ``(K, P)`` of the rows where ``active`` ``(K,)`` (bool)
        holds."""
        beta1, beta2 = BETAS
        on = active.to(self.flat.dtype).unsqueeze(1)
        self.steps += active.unsqueeze(1).to(torch.float64)
        self.m.add_(on * (1 - beta1) * (grad - self.m))
        self.v.add_(on * (1 - beta2) * (grad * grad - self.v))
        steps = self.steps.clamp(min=1)
        step_size = (self.lr / (1 - beta1**steps)).to(self.flat.dtype)
        root_correction = (1 - beta2**steps).sqrt().to(self.flat.dtype)
        denominator = self.v.sqrt() / root_correction + EPS
        self.flat.sub_(on * step_size * self.m / denominator)


@dataclass(frozen=True)
class Member:
    """One member's data: ``train_x`` ``(N, ...)`` float32, ``train_y`` ``(N,)`` int64,
    validation tensors likewise (or None), and its config (seed, learning rate, selection)."""

    model: nn.Module
    train_x: torch.Tensor
    train_y: torch.Tensor
    val_x: torch.Tensor | None
    val_y: torch.Tensor | None
    config: TrainConfig


def _check(members: Sequence[Member]) -> None:
    if not members:
        raise ValueError("an ensemble needs at least one member")
    first = members[0].config
    for member in members:
        c = member.config
        if (c.batch_size, c.precision) != (first.batch_size, first.precision):
            raise ValueError("ensemble members must share batch_size and precision")
        if len(member.train_x) != len(member.train_y) or len(member.train_x) == 0:
            raise ValueError(f"train_x and train_y must be non-empty and equally long, got "
                             f"{len(member.train_x)} and {len(member.train_y)}")
        if (member.val_x is None) != (member.val_y is None):
            raise ValueError("give both val_x and val_y, or neither")
        if c.selection == "validation" and member.val_x is None:
            raise ValueError('selection="validation" needs validation data (val_x, val_y)')
        if member.val_x is not None and (len(member.val_x) == 0
                                         or len(member.val_x) != len(member.val_y)):
            raise ValueError("val_x and val_y must be non-empty and equally long")


def _epoch_table(sizes: list[int], generators: list[torch.Generator], batch_size: int
                 ) -> tuple[torch.Tensor, torch.Tensor]:
    """Each member's fresh permutation, offset into the pooled samples and padded to the
    longest: (index ``(K, S * B)`` int64, weight ``(K, S * B)`` float32, 0 on padding)."""
    n_steps = max(math.ceil(size / batch_size) for size in sizes)
    index = torch.zeros(len(sizes), n_steps * batch_size, dtype=torch.int64)
    weight = torch.zeros(len(sizes), n_steps * batch_size)
    offset = 0
    for k, (size, generator) in enumerate(zip(sizes, generators, strict=True)):
        index[k, :size] = torch.randperm(size, generator=generator) + offset
        weight[k, :size] = 1.0
        offset += size
    return index, weight


def _padded_index(sizes: list[int]) -> torch.Tensor:
    """``(K, max size)`` indices of each member's rows in the pooled tensor, padded with its
    last row."""
    longest, offset, rows = max(sizes), 0, []
    for size in sizes:
        rows.append(offset + torch.arange(longest).clamp(max=size - 1))
        offset += size
    return torch.stack(rows)


@torch.no_grad()
def ensemble_logits(forward: BatchedForward, params: Parameters, x: torch.Tensor,
                    sizes: list[int], batch_size: int = VALIDATION_BATCH) -> list[torch.Tensor]:
    """Each member's float32 logits ``(N_k, C)`` of its own rows of the pooled ``x``
    ``(sum N_k, ...)``, in batches of ``batch_size`` per member."""
    index = _padded_index(sizes).to(x.device)
    chunks = [forward(params, x[index[:, start : start + batch_size]])
              for start in range(0, index.shape[1], batch_size)]
    logits = torch.cat(chunks, dim=1)
    return [logits[k, :size] for k, size in enumerate(sizes)]


def train_ensemble(members: Sequence[Member], names: Sequence[str] | None = None
                   ) -> list[TrainResult]:
    """Train every member at once; one :class:`TrainResult` per member, in order. Progress
    (one line per epoch outside a terminal) names the members ``names``.

    Each member's result is what ``train_classifier(member.model, ...)`` returns for it, up to
    float rounding (tests/test_ensemble.py). The members' models are not modified.
    """
    _check(members)
    forward = batched_forward(members[0].model)
    stacked = StackedParameters([member.model for member in members])
    optimiser = MaskedAdam(stacked.flat, [m.config.learning_rate for m in members])
    train_x = torch.cat([m.train_x for m in members])
    train_y = torch.cat([m.train_y for m in members])
    sizes = [len(m.train_x) for m in members]
    validated = [k for k, m in enumerate(members) if m.val_x is not None]
    val_x = torch.cat([members[k].val_x for k in validated]) if validated else None
    val_sizes = [len(members[k].val_x) for k in validated]
    generators = [torch.Generator().manual_seed(m.config.seed) for m in members]
    config = members[0].config
    epochs = max(m.config.epochs for m in members)
    histories: list[list[EpochRecord]] = [[] for _ in members]
    best_f1 = [-math.inf] * len(members)
    best_rows: list[torch.Tensor | None] = [None] * len(members)
    selected = [m.config.epochs for m in members]
    label = ", ".join(names) if names else f"ensemble of {len(members)}"
    with deterministic_algorithms(), Progress(f"train {label}: epoch", epochs,
                                              logger) as progress:
        for epoch in range(1, epochs + 1):
            started = time.perf_counter()
            # a member past its own epochs sits the rest out, its parameters kept as they are
            running = [epoch <= m.config.epochs for m in members]
            loss_sums = _train_epoch(forward, stacked, optimiser, train_x, train_y, sizes,
                                     generators, config, running)
            params = stacked.views()
            val_logits = (ensemble_logits(forward, params, val_x, val_sizes)
                          if val_x is not None else [])
            seconds = (time.perf_counter() - started) / len(members)
            for k, member in enumerate(members):
                if not running[k]:
                    continue
                record: EpochRecord = {"epoch": epoch, "train_loss": loss_sums[k] / sizes[k]}
                if k in validated:
                    assert member.val_y is not None
                    record.update(validation_record(val_logits[validated.index(k)],
                                                    member.val_y))
                else:
                    record.update(val_loss=None, val_macro_f1=None)
                record["seconds"] = seconds
                histories[k].append(record)
                if member.config.selection == "validation":
                    macro_f1 = record["val_macro_f1"]
                    assert isinstance(macro_f1, float)
                    if macro_f1 > best_f1[k]:
                        best_f1[k], selected[k] = macro_f1, epoch
                        best_rows[k] = stacked.flat[k].detach().clone()
            progress.done(f"{seconds:.2f} s per member")
    final = stacked.flat.detach()
    return [TrainResult(stacked.state_dict(final[k] if row is None else row), histories[k],
                        selected[k]) for k, row in enumerate(best_rows)]


def _train_epoch(forward: BatchedForward, stacked: StackedParameters, optimiser: MaskedAdam,
                 train_x: torch.Tensor, train_y: torch.Tensor, sizes: list[int],
                 generators: list[torch.Generator], config: TrainConfig,
                 running: list[bool]) -> list[float]:
    """One epoch of every ``running`` member (the others get no step); each member's summed
    (not averaged) training loss.

    Only the running members are computed, and only the steps in which one of them has a
    sample: a member's forward pass, loss and gradient are its own (batched matrix products,
    one member a matrix), so leaving the others out changes none of its bits."""
    index, weight = (t.to(train_x.device) for t in _epoch_table(sizes, generators,
                                                                 config.batch_size))
    members, batch_size = len(sizes), config.batch_size
    on = torch.tensor([k for k, r in enumerate(running) if r], dtype=torch.int64,
                      device=train_x.device)
    everyone = len(on) == members
    index, weight = index[on], weight[on]
    loss_sums = torch.zeros(members, dtype=torch.float64, device=train_x.device)
    steps = max(math.ceil(sizes[k] / batch_size) for k in on.tolist()) if len(on) else 0
    for start in range(0, steps * batch_size, batch_size):
        batch, w = index[:, start : start + batch_size], weight[:, start : start + batch_size]
        counts = w.sum(1)
        views = stacked.views(requires_grad=True)
        chosen = views if everyone else {name: view[on] for name, view in views.items()}
        with training_autocast(config.precision, train_x.device):
            logits = forward(chosen, train_x[batch])
        losses = functional.cross_entropy(logits.float().flatten(0, 1), train_y[batch].flatten(),
                                          reduction="none").view(len(on), -1)
        member_loss = (losses * w).sum(1) / counts.clamp(min=1)
        member_loss.sum().backward()
        active = torch.zeros(members, dtype=torch.bool, device=train_x.device)
        active[on] = counts > 0
        optimiser.step(stacked.gradient(views), active)
        loss_sums[on] += member_loss.detach().double() * counts.double()
    return loss_sums.tolist()
