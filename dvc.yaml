# ingest -> scale -> encode -> label (-> train -> gradcam -> aggregate). Each stage declares
# exactly the params it reads, so DVC reruns only what a change touches.
vars:
  - interim: data/interim
  - processed: data/processed

stages:
  ingest:
    cmd: >-
      python -m stages.ingest --rows ${interim}/rows.parquet --trials ${interim}/trials.parquet
      --splits ${interim}/splits.json
    deps:
      - stages/ingest.py
      - src/kinodyn/ingest.py
      - ${dataset.raw_dir}
      - ${dataset.descriptions}
    params:
      - dataset.raw_dir
      - dataset.descriptions
      - dataset.objects
      - dataset.unknown_object_fold
      - encode.block_size
      - label.horizon
      - label.heldout_horizon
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
      - ${interim}/rows.parquet
      - ${interim}/splits.json
    params:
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
      - ${interim}/rows.parquet
      - ${interim}/splits.json
      - ${processed}/scalers.json
    params:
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
      - ${interim}/rows.parquet
      - ${interim}/splits.json
    params:
      - encode.block_size
      - label.axis
      - label.threshold
      - label.horizon
      - label.heldout_horizon
    outs:
      - ${processed}/labels.parquet
