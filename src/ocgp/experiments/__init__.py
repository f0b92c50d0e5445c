"""Experiments: each drives the sim -> model -> planner loop and writes a run directory.

``ocgp.io.config`` holds the dataclass/TOML configuration machinery every
experiment shares; the experiment modules themselves import the layers they drive.
"""
