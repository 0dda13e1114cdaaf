"""Benchmarks: FIC-vs-IC comparisons (the main job) and speed measurements."""
