"""How much of the simulated pushing data's inhibition the contact causes: each trial against a
frictionless replay of itself (same trajectory, coupling and noise; stage simulate writes both,
:func:`kinodyn.data.simulated_files.contact_table`).

A block is inhibited as the labels have it (:func:`kinodyn.data.labels.inhibited_blocks` on the
relative y displacement, :func:`kinodyn.data.blocks.relative_blocks`); it is *caused by contact*
when it is inhibited in the trial and not in its frictionless replay. Per surface and added
mass, the share caused by contact is ``caused / inhibited`` (n/a where nothing is inhibited).

The cause of an inhibited block is read from what only the simulator knows, at the block's last
row (the row its label reads), in this order (:data:`CAUSES`):

- **rest**: no phase commands motion (before the first phase, between two, after the last);
- **ramp end**: the row is in a phase's final ramp, the command slowing to 0;
- **break-away**: the box is stuck and has not slid since its phase began (the force is still
  building up to break it away);
- **re-stick**: the box is stuck after sliding in this phase (a rough patch, a slip's end);
- **slow sliding**: the box slides, but slower than the label's threshold.

A run of inhibited blocks takes the cause of its first block.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.labels import inhibited_blocks
from kinodyn.learn.baselines import RowsF1
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params
from kinodyn.report.markdown import markdown_table

CONTACT_ARRAYS = ("trial", "surface", "added_mass_g", "rows", "time_s", "p_y",
                  "p_y_frictionless", "stuck", "box_velocity", "contact_force", "static_limit",
                  "v_d", "phase", "ramp_end")
CAUSES = ("rest", "ramp end", "break-away", "re-stick", "slow sliding")
CAUSE_COLUMNS = ("cause", "inhibited blocks", "share of inhibited", "runs", "median run",
                 "90 % run", "single-block runs")
COLUMNS = ("surface", "added mass (g)", "trials", "blocks", "inhibited", "frictionless",
           "caused by contact")


def read_contact(path: Path) -> dict[str, np.ndarray]:
    """The simulate stage's contact table (:data:`CONTACT_ARRAYS`)."""
    arrays = read_npz(path, CONTACT_ARRAYS)
    return {name: np.asarray(arrays[name]) for name in CONTACT_ARRAYS}


def _inhibited(p_y: np.ndarray, block_size: int, threshold: float) -> np.ndarray:
    """``(n,)`` bool inhibited relative blocks of one trial's ``(R,)`` measured y (m)."""
    return inhibited_blocks(relative_blocks(p_y[:, None], block_size, (0,)), 0, threshold)


def block_counts(table: dict[str, np.ndarray], block_size: int,
                 threshold: float) -> pd.DataFrame:
    """One row per trial: trial, surface, added_mass_g, blocks, inhibited (with friction),
    frictionless (inhibited in the replay), caused (inhibited with friction only)."""
    rows = []
    for index, trial in enumerate(table["trial"].tolist()):
        n_rows = int(table["rows"][index])
        real = _inhibited(table["p_y"][index, :n_rows], block_size, threshold)
        free = _inhibited(table["p_y_frictionless"][index, :n_rows], block_size, threshold)
        rows.append({"trial": trial, "surface": str(table["surface"][index]),
                     "added_mass_g": int(table["added_mass_g"][index]), "blocks": real.size,
                     "inhibited": int(real.sum()), "frictionless": int(free.sum()),
                     "caused": int((real & ~free).sum())})
    return pd.DataFrame(rows)


