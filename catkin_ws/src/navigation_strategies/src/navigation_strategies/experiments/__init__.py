"""Experiments: the headless runner and its timing models, run specs, sweeps and the study."""
