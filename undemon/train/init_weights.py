"""Starting weights for a new training run (``undemon-train --init``): a checkpoint or a model folder.

A run started with ``--init`` takes the DispNet and PoseNet weights of an earlier run (a
``.pt`` checkpoint of ``undemon-train``) or of an exported model folder (``model.json`` with
``disp.onnx`` and ``pose.onnx``, the bundled ``models/default`` included), with a fresh optimiser
and schedule. The network's shape options (``ARCHITECTURE_KEYS``) come from the source; the rest
of the recipe is the new run's.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import torch

from undemon.errors import BadInputError, ModelError
from undemon.model_format import MODEL_FILES, SUMMARY_FILE
from undemon.nets.pose_net import OUTPUT_SCALE
from undemon.train.checkpoint import build_networks, load_checkpoint

__all__ = ["ARCHITECTURE_KEYS", "INIT_WITH_RESUME", "InitWeights", "at_training_size", "check_shape", "load_init",
           "onnx_state_dict", "widened"]

ARCHITECTURE_KEYS = ("height", "width", "snippet", "width_mult", "min_channels", "decoder_norm",
                     "pose_width_mult", "pose_translation_scale")
"""Training options that fix the networks' parameters (or, for the translation factor, what they mean)."""

INIT_WITH_RESUME = "--init starts a new run from given weights and --resume continues this run: use one of them"


@dataclass(frozen=True)
class InitWeights:
    """Weights to start from: ``net_config`` holds the ``ARCHITECTURE_KEYS`` of the source;
    ``pose_state`` is None where the PoseNet starts from fresh weights (``at_training_size``)."""

    source: str
    net_config: dict[str, Any]
    disp_state: dict[str, torch.Tensor]
    pose_state: dict[str, torch.Tensor] | None
    step: int  # training steps behind these weights, over every run that led to them


def check_shape(init: InitWeights, shape: Mapping[str, Any]) -> None:
    """Refuse a run whose network ``shape`` (``ARCHITECTURE_KEYS`` -> the run's values; a
    ``pose_width_mult`` of None is the ``width_mult``) is not the one of the ``init`` weights.

    Raises:
        BadInputError: one line naming each option that differs, the weights' value and the asked one.
    """
    ours = dict(shape)
    if ours.get("pose_width_mult") is None:
        ours["pose_width_mult"] = ours.get("width_mult")
    wrong = [(k.replace("_", "-"), v, ours.get(k)) for k, v in init.net_config.items() if ours.get(k) != v]
    if wrong:
        have = "; ".join(f"{name} {theirs}, not {asked}" for name, theirs, asked in wrong)
        give = ", ".join(f"--{name} {theirs}" for name, theirs, _ in wrong)
        raise BadInputError(f"{init.source}: --init weights have {have}: leave "
                            f"{'the option' if len(wrong) == 1 else 'these options'} out or give {give}")


def at_training_size(init: InitWeights, height: int, width: int, trains_pose: bool) -> tuple[InitWeights, str | None]:
    """The ``init`` weights for a run at ``height`` x ``width`` pixels, and a note for the log.

    The DispNet is fully convolutional: its weights run at any size. The PoseNet's fully
    connected layer fixes its input size, so at another size it starts from fresh weights, which
    only a run that does not train it (``--stereo-only``) allows.

    Raises:
        BadInputError: another size for a run that trains the PoseNet.
    """
    have = (int(init.net_config["height"]), int(init.net_config["width"]))
    if have == (height, width):
        return init, None
    was = f"{have[0]}x{have[1]}"
    if trains_pose:
        raise BadInputError(f"{init.source}: --init weights are {was}, not {height}x{width}: the pose network's "
                            f"fully connected layer fixes its input size; train at {was}, or train the depth "
                            f"network alone at {height}x{width} with --stereo-only")
    config = {**init.net_config, "height": height, "width": width}
    note = (f"note: the depth network starts from {init.source} at {height}x{width} (it is fully convolutional); "
            f"the pose network cannot take its {was} weights and is left untrained (--stereo-only): run odometry "
            f"with a pose network of another export")
    return replace(init, net_config=config, pose_state=None), note


def load_init(path: str | Path) -> InitWeights:
    """The weights in a checkpoint file or an exported model folder.

    Raises:
        ModelError: neither a readable checkpoint nor a model folder with both ONNX files, or
            weights that do not fit the networks the source's config describes.
    """
    p = Path(path)
    if p.is_dir() or p.name == SUMMARY_FILE:
        return _from_model_folder(p if p.is_dir() else p.parent)
    if not p.exists():
        raise ModelError(f"{p}: --init: no such checkpoint or model folder")
    state = load_checkpoint(p)
    config = _architecture(state["config"], str(p))
    steps = int(state["step"]) + int(state["config"].get("init_steps", 0))
    return InitWeights(str(p), config, dict(state["disp_net"]), dict(state["pose_net"]), steps)


