# The authors' real cutting data (docs/pipeline.md; ../shared/data/README.md for how to get it).
# the features, one image row each (conf/features/); a dataset of your own lists its own
defaults:
  - /features@features: paper
  - _self_
name: cutting
simulated: false
raw_dir: data/raw/cutting_datasets
descriptions: data/raw/dataset_descriptions.csv
objects: [zucchini, potato, carrot]
# Trials with no description (12_05/25) sit on the training side of this object's fold.
unknown_object_fold: zucchini
# the split the generalisation folders make (the authors held zucchini out)
generalization_split: zucchini_out
