"""heavylift: whole-body control of an upper-body dual-arm robot lifting heavy objects of unknown mass."""

__version__ = "0.1.0"