def _architecture(config: dict[str, Any], source: str) -> dict[str, Any]:
    out = {k: config[k] for k in ARCHITECTURE_KEYS if k in config}
    missing = [k for k in ("height", "width", "snippet", "width_mult") if k not in out]
    if missing:
        raise ModelError(f"{source}: its training config lacks {', '.join(missing)}")
    out.setdefault("min_channels", 16)
    out.setdefault("decoder_norm", "none")
    if out.get("pose_width_mult") is None:
        out["pose_width_mult"] = out["width_mult"]
    out.setdefault("pose_translation_scale", OUTPUT_SCALE)  # what build_networks gives such a config
    return out


def _from_model_folder(folder: Path) -> InitWeights:
    summary = folder / SUMMARY_FILE
    try:
        meta = json.loads(summary.read_text(encoding="utf-8"))
        config = meta["config"]
    except FileNotFoundError:
        raise ModelError(f"{folder}: --init: not a model folder (no {SUMMARY_FILE}) and not a checkpoint") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ModelError(f"{summary}: not a readable model summary ({type(exc).__name__}: {exc})") from None
    net_config = _architecture(config, str(summary))
    if net_config["decoder_norm"] != "none":  # its affine parameters are folded into the graph's constants
        raise ModelError(f"{folder}: --init reads an exported folder only for a DispNet without a decoder "
                         f"normalisation (this one has {net_config['decoder_norm']}): start from its checkpoint (.pt)")
    disp, pose = build_networks(net_config)
    states = {}
    for kind, net in (("disp", disp), ("pose", pose)):
        onnx_path = folder / MODEL_FILES[kind]
        if not onnx_path.is_file():
            raise ModelError(f"{onnx_path}: --init needs the fp32 {kind} network of the model folder")
        state = onnx_state_dict(onnx_path)
        try:
            net.load_state_dict(state, strict=True)
        except RuntimeError as exc:
            raise ModelError(f"{onnx_path}: its weights do not fit the network that {SUMMARY_FILE} describes: "
                             f"{str(exc).splitlines()[0]}") from None
        states[kind] = net.state_dict()
    steps = int(meta.get("step", 0)) + int(config.get("init_steps", 0))
    return InitWeights(str(folder), net_config, states["disp"], states["pose"], steps)


def onnx_state_dict(path: Path) -> dict[str, torch.Tensor]:
    """The torch state dict of the network an exported ONNX file holds (its initializers keep the
    torch names under ``net.``; each bias is taken from the node that uses the weight).

    Raises ModelError for a file that onnx cannot read.
    """
    import onnx
    from onnx import numpy_helper

    try:
        model = onnx.load(str(path))
    except Exception as exc:  # noqa: BLE001 - onnx raises DecodeError, OSError and more for bad files
        raise ModelError(f"{path}: not a readable ONNX file ({type(exc).__name__})") from None
    inits = {t.name: t for t in model.graph.initializer}
    # the exporter stores identical tensors (e.g. all-zero biases) once and passes them on through
    # Identity nodes that keep the torch names
    for node in model.graph.node:
        if node.op_type == "Identity" and node.input and node.input[0] in inits:
            inits.setdefault(node.output[0], inits[node.input[0]])
    state: dict[str, torch.Tensor] = {}
    for node in model.graph.node:
        weight = node.input[1] if node.op_type in ("Conv", "Gemm") and len(node.input) > 1 else ""
        if weight in inits and weight.startswith("net.") and weight.endswith(".weight"):
            prefix = weight[len("net."):-len(".weight")]
            state[f"{prefix}.weight"] = torch.from_numpy(numpy_helper.to_array(inits[weight]).copy())
            if len(node.input) > 2 and node.input[2] in inits:
                state[f"{prefix}.bias"] = torch.from_numpy(numpy_helper.to_array(inits[node.input[2]]).copy())
    return state


def widened(init: InitWeights, width_mult: float, seed: int = 0) -> InitWeights:
    """``init`` with its DispNet widened to ``width_mult`` (``undemon.train.widen``): the same
    disparities before the first step; the new channels' own filters come from ``seed``."""
    from undemon.train.widen import widen_disp_state

    if width_mult == init.net_config["width_mult"]:
        return init
    trained, _ = build_networks(init.net_config)
    config = {**init.net_config, "width_mult": float(width_mult)}
    with torch.random.fork_rng(devices=[]):  # the caller's random stream is left as it was
        torch.manual_seed(seed)
        wider, _ = build_networks(config)
    state = widen_disp_state(init.disp_state, trained, wider)
    return InitWeights(f"{init.source} (DispNet widened from {init.net_config['width_mult']:g} to {width_mult:g})",
                       config, state, init.pose_state, init.step)