def contact_shares(table: dict[str, np.ndarray], block_size: int, threshold: float,
                   surfaces: tuple[str, ...]) -> pd.DataFrame:
    """Per surface (in ``surfaces``' order) and added mass, then one ``all`` row: trials,
    blocks, the shares of blocks inhibited with friction and in the frictionless replay, and
    the share of the inhibited blocks caused by contact (:data:`COLUMNS`)."""
    counts = block_counts(table, block_size, threshold)
    groups = [(s, m, counts[(counts["surface"] == s) & (counts["added_mass_g"] == m)])
              for s in surfaces for m in sorted(set(counts["added_mass_g"]))]
    groups.append(("all", "all", counts))
    rows = []
    for surface, mass, group in groups:
        if group.empty:
            continue
        blocks, inhibited = int(group["blocks"].sum()), int(group["inhibited"].sum())
        rows.append(dict(zip(COLUMNS, (
            surface, mass, len(group), blocks, inhibited / blocks,
            int(group["frictionless"].sum()) / blocks,
            int(group["caused"].sum()) / inhibited if inhibited else float("nan")),
            strict=True)))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def label_rows(n_blocks: int, block_size: int) -> np.ndarray:
    """``(n_blocks,)`` the row each relative block's label reads: its last, ``(k + 2) M - 1``
    (relative block k is raw block k + 1)."""
    return (np.arange(n_blocks) + 2) * block_size - 1


def block_causes(table: dict[str, np.ndarray], index: int, block_size: int,
                 threshold: float) -> np.ndarray:
    """``(n,)`` str: the cause (:data:`CAUSES`, module docstring) of each inhibited relative
    block of trial ``index`` of the contact table, ``""`` where the block is not inhibited."""
    n_rows = int(table["rows"][index])
    inhibited = _inhibited(table["p_y"][index, :n_rows], block_size, threshold)
    stuck, phase = table["stuck"][index, :n_rows], table["phase"][index, :n_rows]
    slid = np.zeros(stuck.shape, dtype=bool)  # the box has slid since its phase began
    for number in np.unique(phase[phase >= 0]):
        rows = np.flatnonzero(phase == number)
        slid[rows] = np.cumsum(~stuck[rows]) > 0
    rows = label_rows(inhibited.size, block_size)
    causes = np.select(
        [phase[rows] < 0, table["ramp_end"][index][rows], stuck[rows] & ~slid[rows],
         stuck[rows]], list(CAUSES[:4]), CAUSES[4])
    return np.where(inhibited, causes, "")


