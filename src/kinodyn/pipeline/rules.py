"""The rules a parameter value must follow, each with its one message.

:mod:`kinodyn.pipeline.schema` applies them to the composed params before a stage computes
anything; the library applies the same rules (and so says the same thing) to the arguments of
a direct call, e.g. from a notebook.
"""

from __future__ import annotations

from numbers import Integral
from typing import Any

import matplotlib

import kinodyn.names.colormaps  # noqa: F401  (registers the project's colormaps, e.g. seismic_offset)
from kinodyn.errors import ConfigError
from kinodyn.names.architectures import ARCHITECTURES


def integer_at_least(key: str, value: Any, minimum: int, why: str = "") -> int:
    """``value`` when it is an integer (not a bool) >= ``minimum``; else a ConfigError naming
    ``key`` (``why`` says what needs the minimum)."""
    if not isinstance(value, Integral) or isinstance(value, bool) or value < minimum:
        raise ConfigError(f"{key} must be an integer >= {minimum}{why}, got {value!r}")
    return value


def colormap(name: Any, key: str = "encode.colormap") -> matplotlib.colors.Colormap:
    """The registered matplotlib colormap called ``name`` (matplotlib's own and the project's,
    :mod:`kinodyn.names.colormaps`); else a ConfigError naming ``key``."""
    if not isinstance(name, str) or name not in matplotlib.colormaps:
        raise ConfigError(f"{key}: unknown colormap {name!r} (any name of "
                          "matplotlib.colormaps, e.g. seismic, viridis, coolwarm)")
    return matplotlib.colormaps[name]


#: The smallest block (M columns) every registered network accepts (7: EventNetC's (1,5) and
#: (1,3) kernels remove 6 columns).
MIN_BLOCK_SIZE = max(spec.min_block_size for spec in ARCHITECTURES.values())


def check_block_size(value: Any, key: str = "encode.block_size") -> int:
    """M when it is an int >= :data:`MIN_BLOCK_SIZE`; else a ConfigError naming ``key``."""
    return integer_at_least(key, value, MIN_BLOCK_SIZE,
                            " (the CNN's kernels (1,5) and (1,3) need it)")
