# Laptop-CPU scale: the whole protocol in miniature, `small` agents.
profile: quick
agent_preset: small
explore: {frames: 3000}
adapt: {frames: 1000}
dense: {frames: 3000}
seed_frames: 500
train_every: 25
eval_every: 750
eval_episodes: 1
milestones: [1500]
checkpoint_every: 500
log_every: 5
replay_capacity: 100000
keep_replay: true
env_overrides: {}