def _cause_runs(causes: np.ndarray) -> list[tuple[str, int]]:
    """``(cause of its first block, length)`` of each run of inhibited blocks of one trial."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (causes != "").astype(np.int8), [0]])))
    return [(str(causes[a]), int(b - a)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def cause_table(table: dict[str, np.ndarray], block_size: int, threshold: float) -> pd.DataFrame:
    """Per cause (:data:`CAUSES`), then ``all``: its inhibited blocks over every trial, their
    share of the inhibited blocks, the runs it starts, their median and 90th-percentile length
    (blocks) and the share of them one block long (:data:`CAUSE_COLUMNS`)."""
    blocks: list[str] = []
    runs: list[tuple[str, int]] = []
    for index in range(len(table["trial"])):
        causes = block_causes(table, index, block_size, threshold)
        blocks.extend(causes[causes != ""].tolist())
        runs.extend(_cause_runs(causes))
    found = np.array(blocks)
    rows = []
    for cause in (*CAUSES, "all"):
        count = int(found.size if cause == "all" else (found == cause).sum())
        lengths = np.array([n for c, n in runs if cause in ("all", c)], dtype=np.int64)
        rows.append(dict(zip(CAUSE_COLUMNS, (
            cause, count, count / found.size if found.size else float("nan"), len(lengths),
            float(np.median(lengths)) if len(lengths) else float("nan"),
            float(np.percentile(lengths, 90)) if len(lengths) else float("nan"),
            float(np.mean(lengths == 1)) if len(lengths) else float("nan")), strict=True)))
    return pd.DataFrame(rows, columns=list(CAUSE_COLUMNS))


def contact_section(table: dict[str, np.ndarray], block_size: int, threshold: float,
                    surfaces: tuple[str, ...],
                    lateral: RowsF1 | None = None) -> list[str]:
    """The report's section: how the simulation is tuned, the shares of contact, the causes of
    the inhibited blocks, and (``lateral``: a classifier of the x and z rows alone and its chance
    level, :func:`kinodyn.report.baselines.lateral_f1`) what the lateral rows carry."""
    shares = contact_shares(table, block_size, threshold, surfaces)
    causes = cause_table(table, block_size, threshold)
    overall, every = shares.iloc[-1], causes.iloc[-1]
    lines = [
        "## Where the inhibited blocks come from (SIMULATED)\n",
        "The simulated robot is fitted on the authors' real one, so that `kinodyn calibrate "
        "--against pushing` measures on these files what it measures on the real cutting "
        "trials: the controller's Kp = 1.0 1/s, the command-to-motion delay and the motion "
        "under load, per axis the force sensor's noise (its size at rest and its 1/f-like "
        "spectrum in motion) and the position noise, and the rows' timing (they lie on a 3 ms "
        "clock, one to four ticks apart, at a rate that wanders within a trial). Each trial "
        "pushes the box in three phases with a rest of 0.5-1 s at each end and pauses of "
        "1.5-3 s between them, on a surface whose friction varies a little along the track "
        "and between repetitions and falls with speed (Stribeck). Replayed without friction, "
        f"the same trials are inhibited in {overall['frictionless']:.1%} of their blocks, "
        f"against {overall['inhibited']:.1%} with it; {overall['caused by contact']:.0%} of "
        "the inhibited blocks are inhibited only because of the contact.\n",
        f"Shares of the relative blocks (M = {block_size}, |Δp_y| <= {threshold} m at the "
        "block's last row), per surface and added mass:\n",
        markdown_table(shares, float_format="{:.3f}".format),
        "",
        "What only the simulator knows says why each inhibited block is inhibited, at the row "
        "its label reads: **rest** (no phase commands motion), **ramp end** (the command "
        "slowing to 0 at a phase's end), **break-away** (the box stuck since its phase began, "
        "the force still building up), **re-stick** (stuck again after sliding in the phase), "
        "**slow sliding** (sliding slower than the threshold). A run of inhibited blocks takes "
        f"its first block's cause; the {int(every['runs'])} runs last "
        f"{every['median run']:.0f} blocks at the median:\n",
        markdown_table(causes, float_format="{:.3g}".format),
        "",
    ]
    if lateral is not None:
        (train, test), gaps = lateral.rows, lateral.chance_gaps
        lines += [
            "What the lateral rows carry: boosted trees on the block summaries of Δp_x, Δp_z, "
            f"F_x and F_z alone reach a training F1 C=1 of {train:.2f} and a test F1 C=1 of "
            f"{test:.2f}, a gap of {lateral.gap:.2f}. With the labels permuted, so that no "
            f"feature says anything of them, the same trees open a gap of {gaps.mean():.2f} "
            f"({gaps.min():.2f}-{gaps.max():.2f} over {len(gaps)} permutations): the trees "
            "fitting whatever they are given. The gap beyond that chance level, "
            f"{lateral.beyond_chance:.2f}, is what these rows let the trees learn of the "
            "training trials that does not carry over to the test trials.\n", ""]
    return lines


def simulated_state(params: Params, path: Path) -> dict[str, np.ndarray] | None:
    """The simulator's hidden-state table at ``path`` (:func:`read_contact`) for a simulated
    dataset whose label reads p_y (the simulator's pushing axis); None otherwise."""
    if not params.dataset.simulated or params.label.feature != "p_y":
        return None
    return read_contact(path)


def report_section(params: Params, table: dict[str, np.ndarray] | None,
                   lateral: RowsF1 | None) -> list[str]:
    """:func:`contact_section` of the hidden-state table (nothing where it is None)."""
    if table is None:
        return []
    return contact_section(table, params.encode.block_size, params.label.threshold,
                           params.dataset.objects, lateral)
