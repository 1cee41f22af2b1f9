"""The odometry methods named once (no imports, so ``--help`` does not load the runtime).

``network``: the pose network's steps; ``geometric``: each step from tracked corners, the depth
network's metric depth and PnP (``undemon.runtime.geometric``), the previous step repeated where
the geometry cannot measure one; ``auto``: geometric, with the pose network's step there instead.
"""

METHODS = ("network", "geometric")
CHOICES = ("auto",) + METHODS
DEFAULT = "auto"
FALLBACK = {"geometric": "previous", "auto": "network"}  # what a step the geometry cannot measure becomes

__all__ = ["METHODS", "CHOICES", "DEFAULT", "FALLBACK"]
