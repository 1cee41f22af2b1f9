"""The inference backends, named once (torch-free, no imports): what ``--backend`` takes.

Every backend reads the same ONNX files of a model folder. "auto" is the fastest this
installation allows; ``undemon.runtime.backends.choose`` resolves it and opens the sessions. The
names live here, outside the ``undemon.runtime`` package, so that a command's ``--help`` names them
without importing the runtime (numpy, OpenCV, onnxruntime).
"""

from __future__ import annotations

__all__ = ["AUTO", "BACKENDS", "CHOICES"]

AUTO = "auto"
#: the backends a session runs on
BACKENDS = ("onnxruntime", "openvino")
#: what the runtime's ``backend=`` and every ``--backend`` take
CHOICES = (AUTO, *BACKENDS)
