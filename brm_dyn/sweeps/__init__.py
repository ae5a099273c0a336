"""Sweeps (thesis Figures 18–20): frozen cases run over any concurrent.futures executor, the built-in case lists."""
