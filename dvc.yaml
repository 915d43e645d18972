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
    cmd: python -m stages.simulate --root data/raw --contact data/raw/pushing_contact.npz
    deps:
      - stages/simulate.py
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/rawformat.py
      - src/kinodyn/data/friction.py
      - src/kinodyn/data/sensors.py
      - src/kinodyn/data/simulated_files.py
      - src/kinodyn/data/simulator.py
      - src/kinodyn/data/trajectories.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
    params:
      - simulation
    outs:
      - data/raw/pushing_datasets
      - data/raw/pushing_descriptions.csv
      - data/raw/pushing_contact.npz

  ingest:
    cmd: >-
      python -m stages.ingest --rows ${interim}/rows.parquet --trials ${interim}/trials.parquet
      --splits ${interim}/splits.json
    deps:
      - stages/ingest.py
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/bags.py
      - src/kinodyn/data/bagsource.py
      - src/kinodyn/data/descriptions.py
      - src/kinodyn/data/ingest.py
      - src/kinodyn/data/plausibility.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/rawformat.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
      - ${dataset.raw_dir}
      - ${dataset.descriptions}
    # the whole dataset section: a bag dataset's optional source and bag keys (absent from the
    # CSV datasets' params, where DVC would refuse a key it cannot find) are read too
    params:
      - dataset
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
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/data/blocks.py
      - src/kinodyn/data/encoding.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/scaling.py
      - src/kinodyn/data/splits.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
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
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/data/blocks.py
      - src/kinodyn/data/encoding.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/scaling.py
      - src/kinodyn/data/splits.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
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
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/data/blocks.py
      - src/kinodyn/data/encoding.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/scaling.py
      - src/kinodyn/data/splits.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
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
      --live reports/${dataset.name}/live
    deps:
      - stages/train.py
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/names/features.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/learn/checkpoints.py
      - src/kinodyn/learn/ensemble.py
      - src/kinodyn/learn/ensemble_forward.py
      - src/kinodyn/learn/experiment.py
      - src/kinodyn/learn/identity.py
      - src/kinodyn/learn/jobs.py
      - src/kinodyn/learn/live.py
      - src/kinodyn/learn/models.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/learn/sequences.py
      - src/kinodyn/learn/training.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/pipeline/digests.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/parallel.py
      - src/kinodyn/pipeline/progress.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
      - ${processed}/images
      - ${processed}/labels.parquet
    params:
      - models
      - train
    outs:
      - models
    # the dvclive log of the same curves (kinodyn.learn.live): dvc exp show, plots, VS Code
    metrics:
      - reports/${dataset.name}/live/metrics.json:
          cache: false
    plots:
      - reports/${dataset.name}/training:
          cache: false
          x: epoch
          y: val_macro_f1
      - reports/${dataset.name}/live/plots/metrics:
          cache: false
          x: step

  gradcam:
    cmd: >-
      python -m stages.gradcam --images ${processed}/images --labels ${processed}/labels.parquet
      --models models --out ${processed}/explanations
    deps:
      - stages/gradcam.py
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/names/features.py
      - src/kinodyn/explain/__init__.py
      - src/kinodyn/explain/gradcam.py
      - src/kinodyn/explain/maps.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/learn/checkpoints.py
      - src/kinodyn/learn/ensemble.py
      - src/kinodyn/learn/ensemble_forward.py
      - src/kinodyn/learn/experiment.py
      - src/kinodyn/learn/identity.py
      - src/kinodyn/learn/models.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/learn/sequences.py
      - src/kinodyn/learn/training.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/pipeline/digests.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/parallel.py
      - src/kinodyn/pipeline/progress.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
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
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/names/features.py
      - src/kinodyn/explain/__init__.py
      - src/kinodyn/explain/attributions.py
      - src/kinodyn/explain/deletion.py
      - src/kinodyn/explain/gradcam.py
      - src/kinodyn/explain/maps.py
      - src/kinodyn/explain/rows.py
      - src/kinodyn/explain/sanity.py
      - src/kinodyn/explain/study.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/learn/checkpoints.py
      - src/kinodyn/learn/ensemble.py
      - src/kinodyn/learn/ensemble_forward.py
      - src/kinodyn/learn/experiment.py
      - src/kinodyn/learn/identity.py
      - src/kinodyn/learn/models.py
      - src/kinodyn/learn/reduced.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/learn/sequences.py
      - src/kinodyn/learn/training.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/pipeline/digests.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/parallel.py
      - src/kinodyn/pipeline/progress.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/stage.py
      - src/kinodyn/report/__init__.py
      - src/kinodyn/evaluation.py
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

  explain_benchmark:
    # the ground-truth benchmark of the explanation methods (docs/pipeline.md item 19): it
    # simulates its own pushing trials, so it needs no data of the dataset, only its image size
    cmd: python -m stages.explain_benchmark --out ${processed}/explain_benchmark.json
    deps:
      - stages/explain_benchmark.py
      - stages/__init__.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/data/blocks.py
      - src/kinodyn/data/encoding.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/scaling.py
      - src/kinodyn/data/friction.py
      - src/kinodyn/data/sensors.py
      - src/kinodyn/data/simulator.py
      - src/kinodyn/data/trajectories.py
      - src/kinodyn/explain/__init__.py
      - src/kinodyn/explain/attributions.py
      - src/kinodyn/explain/groundtruth_tasks.py
      - src/kinodyn/explain/gradcam.py
      - src/kinodyn/explain/groundtruth.py
      - src/kinodyn/explain/groundtruth_standard.py
      - src/kinodyn/explain/groundtruth_verdict.py
      - src/kinodyn/explain/maps.py
      - src/kinodyn/explain/quantus_metrics.py
      - src/kinodyn/explain/rows.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/learn/checkpoints.py
      - src/kinodyn/learn/ensemble.py
      - src/kinodyn/learn/ensemble_forward.py
      - src/kinodyn/learn/experiment.py
      - src/kinodyn/learn/identity.py
      - src/kinodyn/learn/models.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/learn/sequences.py
      - src/kinodyn/learn/training.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/pipeline/digests.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/progress.py
      - src/kinodyn/pipeline/stage.py
      - src/kinodyn/report/__init__.py
      - src/kinodyn/evaluation.py
    params:
      - encode.block_size
      - encode.colormap
      - explain_benchmark
    outs:
      - ${processed}/explain_benchmark.json

  aggregate:
    cmd: >-
      python -m stages.aggregate --images ${processed}/images
      --explanations ${processed}/explanations --trust ${processed}/trust.json
      --benchmark ${processed}/explain_benchmark.json
      --curves reports/${dataset.name}/training --rows ${interim}/rows.parquet
      --splits ${interim}/splits.json --scalers ${processed}/scalers.json
      --labels ${processed}/labels.parquet --report reports/${dataset.name}
      --metrics reports/${dataset.name}/metrics.json
      --provenance reports/${dataset.name}/provenance.json
      --contact data/raw/pushing_contact.npz
    deps:
      - stages/aggregate.py
      - stages/__init__.py
      - src/kinodyn/data/encoding.py
      - src/kinodyn/data/splits.py
      - src/kinodyn/report/baselines.py
      - src/kinodyn/report/summary.py
      - src/kinodyn/__init__.py
      - src/kinodyn/numerics/__init__.py
      - src/kinodyn/data/__init__.py
      - src/kinodyn/names/__init__.py
      - src/kinodyn/names/colormaps.py
      - src/kinodyn/data/blocks.py
      - src/kinodyn/names/features.py
      - src/kinodyn/data/labels.py
      - src/kinodyn/data/scaling.py
      - src/kinodyn/explain/__init__.py
      - src/kinodyn/explain/gradcam.py
      - src/kinodyn/explain/maps.py
      - src/kinodyn/learn/__init__.py
      - src/kinodyn/learn/baselines.py
      - src/kinodyn/learn/checkpoints.py
      - src/kinodyn/learn/ensemble.py
      - src/kinodyn/learn/ensemble_forward.py
      - src/kinodyn/learn/experiment.py
      - src/kinodyn/learn/identity.py
      - src/kinodyn/learn/models.py
      - src/kinodyn/names/protocols.py
      - src/kinodyn/names/architectures.py
      - src/kinodyn/names/methods.py
      - src/kinodyn/learn/sequences.py
      - src/kinodyn/learn/training.py
      - src/kinodyn/pipeline/__init__.py
      - src/kinodyn/pipeline/artifacts.py
      - src/kinodyn/pipeline/digests.py
      - src/kinodyn/errors.py
      - src/kinodyn/failures.py
      - src/kinodyn/pipeline/params.py
      - src/kinodyn/pipeline/rules.py
      - src/kinodyn/pipeline/progress.py
      - src/kinodyn/pipeline/provenance.py
      - src/kinodyn/numerics/fingerprint.py
      - src/kinodyn/numerics/record.py
      - src/kinodyn/pipeline/stage.py
      - src/kinodyn/pipeline/staging.py
      - src/kinodyn/report/__init__.py
      - src/kinodyn/report/aggregate.py
      - src/kinodyn/report/believe.py
      - src/kinodyn/report/believe_tables.py
      - src/kinodyn/explain/groundtruth_verdict.py
      - src/kinodyn/report/dvcplots.py
      - src/kinodyn/report/contact.py
      - src/kinodyn/evaluation.py
      - src/kinodyn/report/figures.py
      - src/kinodyn/report/intervals.py
      - src/kinodyn/report/markdown.py
      - src/kinodyn/report/methods.py
      - src/kinodyn/report/metrics.py
      - src/kinodyn/report/runs.py
      - src/kinodyn/report/timeline.py
      - src/kinodyn/report/trust.py
      - src/kinodyn/report/trust_seeds.py
      - src/kinodyn/report/uncertainty.py
      - ${interim}/rows.parquet
      - ${interim}/splits.json
      - ${processed}/scalers.json
      - ${processed}/labels.parquet
      - ${processed}/images
      - ${processed}/explanations
      - ${processed}/trust.json
      - ${processed}/explain_benchmark.json
      - reports/${dataset.name}/training
      - data/raw/pushing_contact.npz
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
      - explain_benchmark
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
    # the compared models' test confusion and utilisation as DVC plots (kinodyn.report.dvcplots)
    plots:
      - reports/${dataset.name}/plots/confusion:
          cache: false
          template: confusion
          x: actual
          y: predicted
      - reports/${dataset.name}/plots/utilisation:
          cache: false
          template: bar_horizontal
          x: share
          y: feature
