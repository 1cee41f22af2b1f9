"""Weight averaging of checkpoints of one run (stochastic weight averaging, Izmailov et al. 2018).

The mean of the weights of checkpoints taken late in a run, at a low learning rate, is one
network whose outputs move less from checkpoint to checkpoint than any single one's. The
networks have no batch statistics (no BatchNorm; GroupNorm normalises per sample), so the mean
needs no re-estimation pass. The result is a checkpoint without optimiser state: ``undemon-export``
and ``undemon-train --init`` read it; ``--resume`` does not (there is no optimiser to resume).

    python -m undemon.train.average OUT.pt run/step_0008000.pt run/step_0009000.pt run/last.pt
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from undemon.errors import BadInputError
from undemon.train.checkpoint import file_sha256, load_checkpoint, save_checkpoint
from undemon.train.init_weights import ARCHITECTURE_KEYS

__all__ = ["average_checkpoints", "main"]

NETWORKS = ("disp_net", "pose_net")


def average_checkpoints(paths: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str]) -> dict[str, Any]:
    """Write the mean of the networks' weights of ``paths`` (two or more) to ``out``; returns its state.

    The step, configuration, camera and baseline are the last checkpoint's (its step the largest);
    ``averaged_from`` lists each input's file name, step and SHA-256.

    Raises:
        BadInputError: fewer than two inputs, networks of different shapes or options, or an
            output that is one of the inputs.
        ModelError: an input that is not a readable checkpoint.
    """
    files = [Path(p) for p in paths]
    if len(files) < 2:
        raise BadInputError("give two or more checkpoints to average")
    out = Path(out)
    if any(out.resolve() == f.resolve() for f in files if f.exists()):
        raise BadInputError(f"{out}: the output would replace one of the checkpoints it averages")
    states = [load_checkpoint(f) for f in files]
    first = states[0]
    arch = {k: first["config"].get(k) for k in ARCHITECTURE_KEYS}
    for f, s in zip(files[1:], states[1:]):
        other = {k: s["config"].get(k) for k in ARCHITECTURE_KEYS}
        differ = sorted(k for k in arch if arch[k] != other[k])
        if differ:
            raise BadInputError(f"{f}: its networks differ from {files[0].name}'s in {', '.join(differ)}")
        for net in NETWORKS:
            if s[net].keys() != first[net].keys() or any(
                    s[net][k].shape != first[net][k].shape for k in first[net]):
                raise BadInputError(f"{f}: its {net} weights do not have {files[0].name}'s shapes")
    order = sorted(range(len(states)), key=lambda i: int(states[i]["step"]))
    last = states[order[-1]]
    averaged = {net: {k: _mean([s[net][k] for s in states]) for k in first[net]} for net in NETWORKS}
    state = {"step": int(last["step"]), "config": last["config"], **averaged, "camera": last["camera"],
             "baseline_m": last["baseline_m"],
             "averaged_from": [{"file": files[i].name, "step": int(states[i]["step"]), "sha256": file_sha256(files[i])}
                               for i in order]}
    save_checkpoint(out, state)
    return state


def _mean(tensors: list[torch.Tensor]) -> torch.Tensor:
    """Element-wise mean in float64, back in the inputs' dtype (integer buffers: the last one's)."""
    if not tensors[0].is_floating_point():
        return tensors[-1].clone()
    return torch.stack([t.double() for t in tensors]).mean(0).to(tensors[0].dtype)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m undemon.train.average",
                                     description="Average the weights of two or more checkpoints of one run.")
    parser.add_argument("out", type=Path, help="the averaged checkpoint to write (.pt)")
    parser.add_argument("checkpoints", type=Path, nargs="+", help="checkpoints of one run (same networks)")
    args = parser.parse_args(argv)
    try:
        state = average_checkpoints(args.checkpoints, args.out)
    except BadInputError as exc:  # ModelError (an unreadable checkpoint) included
        print(f"error: {exc}", file=sys.stderr)
        return 2
    steps = ", ".join(str(a["step"]) for a in state["averaged_from"])
    print(f"wrote {args.out}: the mean of {len(state['averaged_from'])} checkpoints (steps {steps})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
