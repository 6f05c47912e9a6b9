# Laptop-CPU scale: the whole protocol in miniature, `small` agents.
budget: quick
agent_preset: small
explore: {frames: 3000}
adapt: {frames: 1000}
dense: {frames: 3000}
seed_frames: 500
train_every: 25
eval_every: 500
eval_episodes: 1
milestones: [1500]
checkpoint_every: 500
log_every: 5
replay_capacity: 100000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
# The serial loop: one process a job, two jobs at once on 2 cores. make reproduce on a 2-core
# machine, one after the other: 31.0 min with it, 32.4 min with E = 2, overlap and an evaluation
# worker, two such jobs at once; 37.9 min one such job at a time (docs/pipeline.md).
envs: {num: 1, overlap: false, eval_workers: 0}
env_overrides: {}
# World-model probe: scripted interaction episodes, FOCUS and Dreamer world models trained on
# identical batches, scored on held-out episodes. A few minutes per env, to fit `make
# reproduce`; far too few updates for the masks to learn motion (docs/evidence/ has more).
probe: {preset: small, train_episodes: 14, heldout_episodes: 14, episode_steps: 60,
        action_noise: 0.2, updates: 300, eval_every: 150, context: 5,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
# Offline world models on a recorded dataset (docs/offline.md); `record` sizes
# the simulated one (robosuite Stack in robomimic's layout, masks from the colour tracker).
offline: {preset: small, updates: 300, eval_every: 150, checkpoint_every: 50, context: 5,
          window: 30, moved_pixels: 2.0,
          record: {train_episodes: 12, heldout_episodes: 4, episode_steps: 60, image_size: 128,
                   action_noise: 0.2}}
