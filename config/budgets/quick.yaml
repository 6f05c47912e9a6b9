# The default pipeline's budget: every stage, table, figure and report section of the protocol
# at the smallest size that shows each of them working, so that `make reproduce` is a first
# contact of minutes (docs/pipeline.md). Its numbers are not results: a few hundred frames of
# 50-step episodes, a few dozen updates, `small` agents.
budget: quick
agent_preset: small
explore: {frames: 400}   # 4 episodes of 100 frames: 2 in the seed phase, 2 learning
adapt: {frames: 200}
dense: {frames: 400}
seed_frames: 200
train_every: 20
eval_every: 200
eval_episodes: 1
milestones: [200]
checkpoint_every: 200
log_every: 2
replay_capacity: 100000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
# The serial loop: one process a job, two jobs at once on 2 cores (docs/pipeline.md measured it
# against E = 2 with overlap at the budget's earlier size).
envs: {num: 1, overlap: false, eval_workers: 0}
env_overrides: {episode_steps: 50}
# World-model probe: scripted interaction episodes, FOCUS and Dreamer world models trained on
# identical batches, scored on held-out episodes. Far too few updates for the masks to learn
# motion: the evidence runs (scripts/probe_*.sh, docs/evidence/) set their own episode counts
# and updates over these.
probe: {preset: small, train_episodes: 4, heldout_episodes: 4, episode_steps: 60,
        action_noise: 0.2, updates: 40, eval_every: 20, context: 5,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
# Offline world models on a recorded dataset (docs/offline.md); `record` sizes
# the simulated one (robosuite Stack in robomimic's layout, masks from the colour tracker).
offline: {preset: small, updates: 40, eval_every: 20, checkpoint_every: 20, context: 5,
          window: 30, moved_pixels: 2.0,
          record: {train_episodes: 4, heldout_episodes: 2, episode_steps: 60, image_size: 128,
                   action_noise: 0.2}}
