"""Sweep experiment names: readable, different for different overrides, valid git refs."""

from __future__ import annotations

import hashlib
import json

import pytest
from conftest import PROJECT_ROOT, git

from kinodyn.tools.sweep import dvc_exp_command, experiment_name


def test_name_is_the_readable_overrides_and_a_digest_of_the_exact_list():
    overrides = ["train.seeds=[0]"]
    digest = hashlib.sha256(b'["train.seeds=[0]"]').hexdigest()[:10]
    assert json.dumps(overrides) == '["train.seeds=[0]"]'
    assert digest == "92fdac3e56"
    assert experiment_name(overrides) == "sweep-train.seeds-0-92fdac3e56"
    assert experiment_name([]) == "sweep-defaults-4f53cda18c"
    assert dvc_exp_command(overrides) == ["dvc", "exp", "run", "--temp", "--name",
                                          "sweep-train.seeds-0-92fdac3e56",
                                          "-S", "train.seeds=[0]"]


@pytest.mark.parametrize(("a", "b"), [
    (["models.c1.learning_rate=1e-5"], ["models.c1.learning_rate=1e+5"]),  # '+' and '-' alike
    (["x=" + "a" * 90 + "1"], ["x=" + "a" * 90 + "2"]),  # differ after the 80 readable ones
    (["a=1", "b=2"], ["a=1-b=2"]),  # the same once joined
])
def test_different_overrides_give_different_names(a, b):
    assert experiment_name(a) != experiment_name(b)
    # ... with the same readable part: only the digest tells them apart
    assert experiment_name(a)[:-11] == experiment_name(b)[:-11]


@pytest.mark.parametrize("overrides", [
    ["x=a..b"], ["x=.lock"], ["x=-"], ["x=@{1}"], ["-leading=1."], ["x=" + "." * 100],
    ["encode.colormap=seismic", "label.horizon=4"], ["x=" + "a" * 79 + "." + "b"],
])
def test_names_are_valid_git_ref_components(overrides):
    name = experiment_name(overrides)
    # DVC keeps experiments as git refs (refs/exps/...); one component, so no '/'
    assert "/" not in name and len(name) <= len("sweep-") + 80 + 11
    git(PROJECT_ROOT, "check-ref-format", f"refs/exps/{name}")  # fails, naming it, if not
