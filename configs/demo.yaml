# The CPU recipe: the `small` model on 2 CPU cores (issue 11; measurements in docs/quality.md).
# Used by `golfer demo` (with its own step count) and by bench/quality.py (at max_steps, the
# benchmark's budget). Point it at data with overrides:
#   golfer train --config configs/demo.yaml train.train_cache=CACHE train.val_data='VAL/*.tfrecord*' --out RUN
# Same as the preset `demo` (golfer.train.experiment_preset("demo"); tests/experiment checks it).
features:
  max_agents: 16
  agent_radius_m: 60.0
  num_history_steps: 11
  max_polylines: 64
  points_per_polyline: 10
  road_point_stride: 4
  road_radius_m: 60.0
  road_ahead_s: 0.0
  close_polygons: true
  min_future_steps: 10
model:
  hidden_dim: 32
  num_heads: 2
  mlp_ratio: 2
  agent_layers: 2
  road_layers: 2
  interaction_layers: 1
  mix: max
  extractor_match: concat
  interaction_match: product
  norm: layer
  match_normalized: true
  activation: relu
  num_modes: 6
  num_future_steps: 80
  decoder_hidden_dim: 64
  position_scale_m: 20.0
  velocity_scale_mps: 10.0
  step_unit_m: 0.5
  trajectory_anchor: constant_velocity
  anchor_velocity_steps: 5
  initial_scale_m: 2.0
  likelihood: laplace
  mode_assignment: ade
  min_scale_m: 0.05
  max_scale_m: 200.0
  max_correlation: 0.99
  goal_enabled: true
  goal_mask_unit: sample
  goal_mask_ratio: 0.85
  goal_max_visible: 1
  goal_join_agents_prob: 0.5
train:
  train_cache: ''
  val_data: null
  val_max_scenarios: 200
  batch_size: 32
  val_batch_size: 64
  lr: 0.003
  weight_decay: 0.01
  betas:
  - 0.9
  - 0.999
  warmup_steps: 50
  schedule: cosine
  min_lr_ratio: 0.01
  max_steps: 6000
  epochs: null
  grad_clip_norm: 1.0
  amp: 'off'
  seed: 0
  num_workers: 0
  cpu_threads: 2
  checkpoint_every: 200
  validate_every: 0
  val_pictures: 2
  log_every: 20
  stationary_keep_fraction: 0.2
  stationary_radius_m: 0.5
  type_balance: 0.0
  ema_decay: 0.0
  mirror_prob: 0.0
