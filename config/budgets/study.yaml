# The exploration study (issue 24): does FOCUS move the cubes more than the other agents and
# the random control, at the largest budget that fits about two hours of a 2-core machine per
# protocol? rs_lift, 30k exploration frames, the paper's one update per 10 frames and 4,000
# seed frames, `small` agents, two seeds (config/study.yaml). Estimated from the quick
# pipeline's measured costs (an rs_lift agent step about 36 ms, a `small` update up to 0.4 s
# on one core): about 0.06 core-seconds a frame for a learning run, so 8 learning runs and 2
# controls of 30k frames are about 4 core-hours, two hours on two cores. Measured: about three
# hours per protocol on a 2-core AMD EPYC, two runs side by side (FOCUS about 75 min a run,
# the other agents 24-35 min, a control 10 min; docs/evidence/README.md).
budget: study
agent_preset: small
explore: {frames: 30000}
adapt: {frames: 1000}          # the study runs no adaptation (config/study.yaml)
dense: {frames: 3000}          # nor dense tasks
seed_frames: 4000
train_every: 10
eval_every: 10000              # evaluations do not enter Table 2: three of one episode
eval_episodes: 1
milestones: [10000, 20000]
checkpoint_every: 2000         # a run killed or stopped at the end of a session loses < 2k frames
log_every: 50
replay_capacity: 100000        # agent steps: the whole run (15k)
keep_replay: true
adapt_start: {fresh_reward_head: false, fresh_optimizers: false, seed_phase: false}
# The serial loop, two jobs at once on 2 cores: on this machine the quick pipeline at its size
# before issue 38 took 31.0 min so, against 32.4 with E = 2, overlap and an evaluation worker
# (docs/pipeline.md).
envs: {num: 1, overlap: false, eval_workers: 0}
env_overrides: {}
probe: {preset: small, train_episodes: 14, heldout_episodes: 14, episode_steps: 60,
        action_noise: 0.2, updates: 300, eval_every: 150, context: 5,
        moved_distance: 0.02, moved_angle: 0.2,
        scored_train_episodes: 0, checkpoint_every: null}
offline: {preset: small, updates: 300, eval_every: 150, checkpoint_every: 50, context: 5,
          window: 30, moved_pixels: 2.0,
          record: {train_episodes: 12, heldout_episodes: 4, episode_steps: 60, image_size: 128,
                   action_noise: 0.2}}
