"""The rules a parameter value must follow, each with its one message.

:mod:`kinodyn.pipeline.params` puts one beside each field of the typed params; the library
applies the same rules to the arguments of a direct call (:func:`colormap`,
:func:`check_block_size`), so a notebook gets the message a stage gets. A rule is
``(key, value) -> the value as the field holds it``, or a ConfigError naming ``key``.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Callable
from numbers import Integral
from typing import Any

import matplotlib

import kinodyn.names.colormaps  # noqa: F401  (registers the project's colormaps, e.g. seismic_offset)
from kinodyn.errors import ConfigError
from kinodyn.names.architectures import ARCHITECTURES

#: A field's rule: ``(key, value) -> the value as the field holds it``; ConfigError otherwise.
Rule = Callable[[str, Any], Any]
_DATASET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
#: The smallest block (M columns) every registered network accepts (7: EventNetC's (1,5) and
#: (1,3) kernels remove 6 columns).
MIN_BLOCK_SIZE = max(spec.min_block_size for spec in ARCHITECTURES.values())


def integer_at_least(key: str, value: Any, minimum: int, why: str = "") -> int:
    """``value`` when it is an integer (not a bool) >= ``minimum``; else a ConfigError naming
    ``key`` (``why`` says what needs the minimum)."""
    if not isinstance(value, Integral) or isinstance(value, bool) or value < minimum:
        raise ConfigError(f"{key} must be an integer >= {minimum}{why}, got {value!r}")
    return int(value)


def colormap(name: Any, key: str = "encode.colormap") -> matplotlib.colors.Colormap:
    """The registered matplotlib colormap called ``name`` (matplotlib's own and the project's,
    :mod:`kinodyn.names.colormaps`); else a ConfigError naming ``key``."""
    if not isinstance(name, str) or name not in matplotlib.colormaps:
        raise ConfigError(f"{key}: unknown colormap {name!r} (any name of "
                          "matplotlib.colormaps, e.g. seismic, viridis, coolwarm)")
    return matplotlib.colormaps[name]


def check_block_size(value: Any, key: str = "encode.block_size") -> int:
    """M when it is an int >= :data:`MIN_BLOCK_SIZE`; else a ConfigError naming ``key``."""
    return integer_at_least(key, value, MIN_BLOCK_SIZE,
                            " (the CNN's kernels (1,5) and (1,3) need it)")


def integer(minimum: int) -> Rule:
    return lambda key, value: integer_at_least(key, value, minimum)


def number(test: Callable[[float], bool], rule: str) -> Rule:
    """A number (not a bool) for which ``test`` holds, as a float; ``rule`` says which."""
    def check(key: str, value: Any) -> float:
        if not isinstance(value, int | float) or isinstance(value, bool) or not test(value):
            raise ConfigError(f"{key} must be {rule}, got {value!r}")
        return float(value)
    return check


def per_axis(test: Callable[[float], bool], rule: str) -> Rule:
    """Three numbers (x, y, z), each one for which ``test`` holds, as a tuple of floats."""
    def check(key: str, value: Any) -> tuple[float, float, float]:
        if not isinstance(value, list) or len(value) != 3 or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and test(v)
                for v in value):
            raise ConfigError(f"{key} must be a list of three numbers (x, y, z), each {rule}, "
                              f"got {value!r}")
        return (float(value[0]), float(value[1]), float(value[2]))
    return check


def low_high(test: Callable[[float], bool], rule: str) -> Rule:
    """Two numbers ``[low, high]``, ``low <= high``, each one for which ``test`` holds, as a
    tuple of floats (the range of a uniform draw)."""
    def check(key: str, value: Any) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2 or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and test(v)
                for v in value) or value[0] > value[1]:
            raise ConfigError(f"{key} must be a list of two numbers [low, high], low <= high, "
                              f"each {rule}, got {value!r}")
        return (float(value[0]), float(value[1]))
    return check


def one_of(allowed: tuple[str, ...]) -> Rule:
    def check(key: str, value: Any) -> str:
        if value not in allowed:
            raise ConfigError(f"{key} must be one of {', '.join(allowed)}, got {value!r}")
        return value
    return check


def names_from(allowed: tuple[str, ...], distinct: bool = False) -> Rule:
    """A list of names from ``allowed`` as a tuple; ``distinct``: also non-empty, no repeat."""
    def check(key: str, value: Any) -> tuple[str, ...]:
        if not isinstance(value, list) or any(item not in allowed for item in value):
            raise ConfigError(f"{key} must be a list of names from {', '.join(allowed)}, "
                              f"got {value!r}")
        if distinct and (not value or len(set(value)) != len(value)):
            raise ConfigError(f"{key} must be a non-empty list of distinct names from "
                              f"{', '.join(allowed)}, got {value!r}")
        return tuple(value)
    return check


def as_is(key: str, value: Any) -> Any:
    return value


def text(key: str, value: Any) -> str:
    return str(value)


def strings(key: str, value: Any) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ConfigError(f"{key} must be a list, got {value!r}")
    return tuple(value)


def colormap_name(key: str, value: Any) -> str:
    colormap(value, key)
    return value


def seeds(key: str, value: Any) -> tuple[int, ...]:
    if not isinstance(value, list) or not value or not all(
            isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value):
        raise ConfigError(f"{key} must be a non-empty list of integers >= 0, got {value!r}")
    return tuple(value)


def dataset_name(key: str, value: Any) -> str:
    if not isinstance(value, str) or not _DATASET_NAME.fullmatch(value):
        raise ConfigError(f"{key} must be a letter or digit followed by letters, digits, _ or - "
                          f"(it names reports/<name>/), got {value!r}")
    return value


def objects(key: str, value: Any) -> tuple[str, ...]:
    """The object names in Unicode NFC form, as the descriptions' are compared
    (:func:`kinodyn.data.descriptions.object_name`): two spellings of one name are not
    distinct."""
    if not isinstance(value, list) or not all(isinstance(o, str) and o for o in value) or len(
            {unicodedata.normalize("NFC", o) for o in value}) != len(value):
        raise ConfigError(f"{key} must be a list of distinct names ([] for a dataset without "
                          f"leave-one-object-out folds), got {value!r}")
    return tuple(unicodedata.normalize("NFC", o) for o in value)


def object_fold(key: str, value: Any) -> Any:
    """``dataset.unknown_object_fold``: an object name in NFC form, as :func:`objects` keeps
    them (its membership is checked with the dataset); anything else as it is."""
    return unicodedata.normalize("NFC", value) if isinstance(value, str) else value


def optional(rule: Rule) -> Rule:
    """``rule``, or None where the value is null."""
    return lambda key, value: None if value is None else rule(key, value)
