# Shared agent hyperparameters at the paper's values (its Method section and model-details appendix:
# world model, losses, actor-critics, exploration rewards).
name: base
world_model: dreamer
device: auto
precision: auto
compile: false
batch_size: 32
batch_length: 32
depth: true                   # RGB-D in and out (tex L411, L415)
symlog_vectors: false
proprio_head_symlog_input: false   # the proprio head reads the features as they are
# Each object's 3-D position (the env's `object_pos`): not in the paper's text.
object_pos: {encoder: false, decoder: false, object_heads: false}
encoder:
  cnn_depth: 48
  cnn_kernels: [4, 4, 4, 4]
  mlp: {layers: 4, units: 400}
  depth_range: [0.0, 3.0]
rssm: {deter: 200, hidden: 200, stoch: 32, classes: 32, gru_bias: false}
decoder:
  cnn_depth: 48
  cnn_kernels: [5, 5, 6, 6]
objects:
  extractor: {layers: 3, units: 512}
  extractor_act: elu
  latent: 512
  decoder_depth: 72
  decoder_linear: true
  position_loss_objects: mean  # object_pos.object_heads: the objects' losses averaged
heads: {layers: 4, units: 400}
reward_grad: true
loss:
  kl_rep: 0.1
  kl_dyn: 0.5
  free_nats: 1.0
  image: 1.0
  proprio: 1.0
  reward: 1.0
  mask: 1.0
  object_recon: 1.0
  object_pos: 1.0
model_opt: {lr: 3.0e-4, eps: 1.0e-5, clip: 100.0, weight_decay: 1.0e-6, decay_per_step: false}
ac:
  actor: {layers: 4, units: 400}
  critic: {layers: 4, units: 400}
  std_form: dreamerv2
  min_std: 0.1
  max_std: 1.0
  entropy_task: 1.0e-4
  entropy_expl: 0.0
  horizon: 15
  discount: 0.99
  lambda: 0.95
  target_every: 100
  reward_norm_momentum: 0.95
  actor_opt: {lr: 8.0e-5, eps: 1.0e-5, clip: 100.0, weight_decay: 1.0e-6, decay_per_step: false}
  critic_opt: {lr: 8.0e-5, eps: 1.0e-5, clip: 100.0, weight_decay: 1.0e-6, decay_per_step: false}
exploration: {kind: none, k: 30, ensemble: 5, ensemble_loss: mse, reward_grad: false, chunk_mb: 64}
