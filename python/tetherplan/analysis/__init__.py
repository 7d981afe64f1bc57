"""Analyses beside planning: the workspace study of paper §III-B and the
timed baselines the benchmarks compare against."""
