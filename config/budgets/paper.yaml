# The paper's protocol (its Experiments section: 2M exploration frames, 100k adaptation frames).
budget: paper
agent_preset: paper
explore: {frames: 2000000}
adapt: {frames: 100000}
dense: {frames: 2000000}
seed_frames: 4000
train_every: 10
eval_every: 10000
eval_episodes: 5
milestones: [100000, 250000, 500000, 1000000, 2000000]
checkpoint_every: 10000
log_every: 100
replay_capacity: 2000000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
# Ten env worker processes, the loop and the learner, and up to five evaluation workers (one
# per evaluation episode) beside training: a pipeline config's `node` may leave room for
# fewer (config/paper.yaml: 4 on its 16-core node). A round of 10 episodes (2500 frames)
# divides seed_frames, eval_every, checkpoint_every and every milestone.
envs: {num: 10, overlap: true, eval_workers: 5}
env_overrides: {}
# World-model probe at the paper's model size (not in the paper: our evidence for its
# reconstruction claim).
probe: {preset: paper, train_episodes: 210, heldout_episodes: 28, episode_steps: 125,
        action_noise: 0.2, updates: 20000, eval_every: 2000, context: 5,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
# Offline world models on a recorded dataset (the paper's real-world reconstructions, on
# your robot's episodes: docs/offline.md); `record` sizes the simulated one.
offline: {preset: paper, updates: 20000, eval_every: 2000, checkpoint_every: 1000, context: 5,
          window: 50, moved_pixels: 2.0,
          record: {train_episodes: 210, heldout_episodes: 28, episode_steps: 125, image_size: 128,
                   action_noise: 0.2}}
