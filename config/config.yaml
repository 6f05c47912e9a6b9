# Default profile `quick`: runs on a laptop CPU. Envs that need no downloaded assets.
profile: quick
envs: [rs_lift, rs_stack]
results: results
