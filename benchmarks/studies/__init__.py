"""One-off studies: each measures one question once and writes its table to ``benchmarks/results/``."""
