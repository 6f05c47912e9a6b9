# What the authors' public code does (StefanoFerraro/FOCUS b8eb2a3; docs/fidelity.md has each
# row, by the ids in the comments). Every value is a key of config/agents/, config/envs.yaml or
# config/budgets/, so any one of them alone is an ablation (`--set`, `--agent-set`);
# docs/fidelity.md says, row by row, what this reproduces and what not.
protocol: code
summary: >-
  the authors' public code: each object's 3-D position in every world model, RGB only, actor
  std in [1.1, 2.1), their cameras, cubes, spawns and metric definitions (docs/fidelity.md).
run:
  # N1: adaptation keeps the world model and actor-critics, and starts with a fresh reward
  # head, fresh optimisers, a fresh replay and a seed phase of random frames
  keep_replay: false
  adapt_start: {fresh_reward_head: true, fresh_optimizers: true, seed_phase: true}
  replay_capacity: 500000              # agent steps (FIFO), as the authors' replay
agents:
  all:
    depth: false                       # A4: RGB only, in and out
    model_opt: {decay_per_step: true}  # F1: w <- (1 - 1e-6) w every step

    symlog_vectors: true               # A3
    # P1 (benchmarks/reference parity): their GRU's linear layer has a bias; P2: their MLP
    # decoder (our proprio head) symlogs its input features (Decoder(symlog_inputs=...))
    rssm: {gru_bias: true}
    proprio_head_symlog_input: true
    object_pos: {encoder: true}        # A1: positions beside the proprio, every agent
    # B3: the vectors' squared error summed without the 0.5 (ours: 0.5 x, so scale 2)
    loss: {proprio: 2.0, object_pos: 2.0}
    ac:                                # G1: 2 sigmoid(softplus(x) / 2) + 0.1, in [1.1, 2.1)
      std_form: softplus_sigmoid
      min_std: 0.1
      max_std: 2.0
      entropy_task: 0.0                # G2: one entropy scale per agent, both actors
      entropy_expl: 0.0
      actor_opt: {decay_per_step: true}   # F1
      critic_opt: {decay_per_step: true}
  dreamer:
    object_pos: {decoder: true}        # B1
    ac: {entropy_task: 1.0e-4, entropy_expl: 1.0e-4}
  p2e:
    object_pos: {decoder: true}        # B1
    exploration: {ensemble_loss: l2_norm, reward_grad: true}  # H2
  apt:
    object_pos: {decoder: true}        # B1
  focus:
    object_pos: {object_heads: true}   # B2: each object latent -> its position
    # C1, C2; P3 (benchmarks/reference parity): the position loss summed over the objects
    objects: {extractor_act: relu, decoder_linear: false, position_loss_objects: sum}
sizes:                                 # C1, C2 at each size: latent = 32 x decoder depth
  paper:
    objects: {extractor: {layers: 2, units: 512}, latent: 1536, decoder_depth: 48}
  medium:
    objects: {latent: 768}
  small:
    objects: {latent: 256}
envs:
  common:
    # M2, M3: contact and placements counted per agent step, divided by frames; the angle
    # as the quaternion chord (episodes.csv holds both definitions either way)
    metrics: {contact: per_frame, placements: per_frame, angle: chord}
  robosuite:
    areas: {left_side: negative_y}     # M1: left at y < 0, so push `right` is y > 0
    # J1: agentview moved by (+0.2, 0, +0.4) m: at (0.7, 0, 1.75), 45 deg down, fovy 45
    camera: {lookat: [-0.19, 0.0, 0.86], distance: 1.2587, azimuth: 180.0, elevation: -45.0}
    cube_half_size: 0.025              # J3: 5 cm cubes
    orientation_gain: 0.0              # J6: zero orientation deltas, drift not held
  maniskill:
    areas: {left_side: negative_y}     # M1
    camera_pose: {eye: [0.3, 0.0, 0.6], target: [-0.1, 0.0, 0.1]}  # J2: ManiSkill2's camera
    camera_fov: 90.0
    object_pos: {source: masks, visible: 0.4}  # A2: from masks and depth
  envs:
    rs_lift:
      cube_rgba: [[1.0, 0.0, 0.0, 1.0]]                        # J3: plain red
      spawn_noise: {x: 0.01, y: 0.03, yaw: 180.0}              # J4
    rs_stack:
      cube_rgba: [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]]  # J3: red A, green B
      spawn_xy: [[-0.189, 0.027], [0.023, -0.057]]             # J4: the authors' fixed poses
      spawn_yaw: [150.0, 71.0]
    ms_faucet:
      camera_pose: {eye: [0.3, 0.0, 0.6], target: [-0.1, 0.0, 0.1]}
      spawn_noise: {x: 0.05, y: 0.05, yaw: 15.0}
    ms_banana:
      spawn_noise: {x: 0.1, y: 0.1, yaw: 180.0}
    ms_can:
      spawn_noise: {x: 0.1, y: 0.1, yaw: 180.0}
