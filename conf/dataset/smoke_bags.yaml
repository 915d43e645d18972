# @package _global_
# The smoke dataset (conf/dataset/smoke.yaml) read from ROS 1 bags instead of its CSV trial
# folders: one bag per trial, data/raw/pushing_bags/<split folder>/<day>/<trial>.bag, written
# from the simulated trials by tests/test_bags_pipeline.py (kinodyn.data.bagwriter). Same name,
# so its rows, images, models and report are the smoke dataset's: the bags hold the same rows.
defaults:
  - smoke
  - _self_
dataset:
  source: bag
  raw_dir: data/raw/pushing_bags
  bag:
    # each feature's topic and field path (the reference topic, whose rows the trial has, is
    # the first feature's)
    topics:
      p_x: {topic: /pusher/position, field: vector.x}
      p_y: {topic: /pusher/position, field: vector.y}
      p_z: {topic: /pusher/position, field: vector.z}
      F_x: {topic: /pusher/wrench, field: wrench.force.x}
      F_y: {topic: /pusher/wrench, field: wrench.force.y}
      F_z: {topic: /pusher/wrench, field: wrench.force.z}
      u_x: {topic: /pusher/f_ref, field: vector.x}
      u_y: {topic: /pusher/f_ref, field: vector.y}
      u_z: {topic: /pusher/f_ref, field: vector.z}
    # one trial per bag (or windows: each trial's bag and time window in the descriptions)
    trials: one_per_bag
    # the oldest a topic's latest sample may be at a row's stamp (the simulator: 5 ms rows)
    max_age_s: 0.05
    # message types for a bag without its own definitions (ROS 1 bags carry theirs)
    typestore: ros2_humble
