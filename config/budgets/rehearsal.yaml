# The paper run rehearsed (config/rehearsal.yaml, benchmarks/rehearsal.py): the paper's job
# shape, its worker counts and its resource requests, with every job's frames cut to one round
# of the ten envs and one evaluation. Its numbers are not results: what it shows is that every
# job of the paper's DAG is accepted by SLURM, starts, and ends COMPLETED.
budget: rehearsal
agent_preset: small
explore: {frames: 500}   # one round: 10 episodes of 25 agent steps at action repeat 2
adapt: {frames: 500}
dense: {frames: 500}
seed_frames: 460         # then two lockstep steps of updates, the paper's one per 10 frames
train_every: 10
eval_every: 500          # one evaluation, of the paper's 5 episodes, at the end
eval_episodes: 5
milestones: [500]
checkpoint_every: 500
log_every: 1
replay_capacity: 2000000
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
envs: {num: 10, overlap: true, eval_workers: 5}   # the paper budget's
env_overrides: {episode_steps: 25}
probe: {preset: small, train_episodes: 3, heldout_episodes: 2, episode_steps: 16,
        action_noise: 0.2, updates: 6, eval_every: 3, context: 4,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
offline: {preset: small, updates: 6, eval_every: 3, checkpoint_every: 2, context: 4, window: 16,
          moved_pixels: 2.0,
          record: {train_episodes: 4, heldout_episodes: 2, episode_steps: 40, image_size: 128,
                   action_noise: 0.2}}
