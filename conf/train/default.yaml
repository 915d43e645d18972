# Every model of `models` is trained once per seed: the dataset's own `seeds` where its
# conf/dataset/<name>.yaml sets them, else three.
seeds: ${oc.select:dataset.seeds,${oc.create:[0, 1, 2]}}
batch_size: 32
# validation: keep the epoch of best macro-F1 on validation trials carved from the training
# trials; last: keep the last epoch; refit: choose the number of epochs on validation trials,
# then train again on every training trial for that many epochs. The test trials never choose
# anything (test, the authors' protocol, is for +experiment=authors_protocol only:
# docs/pipeline.md item 13).
selection: validation
validation_fraction: 0.2
# processes training in parallel, one thread each
workers: 2
