# Every model of `models` is trained once per seed: the dataset's own `seeds` where its
# conf/dataset/<name>.yaml sets them, else three.
seeds: ${oc.select:dataset.seeds,${oc.create:[0, 1, 2]}}
batch_size: 32
# refit (the default): choose the number of epochs on validation trials carved from the
# training trials, then train again from the same weights on every training trial for that
# many epochs; validation: keep the epoch of best macro-F1 on the validation trials; last: keep
# the last epoch. The test trials never choose anything (test, the authors' protocol, is for
# +experiment=authors_protocol only). Why refit: reports/protocols.json (docs/pipeline.md
# item 13; python -m kinodyn.tools.protocols).
selection: refit
validation_fraction: 0.2
# processes training in parallel, one thread each
workers: 2
