"""Files in and out: bundled data paths, safe text reads and atomic writes, TOML and CSV, units with
dimensions, and the one validation mechanism (:mod:`stiffpose.io.schema`)."""
