"""ocgp: interactive online learning of robot-object interactions with object-centric GPs."""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
