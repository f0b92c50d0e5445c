"""Sweeps of planning episodes (local pool or Ray), their reports, lifelong chains."""
