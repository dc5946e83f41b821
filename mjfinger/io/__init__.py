"""Files in and out: claimed output folders and atomic writes, the frames.csv schema and
its validating run-folder reader, trajectory files (CSV, .mot) and their derivatives."""
