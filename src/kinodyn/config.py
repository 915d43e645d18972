"""Composing the pipeline's parameters: conf/ (Hydra) -> params.yaml.

Reading and checking them is :mod:`kinodyn.pipeline.params` and :mod:`kinodyn.pipeline.schema`.
"""

from __future__ import annotations

from pathlib import Path

import yaml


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
