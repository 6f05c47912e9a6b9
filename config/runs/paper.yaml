# The paper's protocol (SPEC section 1).
profile: paper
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
env_overrides: {}
