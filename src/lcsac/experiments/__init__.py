"""Experiments: grids, their state, SB3 baselines, plots, the suite's targets and the generated reports."""
