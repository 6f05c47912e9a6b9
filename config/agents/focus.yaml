# FOCUS: object-centric world model, particle-based entropy over object latents (k = 30).
name: focus
world_model: focus
reward_grad: false
exploration: {kind: pbe_objects, k: 30}
