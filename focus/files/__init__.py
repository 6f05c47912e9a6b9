"""Files every stage writes: run directories (lock, fingerprint, atomic writes), checkpoint
files, append-only CSV logs, TensorBoard scalars and progress lines."""
