"""Composing the pipeline's parameters: conf/ (Hydra) -> params.yaml, checked before writing.

``kinodyn config [--reset] [OVERRIDE ...]`` is the command line; ``kinodyn config --restore``
puts the workspace back after a failed ``dvc exp run``. Reading and checking
params.yaml in a stage is :mod:`kinodyn.pipeline.params`.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import yaml

from kinodyn.errors import ConfigError, KinodynError

OVERRIDES_KEY = "overrides"


def compose_params(conf_dir: str | Path = "conf", overrides: list[str] | None = None) -> dict:
    """The Hydra composition of ``conf_dir`` (what DVC writes to params.yaml on exp run).

    A Hydra error (an unknown choice, a malformed override, a key that does not exist) becomes
    one :class:`ConfigError` line; an unknown choice lists the valid ones.
    """
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException, MissingConfigException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(config_dir=str(Path(conf_dir).resolve()), version_base="1.3"):
            config = compose(config_name="config", overrides=overrides or [])
        return OmegaConf.to_container(config, resolve=True)  # type: ignore[return-value]
    except MissingConfigException as error:
        missing = error.missing_cfg_file or ""
        group, _, choice = missing.rpartition("/")
        options = ", ".join(error.options or [])
        raise ConfigError(f"{group}={choice}: unknown choice {choice!r} for {group} (choose "
                          f"from {options})" if group else str(error).splitlines()[0]) from None
    except (HydraException, OmegaConfBaseException) as error:
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        raise ConfigError(f"overrides {overrides}: {' '.join(lines[:2])}") from None


def override_key(override: str) -> str:
    """What an override sets: ``label.horizon`` of ``label.horizon=4``, ``experiment`` of
    ``+experiment=table1`` (a later override of the same key replaces an earlier one)."""
    return override.split("=", 1)[0].lstrip("+~")


def merge_overrides(earlier: list[str], later: list[str]) -> list[str]:
    """``earlier`` with each of ``later`` added; an override of a key already set replaces it
    in place (``dataset=smoke`` after ``dataset=cutting`` leaves ``dataset=smoke``)."""
    merged = list(earlier)
    for override in later:
        keys = [override_key(o) for o in merged]
        if override_key(override) in keys:
            merged[keys.index(override_key(override))] = override
        else:
            merged.append(override)
    return merged


def recorded_overrides(path: str | Path) -> list[str]:
    """The overrides ``params.yaml`` records (``[]`` if it is absent or records none)."""
    path = Path(path)
    if not path.is_file():
        return []
    recorded = (yaml.safe_load(path.read_text()) or {}).get(OVERRIDES_KEY)
    return [str(o) for o in recorded] if isinstance(recorded, list) else []


def composed_params(conf_dir: str | Path, overrides: list[str]) -> dict[str, Any]:
    """The composition with ``overrides``, recording them under ``overrides``, checked by
    :func:`~kinodyn.pipeline.params.read_params` (a violation is one :class:`ConfigError` line)."""
    from kinodyn.pipeline.params import validate_params

    params = compose_params(conf_dir, overrides)
    params[OVERRIDES_KEY] = list(overrides)
    validate_params(params)
    return params


def write_params(path: str | Path = "params.yaml", conf_dir: str | Path = "conf",
                 overrides: list[str] | None = None) -> dict[str, Any]:
    """Write the checked composition of ``conf_dir`` with ``overrides`` to ``path`` (atomically;
    nothing is written when it fails) and return it."""
    params = composed_params(conf_dir, list(overrides or []))
    save_params(path, params)
    return params


def save_params(path: str | Path, params: dict[str, Any]) -> None:
    """Write composed ``params`` to ``path`` as params.yaml has them (atomically)."""
    from kinodyn.pipeline.artifacts import write_text

    write_text(path, yaml.safe_dump(params, sort_keys=False))


def missing_raw_inputs(params: dict[str, Any], root: Path) -> list[str]:
    """The raw inputs of a dataset that is not simulated which are not under ``root``: its
    trial folder and descriptions file (a simulated dataset's are made by the simulate stage).
    """
    from kinodyn.pipeline.provenance import raw_inputs

    if params["dataset"].get("simulated"):
        return []
    return [name for name in raw_inputs(params) if not (root / name).exists()]


def dvc_executable() -> str:
    """The ``dvc`` of the running environment (beside ``sys.executable``), else PATH's."""
    import sys

    beside = Path(sys.executable).with_name("dvc")
    return str(beside) if beside.is_file() else "dvc"


def restore(params_path: Path) -> None:
    """Put ``params_path`` and ``dvc.lock`` beside it back as the last commit has them, then the
    pipeline's outputs as that ``dvc.lock`` records them (``dvc checkout --force``, from the DVC
    cache): the workspace as it was before a failed ``dvc exp run`` changed its params and
    removed the outputs of the stage that failed."""
    import subprocess

    root = params_path.parent
    tracked = [name for name in (params_path.name, "dvc.lock") if subprocess.run(
        ["git", "ls-files", "--error-unmatch", name], cwd=root, capture_output=True
    ).returncode == 0]
    if not tracked:
        raise ConfigError(f"{params_path}: not tracked by git, nothing to restore it from")
    done = subprocess.run(["git", "checkout", "HEAD", "--", *tracked], cwd=root,
                          capture_output=True, text=True)
    if done.returncode:
        raise ConfigError(f"git checkout HEAD -- {' '.join(tracked)}: {done.stderr.strip()}")
    done = subprocess.run([dvc_executable(), "checkout", "--force"], cwd=root,
                          capture_output=True, text=True)
    if done.returncode:
        last = (done.stdout + done.stderr).strip().splitlines()[-1:] or [""]
        raise ConfigError(f"dvc checkout: {last[0]}")


def main(argv: list[str] | None = None) -> int:
    """``kinodyn config [--reset] [OVERRIDE ...]`` or ``kinodyn config --restore``: exit 0
    written, 2 refused (params.yaml left as it was)."""
    from kinodyn.data.rawformat import GET_DATA_HINT
    from kinodyn.failures import ArgumentParser
    from kinodyn.pipeline.provenance import params_digest
    from kinodyn.pipeline.stage import setup_logging

    parser = ArgumentParser(
        prog="kinodyn config",
        description="Compose conf/ with Hydra overrides, check it and write params.yaml. The "
                    "overrides are added to the ones params.yaml records (an override of the "
                    "same key replaces the earlier one); --reset starts from the defaults. A "
                    "dataset of real recordings is selected only when its raw data is there.",
        epilog="examples: dataset=cutting | encode.colormap=viridis label.horizon=4 | "
               "+experiment=table1 | --reset | --restore")
    parser.add_argument("overrides", nargs="*", metavar="OVERRIDE",
                        help="a Hydra override, e.g. dataset=cutting or train.seeds=[0]")
    parser.add_argument("--reset", action="store_true",
                        help="forget the overrides params.yaml records")
    parser.add_argument("--restore", action="store_true",
                        help="after a failed dvc exp run: params.yaml and dvc.lock as the last "
                             "commit has them, and the outputs as dvc.lock records them")
    parser.add_argument("--without-data", action="store_true",
                        help="write params.yaml even if the dataset's raw data is not there")
    parser.add_argument("--params", type=Path, default=Path("params.yaml"),
                        help="the file to write (default params.yaml)")
    parser.add_argument("--conf", type=Path, default=Path("conf"),
                        help="the Hydra config folder (default conf)")
    args = parser.parse_args(argv)
    setup_logging()
    log = logging.getLogger("kinodyn.config")
    if args.restore:
        if args.overrides or args.reset:
            parser.error("--restore takes no overrides and no --reset")
        restore(args.params)
        log.info("%s and dvc.lock restored from the last commit, the outputs from the DVC "
                 "cache", args.params)
        return 0
    earlier = [] if args.reset else recorded_overrides(args.params)
    overrides = merge_overrides(earlier, args.overrides)
    try:
        params = composed_params(args.conf, overrides)
        missing = [] if args.without_data else missing_raw_inputs(params, args.params.parent)
        if missing:
            raise ConfigError(f"dataset {params['dataset']['name']}: {', '.join(missing)} not "
                              f"there: {GET_DATA_HINT} (or pass --without-data)")
        save_params(args.params, params)
    except KinodynError as error:
        log.error("%s (%s left as it was)", error, args.params)
        return 2
    log.info("%s: overrides [%s], params SHA-256 %s", args.params, " ".join(overrides),
             params_digest(params))
    return 0
