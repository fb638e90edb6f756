# WOMD recipe for one machine with 8 GPUs (the `base` model, global batch 512 = 64 per GPU, bf16):
#   golfer preprocess --data 'WOMD/training/*' --out CACHE --workers 32
#   torchrun --nproc-per-node 8 -m golfer train --config configs/womd_8gpu.yaml \
#       train.train_cache=CACHE train.val_data='WOMD/validation/*' --out RUN
# Expected memory and time per epoch: see configs/womd_8gpu.md (projected from CPU measurements,
# not yet measured on a GPU).
features:
  max_agents: 64
  agent_radius_m: 100.0
  num_history_steps: 11
  max_polylines: 256
  points_per_polyline: 20
  road_point_stride: 2
  road_radius_m: 100.0
  road_ahead_s: 0.0
  close_polygons: true
  min_future_steps: 10
model:
  hidden_dim: 128
  num_heads: 4
  mlp_ratio: 2
  agent_layers: 3
  road_layers: 3
  interaction_layers: 2
  mix: max
  extractor_match: concat
  interaction_match: product
  norm: layer
  match_normalized: false
  activation: relu
  num_modes: 6
  num_future_steps: 80
  decoder_hidden_dim: 256
  position_scale_m: 1.0
  velocity_scale_mps: 1.0
  step_unit_m: 0.5
  trajectory_anchor: none
  anchor_velocity_steps: 1
  initial_scale_m: null
  likelihood: gaussian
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
  val_max_scenarios: 2000
  batch_size: 512
  val_batch_size: 64
  lr: 0.002
  weight_decay: 0.01
  betas:
  - 0.9
  - 0.999
  warmup_steps: 1000
  schedule: cosine
  min_lr_ratio: 0.01
  max_steps: null
  epochs: 30.0
  grad_clip_norm: 1.0
  amp: bf16
  seed: 0
  num_workers: 6
  cpu_threads: 0
  checkpoint_every: 1000
  validate_every: 5000
  val_pictures: 2
  log_every: 50
  stationary_keep_fraction: 1.0
  stationary_radius_m: 0.5
  type_balance: 0.0
  ema_decay: 0.0
  mirror_prob: 0.0
