"""The reference harness: the authors' public FOCUS and Dreamer world models (a checkout of
StefanoFerraro/FOCUS at b8eb2a3, imported unmodified) run on this project's probe data
beside ours. `authors` imports and builds their models, `mapping` maps their parameters to
ours, `parity` compares both on one fixed batch, `adapter` and `train` put their models
through our probe's training loop and scores. benchmarks/reference/README.md says how."""
