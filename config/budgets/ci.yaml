# Tiny runs for the pipeline and runtime tests (same code paths, a few hundred frames).
budget: ci
agent_preset: small
explore: {frames: 300}   # 6 episodes of 50 frames
adapt: {frames: 100}
dense: {frames: 200}
seed_frames: 100
train_every: 50
eval_every: 200
eval_episodes: 1
milestones: [200]
checkpoint_every: 100
log_every: 1
replay_capacity: 10000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
# The serial loop, the env in the run's own process: a worker pool costs each run a process
# start and an env build per worker. The tests of the pool and overlap (tests/test_runtime.py)
# set `envs` themselves.
envs: {num: 1, overlap: false, eval_workers: 0}
env_overrides: {episode_steps: 25}
probe: {preset: small, train_episodes: 3, heldout_episodes: 2, episode_steps: 16,
        action_noise: 0.2, updates: 6, eval_every: 3, context: 4,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
# Offline world models on a recorded dataset (focus offline-record / segment / offline).
offline: {preset: small, updates: 6, eval_every: 3, checkpoint_every: 2, context: 4, window: 16,
          moved_pixels: 2.0,
          record: {train_episodes: 4, heldout_episodes: 2, episode_steps: 40, image_size: 128,
                   action_noise: 0.2}}
