# APT: Dreamer + particle-based entropy over the deterministic state (k = 12).
name: apt
exploration: {kind: pbe_deter, k: 12}
