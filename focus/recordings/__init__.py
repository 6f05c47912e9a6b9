"""Recorded robot episodes: a dataset directory's description (`recording.yaml`) and its
readers (robomimic HDF5, npz)."""
