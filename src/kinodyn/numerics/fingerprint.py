"""The numerics fingerprint: does this machine compute the pipeline's kind of arithmetic bit for
bit like another one?

Five small fixed workloads of the kinds the pipeline runs (a CNN of EventNetC's shape and a
ConvLSTM of EventNetCLSTM's trained a few Adam steps in float32, a float32 matrix product, NumPy
ufuncs and a NumPy float64 BLAS product), from inputs made without any random-number generator;
each gives a SHA-256 prefix of its result's bytes. Two machines with equal digests compute
those workloads identically. The workloads and digests are those of
``../shared/numerics/fingerprint.py``, whose ``reference.txt`` holds them for an x86-64 CPU
with AVX2 only (``tests/test_numerics.py`` checks ours against it). Run it with
``kinodyn fingerprint``; it takes a few seconds on one thread.
"""

from __future__ import annotations

import hashlib
import logging

import numpy as np
import torch
from torch import nn

logger = logging.getLogger(__name__)

#: The workloads, in the order they are printed and recorded.
WORKLOADS: tuple[str, ...] = (
    "cnn float32, 20 Adam steps", "convlstm float32, 8 Adam steps", "torch float32 matmul",
    "numpy ufuncs exp/log/tanh/sin", "numpy float64 matmul")


def digest(*arrays: torch.Tensor | np.ndarray) -> str:
    """The first 16 hex digits of the SHA-256 of the arrays' bytes, in order."""
    hasher = hashlib.sha256()
    for array in arrays:
        values = array.detach().numpy() if isinstance(array, torch.Tensor) else np.asarray(array)
        hasher.update(np.ascontiguousarray(values).tobytes())
    return hasher.hexdigest()[:16]


def smooth_inputs(*shape: int) -> torch.Tensor:
    """float32 values in [0, 1] of ``shape`` from a sine of the flat index (no RNG)."""
    count = int(np.prod(shape))
    values = torch.sin(torch.arange(count, dtype=torch.float64) * 0.7311) * 0.5 + 0.5
    return values.float().reshape(shape)


def deterministic_init(model: nn.Module) -> None:
    """Every parameter tensor ``i`` set to ``0.1 cos((0.37 + 0.01 i) k)`` of its flat index k."""
    with torch.no_grad():
        for index, parameter in enumerate(model.parameters()):
            count = parameter.numel()
            angle = torch.arange(count, dtype=torch.float64) * (0.37 + 0.01 * index)
            parameter.copy_((torch.cos(angle) * 0.1).float().reshape(parameter.shape))


class FingerprintCNN(nn.Module):
    """EventNetC's shape: convolutions (1, 5), (1, 3), (1, 1) over (B, 3, 9, 10) images."""

    def __init__(self) -> None:
        super().__init__()
        self.c1 = nn.Conv2d(3, 32, (1, 5))
        self.c2 = nn.Conv2d(32, 64, (1, 3))
        self.c3 = nn.Conv2d(64, 128, (1, 1))
        self.fc = nn.Linear(128 * 9 * 4, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(B, 3, 9, 10)`` images to ``(B, 2)`` logits."""
        hidden = nn.functional.leaky_relu(self.c2(self.c1(x)))
        return self.fc(self.c3(hidden).flatten(1))


class FingerprintConvLSTM(nn.Module):
    """EventNetCLSTM's shape: three ConvLSTM layers of 32 channels over (B, T, 3, 9, 10)."""

    def __init__(self) -> None:
        super().__init__()
        self.gates = nn.ModuleList(nn.Conv2d(channels + 32, 128, (1, 5), padding=(0, 2))
                                   for channels in (3, 32, 32))
        self.fc = nn.Linear(32 * 9 * 10, 2)

    def forward(self, sequence: torch.Tensor) -> torch.Tensor:
        """``(B, T, 3, 9, 10)`` image sequences to ``(B, 2)`` logits of the last step."""
        x = sequence
        for gate in self.gates:
            hidden = cell = torch.zeros(x.shape[0], 32, 9, 10)
            outputs = []
            for step in range(x.shape[1]):
                i, f, o, g = torch.chunk(gate(torch.cat([x[:, step], hidden], 1)), 4, 1)
                cell = torch.sigmoid(f) * cell + torch.sigmoid(i) * torch.tanh(g)
                hidden = torch.sigmoid(o) * torch.tanh(cell)
                outputs.append(hidden)
            x = torch.stack(outputs, 1)
        return self.fc(x[:, -1].flatten(1))


def trained_digest(model: nn.Module, x: torch.Tensor, steps: int) -> str:
    """Digest of ``model``'s parameters after ``steps`` Adam steps (lr 1e-3) on batches of 64
    of ``x``, labels alternating 0, 1."""
    deterministic_init(model)
    labels = torch.arange(x.shape[0]) % 2
    optimiser = torch.optim.Adam(model.parameters(), 1e-3)
    for step in range(steps):
        batch = slice((step % 4) * 64, (step % 4 + 1) * 64)
        optimiser.zero_grad()
        nn.functional.cross_entropy(model(x[batch]), labels[batch]).backward()
        optimiser.step()
    return digest(*model.parameters())


def fingerprint() -> dict[str, str]:
    """``{workload: digest}`` for :data:`WORKLOADS`, computed in this process as it is."""
    a, b = smooth_inputs(192, 300), smooth_inputs(300, 160)
    v = np.sin(np.arange(200_000) * 0.001) * 3.0
    digests = (
        trained_digest(FingerprintCNN(), smooth_inputs(256, 3, 9, 10), 20),
        trained_digest(FingerprintConvLSTM(), smooth_inputs(256, 3, 3, 9, 10), 8),
        digest(a @ b),
        digest(np.exp(v), np.log1p(np.abs(v)), np.tanh(v), np.sin(v * 7.1)),
        digest(np.outer(v[:300], v[300:600]) @ np.outer(v[600:900], v[900:1200])),
    )
    return dict(zip(WORKLOADS, digests, strict=True))


def main(argv: list[str] | None = None) -> int:
    """``kinodyn fingerprint``: log the digests as ``../shared/numerics/fingerprint.py`` prints
    them (it takes no arguments)."""
    from kinodyn.failures import ArgumentParser

    ArgumentParser(prog="kinodyn fingerprint", description=__doc__).parse_args(argv)
    import kinodyn.numerics as numerics

    logging.basicConfig(level=logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    logger.info("%s", numerics.summary_line(numerics.numerics_in_force()))
    for name, value in fingerprint().items():
        logger.info("%s  %s", value, name)
    return 0

