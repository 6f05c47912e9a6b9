# The rehearsal's paper-size explore jobs (config/rehearsal_paper.yaml, benchmarks/rehearsal.py):
# the paper's agents and job shape for three rounds of the ten envs. A round's episodes enter the
# replay at its end, so the first update comes after the second round, then a checkpoint: a
# job requeued there resumes from it for the third round and the second update.
budget: rehearsal_paper
agent_preset: paper
explore: {frames: 2400}  # three rounds: 10 episodes of 40 agent steps (the batch is 32 long)
adapt: {frames: 800}
dense: {frames: 800}
seed_frames: 0
train_every: 800         # an update at the end of each round with episodes in the replay
eval_every: 2400         # one evaluation, of the paper's 5 episodes, at the end
eval_episodes: 5
milestones: [2400]
checkpoint_every: 1600
log_every: 1
replay_capacity: 2000000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
envs: {num: 10, overlap: true, eval_workers: 5}   # the paper budget's
env_overrides: {episode_steps: 40}
probe: {preset: paper, train_episodes: 3, heldout_episodes: 2, episode_steps: 40,
        action_noise: 0.2, updates: 2, eval_every: 1, context: 5,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
offline: {preset: paper, updates: 2, eval_every: 1, checkpoint_every: 1, context: 5, window: 40,
          moved_pixels: 2.0,
          record: {train_episodes: 4, heldout_episodes: 2, episode_steps: 40, image_size: 128,
                   action_noise: 0.2}}
