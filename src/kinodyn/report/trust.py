"""The trust study's report sections (:mod:`kinodyn.explain.study`'s numbers): sanity checks,
second opinion, deletion test and the model reduction study."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from kinodyn.evaluation import f1_per_class, feature_utilisation
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.report.markdown import markdown_table
from kinodyn.report.metrics import main_features_table
from kinodyn.report.runs import RunResult
from kinodyn.report.trust_seeds import method_key, stated


def trust_sections(trust: dict[str, Any], numbers: dict[str, Any],
                   model_runs: dict[str, list[RunResult]], figures: Path,
                   layout: FeatureLayout) -> list[str]:
    """Report sections of the trust study: sanity checks, second opinion, deletion, reduction;
    ``numbers`` its seed statistics (``trust`` of metrics.json,
    :func:`kinodyn.report.trust_seeds.trust_metrics`)."""
    lines = ["\n## Can the explanations be trusted?\n",
             "Each analysed model at every seed it was trained with: a number is the mean over "
             "the seeds, with the per-seed values or the 95% interval over test trials and "
             "seeds (as Table I's) beside it.\n"]
    for key, studies in trust["models"].items():
        lines += _trust_model_section(key, studies, numbers[key], trust["settings"], layout)
    reduction = trust.get("reduction") or {}
    if reduction.get("networks"):
        lines += _reduction_section(reduction, model_runs, layout)
    return lines


def _seeds(values: list[Any], digits: int = 2) -> str:
    """Per-seed values as the report lists them, e.g. ``0.09, 0.12, 0.10``."""
    return ", ".join("n/a" if v is None else f"{v:.{digits}f}" for v in values)


def _passes(flags: list[bool]) -> str:
    """``passes at every seed (3)``, or how many of the seeds it passes at, in bold."""
    if all(flags):
        return f"passes at every seed ({len(flags)})"
    return f"**passes at {sum(flags)} of {len(flags)} seeds**"


def _trust_model_section(key: str, studies: list[dict[str, Any]], numbers: dict[str, Any],
                         settings: dict[str, Any], layout: FeatureLayout) -> list[str]:
    """One analysed model over its seeds: sanity checks, second opinion, deletion test."""
    symbols = layout.symbol_of
    limit = settings["max_rank_correlation"]
    counts = sorted(set(numbers["n_explained"]))
    explained = (f"{counts[0]} test samples each" if len(counts) == 1 else
                 f"{', '.join(map(str, numbers['n_explained']))} test samples")
    lines = [f"\n### {model_title(key)} (runs {', '.join(f'`{r}`' for r in numbers['runs'])}; "
             f"{explained})\n"]
    lines.append("**Sanity checks** (Adebayo et al. 2018). Cascading randomisation "
                 "re-initialises the layers from the top down; an explanation that does not "
                 f"move (rank correlation of the row scores with the original >= {limit}) "
                 "fails. `judged_spearman` counts a map emptied by the randomisation as "
                 "correlation 0. Seed means, and at how many seeds each step passes:\n")
    cascade = pd.concat([pd.DataFrame(s["cascading_randomisation"]) for s in studies])
    columns = ["judged_spearman", "top_feature_agreement", "share_distance",
               "prediction_agreement"]
    table = cascade.groupby("randomised", sort=False)[columns].mean().reset_index()
    passing = cascade.groupby("randomised", sort=False)["passes"].sum().to_numpy()
    table["passes"] = [f"{int(n)} of {len(studies)}" for n in passing]
    lines.append(markdown_table(table))
    label = [s["label_randomisation"] for s in studies]
    lines.append(f"\nThe cascading check {_passes(numbers['cascade_passes'])}. Label "
                 "randomisation (a copy retrained on permuted labels for "
                 f"{settings['label_randomisation_epochs']} epochs, train accuracy "
                 f"{_seeds([r['permuted_label_train_accuracy'] for r in label])} against "
                 f"{_seeds([r['true_label_train_accuracy'] for r in label])} on true labels, "
                 "per seed): rank correlation "
                 f"{_seeds([r['judged_spearman'] for r in label])}, top-feature agreement "
                 f"{_seeds([r['top_feature_agreement'] for r in label])}; the check "
                 f"{_passes(numbers['label_randomisation_passes'])}.\n")
    lines.append("**Second opinion.** Integrated Gradients (captum, baseline: the mean "
                 "training image, positive attributions summed per row) and row occlusion "
                 "(captum FeatureAblation, each row replaced by its mean training value; the "
                 "drop of the target logit) against Grad-CAM's row maxima; how often two "
                 "methods name the same top row, and their mean rank correlation:\n")
    rows = []
    for i, row in enumerate(studies[0]["method_agreement"]):
        name = method_key(row["methods"])
        agreement = numbers[f"{name}_top_feature_agreement"]
        spearman = numbers[f"{name}_spearman"]["mean"]
        rows.append({"methods": row["methods"],
                     "top_feature_agreement": stated(agreement, 2),
                     "mean_spearman": np.nan if spearman is None else spearman,
                     "n_undefined": str(int(sum(s["method_agreement"][i]["n_undefined"]
                                                for s in studies)))})
    lines.append(markdown_table(pd.DataFrame(rows)))
    shares = pd.DataFrame({name: pd.DataFrame([s["top_feature_shares"][name] for s in studies])
                           .mean() for name in studies[0]["top_feature_shares"]}).T
    shares = shares[list(layout.block_names)]
    favourite = {name: symbols[str(values.idxmax())] for name, values in shares.iterrows()}
    shares.columns = [symbols[c] for c in shares.columns]
    shares = (shares * 100).round(0).reset_index(names="top row (%)")
    lines.append("\nShare of samples whose top row is each feature, per method (seed means):\n")
    lines.append(markdown_table(shares, float_format="{:.0f}".format))
    lines.append("\nMost frequent top row: " + "; ".join(
        f"{name} {feature}" for name, feature in favourite.items()) + ".\n")
    lines.append("\n**Faithfulness** (deletion test): the mean drop of the predicted "
                 "class's probability when each sample's top-ranked row is replaced by its "
                 "neutral value, against a uniformly random row.\n")
    deletion = []
    for row in studies[0]["deletion"]:
        name = method_key(row["method"])
        deletion.append({"method": row["method"],
                         "top_row_drop": stated(numbers[f"deletion_{name}_top_drop"]),
                         "random_row_drop": stated(
                             numbers[f"deletion_{name}_random_drop"])})
    lines.append(markdown_table(pd.DataFrame(deletion)))
    return lines


def _reduction_section(reduction: dict[str, Any], model_runs: dict[str, list[RunResult]],
                       layout: FeatureLayout) -> list[str]:
    """The reduced networks beside their reference."""
    lines: list[str] = []
    reference = reduction["reference"]
    lines.append("\n### Model reduction (the authors' README)\n")
    ref_runs = model_runs.get(reference, [])
    # the trust stage trains them as the reference's first seed
    seed = ref_runs[0].spec.seed if ref_runs else "of its first run"
    lines.append(f"Each reduced network is trained exactly as {model_title(reference)} "
                 f"(same split, validation trials, learning rate, epochs, seed {seed}): "
                 "ReducedNet1 has half the channels, ReducedNet2 no third conv, ReducedNet3 "
                 "one conv of 16 channels.\n")
    rows = []
    utilisations: dict[str, pd.DataFrame] = {}
    if ref_runs:
        run = ref_runs[0].sides["test"]
        f1 = f1_per_class(run.label, run.predicted)
        rows.append({"model": f"{model_title(reference)} (seed {ref_runs[0].spec.seed})",
                     "test F1 C=0": f1[0], "test F1 C=1": f1[1]})
        utilisations[f"{model_title(reference)} (seed {ref_runs[0].spec.seed})"] = \
            feature_utilisation(
            run.maps, run.label, run.predicted, layout.block_names)
    for net in reduction["networks"]:
        rows.append({"model": model_title(net["model"]), "test F1 C=0": net["test_f1_0"],
                     "test F1 C=1": net["test_f1_1"]})
        frame = pd.DataFrame([{"outcome": o, "feature": f, "share": v}
                              for o, shares in net["utilisation"].items()
                              for f, v in shares.items()])
        utilisations[model_title(net["model"])] = frame
    lines.append(markdown_table(pd.DataFrame(rows)))
    lines.append("\nWhat each leans on most, per outcome:\n")
    lines.append(markdown_table(main_features_table(utilisations, layout)))
    return lines
