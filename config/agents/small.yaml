# Size preset `small`: a CPU-sized model, one full update of any agent <= 0.5 s on 2 cores.
batch_size: 8
batch_length: 16
encoder: {cnn_depth: 8, mlp: {layers: 2, units: 64}}
rssm: {deter: 64, hidden: 64, stoch: 8, classes: 8}
decoder: {cnn_depth: 8}
objects: {extractor: {layers: 2, units: 64}, latent: 64, decoder_depth: 8}
heads: {layers: 2, units: 64}
ac: {actor: {layers: 2, units: 64}, critic: {layers: 2, units: 64}}
