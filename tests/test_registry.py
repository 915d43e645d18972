"""The one model registry: every name, its class, input kind, title and smallest block."""

from __future__ import annotations

import copy

import pytest
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.errors import ConfigError
from kinodyn.learn.models import EventNetC, EventNetCLSTM, build_model
from kinodyn.learn.reduced import ReducedNet1, ReducedNet2, ReducedNet3, build_reduced
from kinodyn.names.architectures import ARCHITECTURES, architecture, model_title, names
from kinodyn.pipeline.params import validate_params
from kinodyn.pipeline.rules import MIN_BLOCK_SIZE

PARAMS = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])


def test_registry_entries() -> None:
    assert {name: (spec.model_class(), spec.input_kind, spec.title, spec.min_block_size,
                   spec.role) for name, spec in ARCHITECTURES.items()} == {
        "eventnet_c": (EventNetC, "image", "EventNetC", 7, "model"),
        "eventnet_clstm": (EventNetCLSTM, "sequence", "EventNetCLSTM", 1, "model"),
        "reduced_net1": (ReducedNet1, "image", "ReducedNet1", 7, "reduced"),
        "reduced_net2": (ReducedNet2, "image", "ReducedNet2", 7, "reduced"),
        "reduced_net3": (ReducedNet3, "image", "ReducedNet3", 5, "reduced"),
    }
    assert names("model") == ("eventnet_c", "eventnet_clstm")
    assert names("reduced") == ("reduced_net1", "reduced_net2", "reduced_net3")
    assert MIN_BLOCK_SIZE == 7


@pytest.mark.parametrize("name", ["eventnet_c", "reduced_net1", "reduced_net2", "reduced_net3"])
def test_min_block_size_is_the_smallest_that_builds(name: str) -> None:
    spec = ARCHITECTURES[name]
    build = build_model if spec.role == "model" else build_reduced
    assert isinstance(build(name, 9, spec.min_block_size), spec.model_class())
    with pytest.raises(ValueError, match=f"needs block_size >= {spec.min_block_size}"):
        build(name, 9, spec.min_block_size - 1)


def test_roles_keep_builders_apart() -> None:
    with pytest.raises(ValueError, match="unknown model 'reduced_net1': one of eventnet_c, "
                                         "eventnet_clstm"):
        build_model("reduced_net1", 9, 10)
    with pytest.raises(ValueError, match="unknown reduced model 'eventnet_c': one of "
                                         "reduced_net1, reduced_net2, reduced_net3"):
        build_reduced("eventnet_c", 9, 10)
    assert architecture("eventnet_clstm", "model").input_kind == "sequence"


@pytest.mark.parametrize(("key", "title"), [
    ("c1", "EventNetC1"), ("c2", "EventNetC2"), ("clstm", "EventNetCLSTM"), ("p", "EventNetP"),
    ("gen_zucchini", "EventNetGen (zucchini out)"),
    ("gen_gouache_paper", "EventNetGen (gouache paper out)"),
    ("reduced_net2", "ReducedNet2"), ("mine", "mine"), ("eventnet_c", "eventnet_c"),
])
def test_titles(key: str, title: str) -> None:
    assert model_title(key) == title


def _with(changes: dict[str, object]) -> dict:
    params = copy.deepcopy(PARAMS)
    for dotted, value in changes.items():
        node = params
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node[key]
        node[leaf] = value
    return params


@pytest.mark.parametrize(("changes", "message"), [
    ({"models.c1.architecture": "reduced_net1"},
     "models.c1.architecture must be one of eventnet_c, eventnet_clstm, got 'reduced_net1'"),
    ({"trust.models": ["c1", "c9"]},
     "trust.models must be a list of names from c1, c2, clstm, gen_zucchini, gen_potato, "
     "gen_carrot, got ['c1', 'c9']"),
    ({"trust.reduced": ["eventnet_c"]},
     "trust.reduced must be a list of names from reduced_net1, reduced_net2, reduced_net3, "
     "got ['eventnet_c']"),
    ({"trust.reduction_reference": "c9", "trust.models": ["c9"]},
     "trust.models must be a list of names from"),
    ({"trust.max_samples": 0}, "trust.max_samples must be an integer >= 1, got 0"),
])
def test_schema_reads_the_registry_and_checks_trust(changes: dict, message: str) -> None:
    with pytest.raises(ConfigError) as error:
        validate_params(_with(changes))
    assert str(error.value).startswith(message)


def test_trust_study_switched_off_is_valid() -> None:
    validate_params(_with({"trust.models": [], "trust.reduced": []}))
    # the reference only matters when there are reduced networks; then it must be analysed
    validate_params(_with({"trust.reduced": [], "trust.reduction_reference": "nope"}))
    with pytest.raises(ConfigError) as error:
        validate_params(_with({"trust.models": ["c2"], "trust.reduction_reference": "c1"}))
    assert str(error.value) == "trust.reduction_reference must be one of c2, got 'c1'"


def test_the_explanation_methods_have_one_registry_in_config_order():
    """gradcam.methods takes the three CAMs, the benchmark every method; each is computed from
    its fields (score, weighting, released), so a name is spelled in one place."""
    from kinodyn.names.methods import ALL_METHODS, CAM_METHODS, METHODS, method_named, method_title

    assert CAM_METHODS == ("paper", "hirescam", "released")
    assert ALL_METHODS == ("paper", "hirescam", "released", "integrated_gradients", "occlusion",
                           "random")
    assert [METHODS[n].kind for n in ALL_METHODS] == ["cam"] * 3 + ["input"] * 2 + ["baseline"]
    assert [(METHODS[n].score, METHODS[n].weighting, METHODS[n].released)
            for n in CAM_METHODS] == [("logit", "gradcam", False), ("logit", "hirescam", False),
                                      ("probability", "gradcam", True)]
    assert (method_title("paper"), method_title("unlisted")) == ("Grad-CAM", "unlisted")
    with pytest.raises(ValueError, match="unknown explanation method 'gradcam': one of paper, "):
        method_named("gradcam")
