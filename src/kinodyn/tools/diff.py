"""What changed between two revisions: params, metrics (with deltas) and figures.

``kinodyn diff [A] [B] [--out reports/diff.md]`` writes a Markdown report built on
``dvc params diff``, ``dvc metrics diff`` and ``dvc plots diff`` (A defaults to ``HEAD``, B to
the workspace) and exits 1 when a metric moved by more than ``diff.tolerance`` (params), or
by more than ``diff.numerics_tolerance`` for the seed-mean F1 of a report whose two runs
computed with other numerics (``provenance.json``'s ``numerics``, :mod:`kinodyn.numerics.record`;
the report names them, and its other metrics are shown, not checked).
"""

from __future__ import annotations

import json
import logging
import re
import shutil
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from kinodyn.errors import ConfigError
from kinodyn.failures import ArgumentParser
from kinodyn.numerics.record import ACROSS_NUMERICS, numerics_differences, numerics_of_provenance
from kinodyn.pipeline.artifacts import write_text
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import setup_logging

logger = logging.getLogger("kinodyn.diff")


def dvc_json(*args: str, cwd: Path) -> dict[str, Any]:
    result = subprocess.run(["dvc", *args, "--json"], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"dvc {' '.join(args)} failed: {result.stderr.strip()}")
    return json.loads(result.stdout or "{}")


