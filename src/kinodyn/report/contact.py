"""How much of the simulated pushing data's inhibition the contact causes: each trial against a
frictionless replay of itself (same trajectory, coupling and noise; stage simulate writes both,
:func:`kinodyn.data.simulated_files.contact_table`).

A block is inhibited as the labels have it (:func:`kinodyn.data.labels.inhibited_blocks` on the
relative y displacement, :func:`kinodyn.data.blocks.relative_blocks`); it is *caused by contact*
when it is inhibited in the trial and not in its frictionless replay. Per surface and added
mass, the share caused by contact is ``caused / inhibited`` (n/a where nothing is inhibited).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.labels import inhibited_blocks
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params
from kinodyn.report.markdown import markdown_table

CONTACT_ARRAYS = ("trial", "surface", "added_mass_g", "p_y", "p_y_frictionless")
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
        real = _inhibited(table["p_y"][index], block_size, threshold)
        free = _inhibited(table["p_y_frictionless"][index], block_size, threshold)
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


def contact_section(table: dict[str, np.ndarray], block_size: int, threshold: float,
                    surfaces: tuple[str, ...]) -> list[str]:
    """The report's section: what changed in the simulation and why, and the shares table."""
    shares = contact_shares(table, block_size, threshold, surfaces)
    overall = shares.iloc[-1]
    return [
        "## Where the inhibited blocks come from (SIMULATED)\n",
        "The simulated pushing trials are tuned to the authors' real robot: the controller's "
        "Kp = 1.0 1/s and its 62 ms command-to-velocity delay are fitted on the real cutting "
        "trials (`kinodyn calibrate`), the force sensor has the real trials' "
        "bias and low-pass noise, the timestamps their jitter. The trajectory's phases and "
        "pauses are drawn per trial and its rests are short, and the friction varies along "
        "the track, between repetitions and with speed (Stribeck). So the labels come from "
        "the contact -- the box sticking until the controller's compliance builds the force "
        "to break it away -- and not from the commanded trajectory: replayed without "
        "friction, the same trials are "
        f"inhibited in {overall['frictionless']:.1%} of their blocks, against "
        f"{overall['inhibited']:.1%} with it, and {overall['caused by contact']:.0%} of the "
        "inhibited blocks are inhibited only because of the contact. Heavier boxes on "
        "rougher surfaces stall longest; the lightest box rarely stalls, because the "
        "controller's feed-forward force already exceeds its friction.\n",
        f"Shares of the relative blocks (M = {block_size}, |Δp_y| <= {threshold} m at the "
        "block's last row), per surface and added mass:\n",
        markdown_table(shares, float_format="{:.3f}".format),
        "",
    ]


def report_section(params: Params, path: Path) -> list[str]:
    """:func:`contact_section` of the contact table at ``path`` for a simulated dataset whose
    label reads p_y (the simulator's pushing axis); nothing otherwise."""
    if not params.dataset.simulated or params.label.feature != "p_y":
        return []
    return contact_section(read_contact(path), params.encode.block_size,
                           params.label.threshold, params.dataset.objects)
