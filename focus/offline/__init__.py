"""World models trained offline on recorded robot episodes (the paper's real-world path):
a simulated recording, the import of a dataset with one source's masks into the probe's
format, and the training, scores and reconstruction figure."""