def metric_rows(metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """Flatten ``dvc metrics diff --json`` into rows: path, metric, old, new, delta."""
    rows = []
    for path, entries in sorted(metrics.items()):
        for name, change in sorted(entries.items()):
            rows.append({"path": path, "metric": name, "old": change.get("old"),
                         "new": change.get("new"), "delta": change.get("diff")})
    return rows


def _numeric(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def beyond_tolerance(rows: list[dict[str, Any]], tolerance: float) -> list[dict[str, Any]]:
    """Numeric metrics that moved by more than ``tolerance``, or appeared or vanished.

    Text entries (the provenance hashes) are shown in the report but never fail it.
    """
    moved = []
    for row in rows:
        old, new, delta = row["old"], row["new"], row["delta"]
        if _numeric(delta):
            if abs(delta) > tolerance:
                moved.append(row)
        elif (old is None and _numeric(new)) or (new is None and _numeric(old)):
            moved.append(row)
    return moved


def numerics_tolerance(params: Mapping[str, Any]) -> float:
    """``diff.numerics_tolerance`` of ``params``, a number >= 0 (else one ConfigError line)."""
    value = (params.get("diff") or {}).get("numerics_tolerance")
    if not isinstance(value, int | float) or isinstance(value, bool) or not value >= 0:
        raise ConfigError(f"diff.numerics_tolerance must be a number >= 0, got {value!r}")
    return float(value)


def numerics_changes(metrics_path: str, a_rev: str, b_rev: str | None,
                     cwd: Path) -> list[str]:
    """Which numerics differ between the runs of ``metrics_path``'s report at the two revisions
    (``None``: the workspace); empty when they match or either side has no such report."""
    provenance = str(Path(metrics_path).with_name("provenance.json"))
    old = git_file(a_rev, provenance, cwd)
    new = ((cwd / provenance).read_bytes() if (cwd / provenance).is_file() else None) \
        if b_rev is None else git_file(b_rev, provenance, cwd)
    if old is None or new is None:
        return []
    return numerics_differences(numerics_of_provenance(old), numerics_of_provenance(new))


def metrics_targets(a_rev: str, b_rev: str | None, cwd: Path) -> list[str]:
    """Every ``reports/*/metrics.json`` of either revision (``None``: the workspace), sorted,
    so that a metrics file present on one side only is diffed too (its metrics appear or
    vanish)."""
    def listing(revision: str | None) -> set[str]:
        if revision is None:
            return {p.relative_to(cwd).as_posix() for p in cwd.glob("reports/*/metrics.json")}
        result = subprocess.run(["git", "ls-tree", "-r", "--name-only", revision, "reports"],
                                cwd=cwd, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"git ls-tree {revision} failed: {result.stderr.strip()}")
        return {line for line in result.stdout.splitlines()
                if re.fullmatch(r"reports/[^/]+/metrics\.json", line)}

    return sorted(listing(a_rev) | listing(b_rev))


def git_file(revision: str, path: str, cwd: Path) -> bytes | None:
    result = subprocess.run(["git", "show", f"{revision}:{path}"], cwd=cwd, capture_output=True)
    return result.stdout if result.returncode == 0 else None


def changed_figures(a_rev: str, b_rev: str | None, cwd: Path) -> list[tuple[str, bytes | None,
                                                                       bytes | None]]:
    """PNG files under reports/ whose bytes differ between the two revisions."""
    def listing(revision: str | None) -> set[str]:
        if revision is None:
            return {p.relative_to(cwd).as_posix() for p in (cwd / "reports").rglob("*.png")}
        out = subprocess.run(["git", "ls-tree", "-r", "--name-only", revision, "reports"],
                             cwd=cwd, capture_output=True, text=True).stdout
        return {line for line in out.splitlines() if line.endswith(".png")}

    changed = []
    for path in sorted(listing(a_rev) | listing(b_rev)):
        old = git_file(a_rev, path, cwd)
        new = (cwd / path).read_bytes() if b_rev is None and (cwd / path).is_file() else (
            git_file(b_rev, path, cwd) if b_rev else None)
        if old != new:
            changed.append((path, old, new))
    return changed


def plots_diff(revs: list[str], out: Path, cwd: Path) -> bool:
    """``dvc plots diff`` of the training curves into ``out``; whether it wrote its page."""
    plots = subprocess.run(["dvc", "plots", "diff", *revs, "-o", str(out)],
                           cwd=cwd, capture_output=True, text=True)
    return plots.returncode == 0 and (out / "index.html").exists()


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "—" if value is None else str(value).replace("|", "\\|")


def diff_report(a_rev: str, b_rev: str | None, out: Path, tolerance: float,
                cwd: Path, loose_tolerance: float | None = None) -> list[dict[str, Any]]:
    """Write the Markdown diff report to ``out``; return the metrics beyond tolerance
    (``loose_tolerance`` for a report whose runs' numerics differ; None: ``tolerance``)."""
    revs = [a_rev] + ([b_rev] if b_rev else [])
    b_name = b_rev or "workspace"
    params = dvc_json("params", "diff", *revs, cwd=cwd)
    # every dataset's metrics, whichever dataset params.yaml selects on either side
    targets = metrics_targets(a_rev, b_rev, cwd)
    rows = metric_rows(dvc_json("metrics", "diff", *revs, "--targets", *targets, cwd=cwd))
    changes = {path: numerics_changes(path, a_rev, b_rev, cwd) for path in targets}
    loose = {path for path, change in changes.items() if change}
    looser = tolerance if loose_tolerance is None else loose_tolerance
    strict = beyond_tolerance([r for r in rows if r["path"] not in loose], tolerance)
    relaxed = beyond_tolerance(
        [r for r in rows if r["path"] in loose and ACROSS_NUMERICS.fullmatch(r["metric"])],
        looser)
    moved = [row for row in rows if row in strict or row in relaxed]
    figures_dir = out.parent / f"{out.stem}_figures"
    if figures_dir.exists():
        shutil.rmtree(figures_dir)
    lines = [f"# Changes from `{a_rev}` to `{b_name}`\n"]
    lines.append("## Params\n")
    param_rows = [(path, name, change.get("old"), change.get("new"))
                  for path, entries in sorted(params.items())
                  for name, change in sorted(entries.items())]
    if param_rows:
        lines += ["| file | param | old | new |", "|---|---|---|---|"]
        lines += [f"| {p} | `{n}` | {_cell(o)} | {_cell(v)} |" for p, n, o, v in param_rows]
    else:
        lines.append("No param changed.")
    lines.append(f"\n## Metrics (tolerance {tolerance:g})\n")
    for path in sorted(loose):
        lines.append(f"`{path}`: the two runs' numerics differ ({'; '.join(changes[path][:3])}"
                     f"), so only its seed-mean F1 is checked, within {looser:g}.\n")
    if rows:
        lines += ["| file | metric | old | new | delta | beyond tolerance |",
                  "|---|---|---:|---:|---:|---|"]
        for row in rows:
            flag = "**yes**" if row in moved else ""
            lines.append(f"| {row['path']} | `{row['metric']}` | {_cell(row['old'])} | "
                         f"{_cell(row['new'])} | {_cell(row['delta'])} | {flag} |")
    else:
        lines.append("No metric changed.")
    lines.append("\n## Figures\n")
    figures = changed_figures(a_rev, b_rev, cwd)
    if figures:
        lines += [f"| figure | {a_rev} | {b_name} |", "|---|---|---|"]
        for path, old, new in figures:
            cells = []
            for tag, content in ((a_rev, old), (b_name, new)):
                if content is None:
                    cells.append("(absent)")
                    continue
                target = figures_dir / f"{path.replace('/', '__')[:-4]}__{tag}.png"
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(content)
                cells.append(f"![{tag}]({target.relative_to(out.parent).as_posix()})")
            lines.append(f"| `{path}` | {cells[0]} | {cells[1]} |")
    else:
        lines.append("No figure changed.")
    if plots_diff(revs, figures_dir / "plots", cwd):
        lines.append(f"\nTraining curves, both revisions: `dvc plots diff` wrote "
                     f"[{(figures_dir / 'plots' / 'index.html').relative_to(out.parent)}]"
                     f"({(figures_dir / 'plots' / 'index.html').relative_to(out.parent)}).")
    write_text(out, "\n".join(lines) + "\n")
    return moved


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn diff", description=__doc__)
    parser.add_argument("a_rev", nargs="?", default="HEAD")
    parser.add_argument("b_rev", nargs="?", default=None, help="default: the workspace")
    parser.add_argument("--out", type=Path, default=Path("reports/diff.md"))
    args = parser.parse_args(argv)
    setup_logging()
    params = load_params()
    tolerance = float(params["diff"]["tolerance"])
    moved = diff_report(args.a_rev, args.b_rev, args.out, tolerance, Path.cwd(),
                        numerics_tolerance(params))
    sys.stdout.write(args.out.read_text())
    if moved:
        logger.error("%d metric(s) moved by more than %g: %s", len(moved), tolerance,
                     ", ".join(f"{r['metric']} ({_cell(r['delta'])})" for r in moved[:10]))
        return 1
    return 0

