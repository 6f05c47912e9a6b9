# Size preset `medium`: between `small` and `paper` (issue 10's probe budget search): twice
# small's widths, the paper's batch length.
batch_size: 16
batch_length: 32
encoder: {cnn_depth: 16, mlp: {layers: 3, units: 128}}
rssm: {deter: 128, hidden: 128, stoch: 16, classes: 16}
decoder: {cnn_depth: 16}
objects: {extractor: {layers: 3, units: 128}, latent: 128, decoder_depth: 24}
heads: {layers: 2, units: 128}
ac: {actor: {layers: 2, units: 128}, critic: {layers: 2, units: 128}}
