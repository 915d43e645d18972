# simulate -> ingest -> scale -> encode -> label -> train -> gradcam -> aggregate.
# Each stage declares exactly the params it reads, so DVC reruns only what a change touches,
# and as deps its module and every kinodyn module it imports (tests/test_stage_deps.py).
# simulate writes the SIMULATED pushing trials; ingest reads ${dataset.raw_dir}, the
# simulated or the real (cutting) trials.
vars:
  - interim: data/interim
  - processed: data/processed

stages:
  simulate:
    cmd: python -m stages.simulate --root data/raw
    deps:
      - stages/simulate.py
      - src/kinodyn/simulator.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/schema.py
    params:
      - simulation
    outs:
      - data/raw/pushing_datasets
      - data/raw/pushing_descriptions.csv

  ingest:
    cmd: >-
      python -m stages.ingest --rows ${interim}/rows.parquet --trials ${interim}/trials.parquet
      --splits ${interim}/splits.json
    deps:
      - stages/ingest.py
      - src/kinodyn/ingest.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/schema.py
      - ${dataset.raw_dir}
      - ${dataset.descriptions}
    params:
      - dataset.features
      - dataset.raw_dir
      - dataset.descriptions
      - dataset.objects
      - dataset.unknown_object_fold
      - dataset.generalization_split
    outs:
      - ${interim}/rows.parquet
      - ${interim}/trials.parquet
      - ${interim}/splits.json

  scale:
    cmd: >-
      python -m stages.scale --rows ${interim}/rows.parquet --splits ${interim}/splits.json
      --out ${processed}/scalers.json
    deps:
      - stages/scale.py
      - src/kinodyn/blocks.py
      - src/kinodyn/scaling.py
      - src/kinodyn/dataset.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/encoding.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/ingest.py
      - src/kinodyn/labels.py
      - src/kinodyn/schema.py
      - ${interim}/rows.parquet
      - ${interim}/splits.json
    params:
      - dataset.features
      - encode.block_size
    outs:
      - ${processed}/scalers.json

  encode:
    cmd: >-
      python -m stages.encode --rows ${interim}/rows.parquet --splits ${interim}/splits.json
      --scalers ${processed}/scalers.json --out ${processed}/images
    deps:
      - stages/encode.py
      - src/kinodyn/blocks.py
      - src/kinodyn/encoding.py
      - src/kinodyn/dataset.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/ingest.py
      - src/kinodyn/labels.py
      - src/kinodyn/scaling.py
      - src/kinodyn/schema.py
      - ${interim}/rows.parquet
      - ${interim}/splits.json
      - ${processed}/scalers.json
    params:
      - dataset.features
      - encode.colormap
      - encode.block_size
    outs:
      - ${processed}/images

  label:
    cmd: >-
      python -m stages.label --rows ${interim}/rows.parquet --splits ${interim}/splits.json
      --out ${processed}/labels.parquet
    deps:
      - stages/label.py
      - src/kinodyn/blocks.py
      - src/kinodyn/labels.py
      - src/kinodyn/dataset.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/encoding.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/ingest.py
      - src/kinodyn/scaling.py
      - src/kinodyn/schema.py
      - ${interim}/rows.parquet
      - ${interim}/splits.json
    params:
      - dataset.features
      - encode.block_size
      - label.feature
      - label.threshold
      - label.horizon
      - label.heldout_horizon
    outs:
      - ${processed}/labels.parquet

  train:
    cmd: >-
      python -m stages.train --images ${processed}/images --labels ${processed}/labels.parquet
      --models models --curves reports/${dataset.name}/training
    deps:
      - stages/train.py
      - src/kinodyn/experiment.py
      - src/kinodyn/parallel.py
      - src/kinodyn/models.py
      - src/kinodyn/training.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/features.py
      - src/kinodyn/schema.py
      - ${processed}/images
      - ${processed}/labels.parquet
    params:
      - models
      - train
    outs:
      - models
    plots:
      - reports/${dataset.name}/training:
          cache: false
          x: epoch
          y: val_macro_f1

  gradcam:
    cmd: >-
      python -m stages.gradcam --images ${processed}/images --labels ${processed}/labels.parquet
      --models models --out ${processed}/explanations
    deps:
      - stages/gradcam.py
      - src/kinodyn/explain.py
      - src/kinodyn/gradcam.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/experiment.py
      - src/kinodyn/features.py
      - src/kinodyn/models.py
      - src/kinodyn/parallel.py
      - src/kinodyn/schema.py
      - src/kinodyn/training.py
      - ${processed}/images
      - ${processed}/labels.parquet
      - models
    params:
      - models
      - train
      - gradcam
    outs:
      - ${processed}/explanations

  trust:
    cmd: >-
      python -m stages.trust --images ${processed}/images --labels ${processed}/labels.parquet
      --models models --out ${processed}/trust.json
    deps:
      - stages/trust.py
      - src/kinodyn/trust.py
      - src/kinodyn/trust_study.py
      - src/kinodyn/reduced.py
      - src/kinodyn/explain.py
      - src/kinodyn/gradcam.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/blocks.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/evaluation.py
      - src/kinodyn/experiment.py
      - src/kinodyn/features.py
      - src/kinodyn/models.py
      - src/kinodyn/parallel.py
      - src/kinodyn/schema.py
      - src/kinodyn/training.py
      - ${processed}/images
      - ${processed}/labels.parquet
      - models
    params:
      - dataset.features
      - models
      - train
      - trust
    outs:
      - ${processed}/trust.json

  aggregate:
    cmd: >-
      python -m stages.aggregate --images ${processed}/images
      --explanations ${processed}/explanations --trust ${processed}/trust.json
      --curves reports/${dataset.name}/training --report reports/${dataset.name}
      --metrics reports/${dataset.name}/metrics.json
      --provenance reports/${dataset.name}/provenance.json
    deps:
      - stages/aggregate.py
      - src/kinodyn/aggregate.py
      - src/kinodyn/explain.py
      - src/kinodyn/evaluation.py
      - src/kinodyn/figures.py
      - src/kinodyn/report.py
      - src/kinodyn/provenance.py
      - src/kinodyn/artifacts.py
      - src/kinodyn/blocks.py
      - src/kinodyn/config.py
      - src/kinodyn/errors.py
      - src/kinodyn/experiment.py
      - src/kinodyn/features.py
      - src/kinodyn/gradcam.py
      - src/kinodyn/models.py
      - src/kinodyn/schema.py
      - src/kinodyn/training.py
      - ${processed}/images
      - ${processed}/explanations
      - ${processed}/trust.json
      - reports/${dataset.name}/training
    # every section the report records the hash of (its provenance), and the overrides it
    # names, so the report reruns when any of them changes
    params:
      - overrides
      - models
      - train
      - encode
      - label
      - dataset
      - aggregate
      - gradcam
      - trust
      - simulation
    outs:
      - reports/${dataset.name}/report.md:
          cache: false
      - reports/${dataset.name}/figures:
          cache: false
      - reports/${dataset.name}/provenance.json:
          cache: false
    metrics:
      - reports/${dataset.name}/metrics.json:
          cache: false
