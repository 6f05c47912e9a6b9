"""Neural network building blocks: layers, distributions, the RSSM."""
