"""Small Markdown builders for reports (GitHub-flavoured; no external table library)."""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable
from pathlib import PurePath
from typing import Any

import numpy as np
import pandas as pd


def _cell(value: Any, float_format: Callable[[float], str], na_rep: str) -> str:
    """One table cell: missing -> ``na_rep``, floats through ``float_format``, pipes escaped."""
    if isinstance(value, bool | np.bool_):
        text = str(bool(value))
    elif value is None or (isinstance(value, numbers.Real) and math.isnan(float(value))):
        text = na_rep
    elif isinstance(value, numbers.Integral):
        text = str(int(value))
    elif isinstance(value, numbers.Real):
        text = float_format(float(value))
    else:
        text = str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_table(
    frame: pd.DataFrame,
    float_format: Callable[[float], str] = "{:.2f}".format,
    na_rep: str = "n/a",
) -> str:
    """GitHub pipe table of ``frame``'s columns (the index is not written; reset it to show it).

    Integers are written as they are, floats through ``float_format`` (two decimals by default),
    NaN and None as ``na_rep``; ``|`` in a cell is escaped. Numeric columns (booleans excepted)
    are right-aligned. The table ends with a newline.
    """
    header = [_cell(str(column), float_format, na_rep) for column in frame.columns]
    rule = [
        "---:"
        if pd.api.types.is_numeric_dtype(dtype) and not pd.api.types.is_bool_dtype(dtype)
        else "---"
        for dtype in frame.dtypes
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(rule) + "|"]
    for row in frame.itertuples(index=False, name=None):
        lines.append("| " + " | ".join(_cell(v, float_format, na_rep) for v in row) + " |")
    return "\n".join(lines) + "\n"


def figure_link(relative_path: str | os.PathLike[str], alt: str) -> str:
    """Markdown image ``![alt](path)``, path with forward slashes (in ``<>`` if it has spaces).

    ``relative_path`` should be relative to the report's own folder so the link survives moving
    the repository.
    """
    target = PurePath(relative_path).as_posix()
    if " " in target:
        target = f"<{target}>"
    text = alt.replace("[", "\\[").replace("]", "\\]")
    return f"![{text}]({target})"
