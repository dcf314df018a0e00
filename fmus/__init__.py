"""FMI 2.0 co-simulation FMUs of the project's blocks (pythonfmu): registry, adapter, build, docs."""
