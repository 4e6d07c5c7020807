"""Files in and out of the physics: atomic writes, process-state logs, trace files."""
