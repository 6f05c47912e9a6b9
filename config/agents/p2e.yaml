# Plan2Explore: disagreement of a 5-member ensemble predicting the next embedding.
name: p2e
exploration: {kind: ensemble, ensemble: 5}
