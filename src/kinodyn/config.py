"""Reading and checking the pipeline's parameters (params.yaml, composed from conf/)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from kinodyn.errors import ConfigError, KinodynError

MIN_BLOCK_SIZE = 7  # the CNN's kernels (1,5) and (1,3) need M >= 7


def load_params(path: str | Path = "params.yaml", validate: bool = True) -> dict[str, Any]:
    """Parse params.yaml with the safe loader and check it (:mod:`kinodyn.schema`)."""
    with open(path, encoding="utf-8") as handle:
        params = yaml.safe_load(handle)
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    if validate:
        from kinodyn.schema import validate_params

        validate_params(params)
    return params


def split_horizon(split: str, label: dict[str, Any]) -> int:
    """H of a split: ``label.horizon`` for the random split, else ``label.heldout_horizon``."""
    return int(label["horizon"] if split == "random" else label["heldout_horizon"])


def check_label_params(label: dict[str, Any]) -> None:
    for key in ("horizon", "heldout_horizon"):
        value = label[key]
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ConfigError(f"label.{key} must be an integer >= 1, got {value!r}")
    if not float(label["threshold"]) >= 0:
        raise ConfigError(f"label.threshold must be >= 0, got {label['threshold']!r}")


def check_block_size(block_size: Any) -> int:
    if not isinstance(block_size, int) or isinstance(block_size, bool) or (
            block_size < MIN_BLOCK_SIZE):
        raise ConfigError(f"encode.block_size must be an integer >= {MIN_BLOCK_SIZE} (the CNN's "
                          f"kernels (1,5) and (1,3) need it), got {block_size!r}")
    return block_size


def setup_logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")


def run_stage(main: Callable[[], None]) -> None:
    """Run a stage's ``main``; a :class:`KinodynError` becomes one error line and exit code 1."""
    setup_logging()
    try:
        main()
    except KinodynError as error:
        logging.getLogger("kinodyn").error("%s", error)
        raise SystemExit(1) from None


def compose_params(conf_dir: str | Path = "conf", overrides: list[str] | None = None) -> dict:
    """The Hydra composition of ``conf_dir`` (what DVC writes to params.yaml on exp run)."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=str(Path(conf_dir).resolve()), version_base="1.3"):
        config = compose(config_name="config", overrides=overrides or [])
    return OmegaConf.to_container(config, resolve=True)  # type: ignore[return-value]


def write_params(path: str | Path = "params.yaml", conf_dir: str | Path = "conf",
                 overrides: list[str] | None = None) -> None:
    """Write the composition of ``conf_dir`` (with Hydra ``overrides``) to ``path``.

    ``python -m kinodyn.config [OVERRIDE ...]`` runs it: after editing conf/, or to switch a
    plain ``dvc repro`` to another composition (e.g. ``dataset=cutting``).
    """
    text = yaml.safe_dump(compose_params(conf_dir, overrides), sort_keys=False)
    Path(path).write_text(text)


if __name__ == "__main__":
    import sys

    write_params(overrides=sys.argv[1:])
