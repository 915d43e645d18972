"""Reading the pipeline's parameters (params.yaml, composed from conf/ by :mod:`kinodyn.config`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from kinodyn.errors import ConfigError
from kinodyn.pipeline.schema import validate_params


def load_params(path: str | Path = "params.yaml", validate: bool = True) -> dict[str, Any]:
    """Parse params.yaml with the safe loader and check it (:mod:`kinodyn.pipeline.schema`)."""
    with open(path, encoding="utf-8") as handle:
        params = yaml.safe_load(handle)
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    if validate:
        validate_params(params)
    return params
