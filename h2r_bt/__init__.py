"""h2r_bt: a behaviour-tree executive for safe, object-independent human-to-robot handovers.

The package follows Rosenberger et al., "Object-Independent Human-to-Robot Handovers using
Real Time Robotic Vision" (RA-L 2021). See README.md for the architecture.
"""

__version__ = "0.1.0"
