"""The world-model probe: interaction data, identical-batch training, metrics, pictures."""
