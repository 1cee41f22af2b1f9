"""undemon: unsupervised monocular metric depth and ego-motion (UnDEMoN).

Importing this package is cheap and never imports torch: the torch parts live in
``undemon.nets``, ``undemon.geometry``, ``undemon.losses``, ``undemon.data`` and
``undemon.train``; the torch-free runtime is ``undemon.runtime``.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
