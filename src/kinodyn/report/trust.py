"""The trust study's report sections (:mod:`kinodyn.explain.study`'s numbers): sanity checks,
second opinion, deletion test and the model reduction study."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from kinodyn.evaluation import f1_per_class, feature_utilisation
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.report.markdown import markdown_table
from kinodyn.report.metrics import main_features_table
from kinodyn.report.runs import RunResult


def trust_sections(trust: dict[str, Any], model_runs: dict[str, list[RunResult]],
                   figures: Path, layout: FeatureLayout) -> list[str]:
    """Report sections of the trust study: sanity checks, second opinion, deletion, reduction."""
    lines = ["\n## Can the explanations be trusted?\n"]
    for key, study in trust["models"].items():
        lines += _trust_model_section(key, study, trust["settings"], layout)
    reduction = trust.get("reduction") or {}
    if reduction.get("networks"):
        lines += _reduction_section(reduction, model_runs, layout)
    return lines


def _trust_model_section(key: str, study: dict[str, Any], settings: dict[str, Any],
                         layout: FeatureLayout) -> list[str]:
    """One analysed model: sanity checks, second opinion, deletion test."""
    symbols = layout.symbol_of
    limit = settings["max_rank_correlation"]
    lines: list[str] = []
    lines.append(f"\n### {model_title(key)} (run `{study['run']}`, "
                 f"{study['n_explained']} test samples)\n")
    lines.append("**Sanity checks** (Adebayo et al. 2018). Cascading randomisation "
                 "re-initialises the layers from the top down; an explanation that does not "
                 f"move (rank correlation of the row scores with the original >= {limit}) "
                 "fails. `judged_spearman` counts a map emptied by the randomisation as "
                 "correlation 0.\n")
    cascade = pd.DataFrame(study["cascading_randomisation"])[
        ["randomised", "judged_spearman", "top_feature_agreement", "share_distance",
         "prediction_agreement", "passes"]]
    lines.append(markdown_table(cascade))
    verdict = "passes" if study["cascade_passes"] else "**fails**"
    label = study["label_randomisation"]
    label_verdict = "passes" if label["passes"] else "**fails**"
    lines.append(f"\nThe cascading check {verdict}. Label randomisation (a copy retrained "
                 f"on permuted labels for {settings['label_randomisation_epochs']} epochs, "
                 f"train accuracy {label['permuted_label_train_accuracy']:.2f} against "
                 f"{label['true_label_train_accuracy']:.2f} on true labels): rank "
                 f"correlation {label['judged_spearman']:.2f}, top-feature agreement "
                 f"{label['top_feature_agreement']:.2f}; the check {label_verdict}.\n")
    lines.append("**Second opinion.** Integrated Gradients (captum, baseline: the mean "
                 "training image, positive attributions summed per row) and row occlusion "
                 "(captum FeatureAblation, each row replaced by its mean training value; the "
                 "drop of the target logit) against Grad-CAM's row maxima:\n")
    agreement = pd.DataFrame(study["method_agreement"])[
        ["methods", "top_feature_agreement", "mean_spearman", "n_undefined"]]
    agreement["n_undefined"] = agreement["n_undefined"].astype(int).astype(str)
    lines.append(markdown_table(agreement))
    shares = pd.DataFrame(study["top_feature_shares"]).T[list(layout.block_names)]
    shares.columns = [symbols[c] for c in shares.columns]
    shares = (shares * 100).round(0).reset_index(names="top row (%)")
    lines.append("\nShare of samples whose top row is each feature, per method:\n")
    lines.append(markdown_table(shares, float_format="{:.0f}".format))
    favourite = {name: symbols[max(s, key=s.get)]
                 for name, s in study["top_feature_shares"].items()}
    lines.append("\nMost frequent top row: " + "; ".join(
        f"{name} {feature}" for name, feature in favourite.items()) + ".\n")
    lines.append("\n**Faithfulness** (deletion test): the mean drop of the predicted "
                 "class's probability when each sample's top-ranked row is replaced by its "
                 "neutral value, against a uniformly random row.\n")
    deletion = pd.DataFrame(study["deletion"])[["method", "top_row_drop", "random_row_drop",
                                                 "n"]]
    deletion["n"] = deletion["n"].astype(str)
    lines.append(markdown_table(deletion, float_format="{:.3f}".format))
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
