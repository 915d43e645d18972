"""A ConvLSTM run of the cutting params, trained on real cutting images, gives the bytes it gave
where the committed reports were made: the check of the ConvLSTM's training (its one-model loop,
the refit protocol, the checkpoint and its identity) that CI's rebuilds do not make, since they
rebuild the default pushing pipeline and the authors' protocol, EventNetC models only (the
cutting rebuild, whose ConvLSTM seeds are most of its 40 minutes, is `kinodyn audit
--reproduce reports/cutting`). A change that moves these bytes moves the committed cutting
report's: regenerate it (docs/auditing.md) and write the new digest here."""

from __future__ import annotations

import dataclasses
import hashlib
import os

import pytest
from conftest import BuiltProject
from test_numerics import ON_X86_AVX2

from kinodyn.learn.experiment import run_specs, train_run
from kinodyn.pipeline.artifacts import read_parquet
from kinodyn.pipeline.params import load_params, read_params

pytestmark = pytest.mark.usefixtures("one_torch_thread")

#: The trials it trains on: five of the random split's training trials (about 300 blocks), so
#: that both trainings of the refit protocol take seconds.
TRIALS = 5
#: SHA-256 of the checkpoint on an x86-64 CPU under the pinned numerics (AVX2 kernels, one
#: thread), as on the machines that made the committed reports.
CHECKPOINT_SHA256 = "ded492d12515925d6f2560f1b5b24b151696abe38f3096610a59ffec76508689"


@ON_X86_AVX2
@pytest.mark.skipif("ATEN_CPU_CAPABILITY" not in os.environ,
                    reason="the numerics are not pinned (KINODYN_NUMERICS=native)")
def test_a_convlstm_run_on_real_images_trains_to_the_reference_bytes(
        cutting_data_stages: BuiltProject, tmp_path) -> None:
    project = cutting_data_stages.root
    params = read_params(load_params(project / "params.yaml"))
    (clstm,) = [spec for spec in run_specs(params) if spec.model == "clstm" and spec.seed == 0]
    assert (clstm.architecture, clstm.selection, clstm.split) == ("eventnet_clstm", "refit",
                                                                  "random")
    spec = dataclasses.replace(clstm, epochs=3)
    labels = read_parquet(project / "data/processed/labels.parquet")
    train = labels[(labels["split"] == "random") & (labels["side"] == "train")]
    trials = sorted(train["trial"].unique())[:TRIALS]
    subset = labels[(labels["split"] == "random") & labels["trial"].isin(trials)]
    checkpoint = tmp_path / "clstm-s0.safetensors"
    curve = train_run(spec, project / "data/processed/images", subset, checkpoint)
    assert [record["epoch"] for record in curve] == [1, 2, 3]
    assert hashlib.sha256(checkpoint.read_bytes()).hexdigest() == CHECKPOINT_SHA256
