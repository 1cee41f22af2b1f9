"""The arithmetic precisions, named once (torch-free): what a model or a training step computes
in, and what ``--precision`` takes.

int8 is a quantised model file's arithmetic (inference only: the export quantises); training
runs fp32 or bf16. "auto" is the fastest the device and installation allow (the runtime:
``undemon.runtime.backends.choose``; training: ``undemon.train.precision``).
"""

from __future__ import annotations

__all__ = ["AUTO", "ARITHMETIC", "CHOICES", "TRAINING"]

AUTO = "auto"
#: what a session computes in
ARITHMETIC = ("fp32", "bf16", "int8")
#: what inference's --precision takes
CHOICES = (AUTO, *ARITHMETIC)
#: what training's --precision takes: every choice but int8
TRAINING = tuple(p for p in CHOICES if p != "int8")
