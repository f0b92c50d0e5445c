"""Experiments: each drives the sim -> model -> planner loop and writes a run directory.

``ocgp.experiments.config`` holds the dataclass/TOML configuration machinery every
experiment shares; the experiment modules themselves import the layers they drive.
"""
